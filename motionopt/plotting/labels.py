"""Placing text labels beside their points, clear of markers, lines and each other.

One greedy placer for every figure that labels points (the Pareto fronts' tags and
callouts, the limits figure's move times): each label in turn takes, among a ring of
places around its point, the one inside the axes that covers the fewest markers, labels
placed before it, other texts and stretches of line, preferring the nearest. It works in
pixels on the final layout, so a figure calls it after its last layout change.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

__all__ = ["place_labels", "CALLOUT_RADII_PT", "TAG_RADII_PT", "LEADER_FROM_PT"]

#: Distances [points] and directions of the places a callout may take from its point.
CALLOUT_RADII_PT = (14.0, 24.0, 36.0, 52.0, 72.0, 100.0, 135.0)
#: ... and a law's tag from its marker: near, so that it reads as the marker's; beyond
#: :data:`LEADER_FROM_PT` a thin leader line joins them.
TAG_RADII_PT = (5.0, 8.0, 12.0, 17.0, 24.0, 32.0)
LEADER_FROM_PT = 11.0
#: Clearance [px] kept between labels (two tags closer than this read as one word).
_GAP_PX = 4.0
_CALLOUT_ANGLES = np.deg2rad(np.arange(0.0, 360.0, 22.5))


def place_labels(fig: Any, ax: Any, labels: list[tuple[Any, tuple[float, ...]]], *,
                 drop_colliding: bool = False) -> list[bool]:
    """Move each label (an Annotation, in order, with the distances [points] it may take
    from its point) to the place that covers the fewest markers, labels placed before
    it, other texts and stretches of line, inside the axes (on the final layout, in
    pixels). A label with a leader line shows it only when placed beyond
    :data:`LEADER_FROM_PT` (the callouts' boxes always).

    With ``drop_colliding``, a label that finds no place clear of the others, of the
    markers and inside the axes is hidden instead (the labels earlier in the list win).
    Returns, per label, whether it is shown."""
    # Text's extent of an Annotation is its text's own (the Annotation's includes the arrow).
    from matplotlib.text import Text
    from matplotlib.transforms import Bbox, Transform

    if not labels:
        return []
    notes = [note for note, _ in labels]
    px = fig.dpi / 72.0
    markers, sizes, curve = [], [], []
    for line in ax.get_lines():
        xy = line.get_transform().transform(np.column_stack(line.get_data()))
        if line.get_marker() not in (None, "None", "", " "):
            markers.append(xy)
            sizes.append(np.full(len(xy), 0.5 * line.get_markersize() * px))
        if line.get_linestyle() not in ("None", "", " ") and len(xy) > 1:
            # The polyline sampled every ~4 px.
            for a, b in itertools.pairwise(xy):
                n = max(2, int(np.hypot(*(b - a)) / 4.0))
                curve.append(a + np.linspace(0.0, 1.0, n)[:, None] * (b - a))
    pts = np.vstack(markers) if markers else np.zeros((0, 2))
    radius = np.concatenate(sizes) if sizes else np.zeros(0)  # each marker's [px]
    line_pts = np.vstack(curve) if curve else np.zeros((0, 2))
    boxes = [Text.get_window_extent(t).padded(_GAP_PX) for t in ax.texts if t not in notes]
    frame = ax.get_window_extent()
    shown: list[bool] = []
    for note, radii in labels:
        boxed = note.get_bbox_patch() is not None
        ext = Text.get_window_extent(note)
        pad = 6.0 if boxed else 2.0  # a round box's pad and its edge
        w, h = ext.width + pad, ext.height + pad
        # A tag's point may be its marker shifted sideways by _spread.
        coords = note.xycoords if isinstance(note.xycoords, Transform) else ax.transData
        anchor = coords.transform(note.xy)
        # Its own marker is not in the way (a tag sits beside it).
        mine = np.hypot(*(pts - anchor).T) <= 0.5 if not boxed else np.zeros(len(pts), bool)
        others, reach = pts[~mine], radius[~mine] + 1.0
        best = (math.inf, *note.xyann, 0.0)
        for r in radii:
            for ang in _CALLOUT_ANGLES:
                dx, dy = r * math.cos(ang), r * math.sin(ang)
                x0 = anchor[0] + dx * px - (w if dx < 0 else 0.0)
                y0 = anchor[1] + dy * px - (h if dy < 0 else 0.0)
                box = Bbox.from_bounds(x0, y0, w, h)
                inside = (frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0
                          and box.y1 <= frame.y1)
                # Markers whose disc reaches into the box, not only their centres.
                gap = np.hypot(np.maximum.reduce([box.x0 - others[:, 0], others[:, 0] - box.x1,
                                                  np.zeros(len(others))]),
                               np.maximum.reduce([box.y0 - others[:, 1], others[:, 1] - box.y1,
                                                  np.zeros(len(others))]))
                covered = int(np.count_nonzero(gap < reach))
                crossed = box.count_contains(line_pts)
                overlaps = sum(box.overlaps(b) for b in boxes)
                score = (0.0 if inside else 1e4) + 10.0 * covered + 10.0 * overlaps \
                    + 0.5 * crossed + 2.0 * r / radii[-1]
                if score < best[0]:
                    best = (score, dx, dy, r)
        score, dx, dy, r = best
        if drop_colliding and score >= 10.0:  # covers a marker or a label, or outside
            note.set_visible(False)
            shown.append(False)
            continue
        shown.append(True)
        note.xyann = (dx, dy)
        note.set_horizontalalignment("right" if dx < 0 else "left")
        note.set_verticalalignment("top" if dy < 0 else "bottom")
        if note.arrow_patch is not None and not boxed:
            note.arrow_patch.set_visible(r > LEADER_FROM_PT)
        note.get_window_extent()  # the Annotation's: it moves the text to its new place
        boxes.append(Text.get_window_extent(note).padded(_GAP_PX))
    return shown
