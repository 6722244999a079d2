"""Figures of an optimised Pareto front: each pair of objectives, laws on the same axes.

Fit for a report: the knee and the front's ends labelled with T and the peaks, each
label placed where it covers no marker, tag or other label; the laws and Ruckig
references by colour (law) and marker (kind); infeasible points hollow, with the reason
in the legend; a log axis where the values span decades; the legend outside the axes;
markers that would sit on top of each other (the four laws at the paper's duration)
spread sideways by a few points and tagged. matplotlib is imported inside the functions
with the Agg backend; each PNG is written atomically.
"""

from __future__ import annotations

import csv
import itertools
import math
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from motionopt.fileio import atomic_write_bytes
from motionopt.optimize.pareto import row_law
from motionopt.plotting import png_bytes, readable_log_axis
from motionopt.plotting.labels import CALLOUT_RADII_PT, TAG_RADII_PT, place_labels

__all__ = ["plot_pareto", "pareto_figure", "front_figure", "write_pareto_figures",
           "PAIR_LABELS", "LAW_COLORS", "LAW_TAGS"]

#: Axis labels of the objectives (column name -> label with unit).
PAIR_LABELS: dict[str, str] = {
    "move_duration_s": "move duration T [s]",
    "jerk_energy_normalized": "jerk energy JE/JE_n [-]",
    "damage_miner": "damage, Miner sum in rated cycles [-]",
}
#: Short names of the objectives (the pair's non-dominated line in the legend).
_SHORT: dict[str, str] = {"move_duration_s": "T", "jerk_energy_normalized": "JE",
                          "damage_miner": "D"}

LAW_COLORS: dict[str, str] = {
    "constant_acceleration": "tab:purple",
    "modified_trapezoidal": "tab:orange",
    "modified_sinusoidal": "tab:brown",
    "trigonometric_jerk": "tab:cyan",
}
LAW_TAGS: dict[str, str] = {
    "constant_acceleration": "CA",
    "modified_trapezoidal": "MT",
    "modified_sinusoidal": "MS",
    "trigonometric_jerk": "TJ",
}

#: Marker, size and legend text of each kind of reference row.
_KINDS: dict[str, tuple[str, float, str]] = {
    "law": ("s", 8.0, "law at the paper's T"),
    "law_feasible": ("^", 8.5, "law at its shortest feasible T"),
    "ruckig": ("X", 8.5, "Ruckig, time-optimal at the law's peaks"),
    "family": ("D", 7.0, "profile family, time optimum (black box)"),
}
_DEFAULT_REASON = "breaks the [optimize] limits"
#: Size of the knee's star [pt]: the point that matters; reference markers keep off it.
_KNEE_MS = 15.0


def _truthy(v: Any) -> bool:
    return v is True or str(v).strip().lower() == "true"


def _spans_decades(values: Sequence[float]) -> bool:
    v = np.asarray([x for x in values if math.isfinite(x)], dtype=float)
    return bool(v.size and np.all(v > 0.0) and v.max() > 10.0 * v.min())


def _peaks_text(r: Mapping[str, Any]) -> str:
    j = float(r["j_max_m_s3"])
    jt = "∞" if math.isinf(j) else f"{j:.2f}"
    return (f"T = {float(r['move_duration_s']):.2f} s\nv̂ {float(r['v_max_m_s']):.2f} m/s, "
            f"â {float(r['a_max_m_s2']):.2f} m/s², ĵ {jt} m/s³")


def _dodge(ax: Any, xy: np.ndarray, min_px: float = 7.0) -> tuple[np.ndarray, np.ndarray]:
    """Sideways offsets [points] that spread markers closer than ``min_px`` apart, and
    each marker's group (the markers spread together)."""
    disp = ax.transData.transform(xy)
    offsets = np.zeros(len(xy))
    group = np.full(len(xy), -1)
    for i in range(len(xy)):
        if group[i] >= 0:
            continue
        near = np.flatnonzero(np.hypot(*(disp - disp[i]).T) < min_px)
        near = near[group[near] < 0]
        group[near] = i
        if near.size > 1:
            offsets[near] = (np.arange(near.size) - 0.5 * (near.size - 1)) * min_px
    return offsets, group


def _clear_of(disp: np.ndarray, radius: np.ndarray, centre: np.ndarray,
              reach: float) -> float:
    """The least sideways shift [px] that takes every marker (display centres ``disp``,
    radii ``radius`` [px]) clear of a disc of radius ``reach`` at ``centre``, 1 px apart;
    0 when none touches it."""
    dy = disp[:, 1] - centre[1]
    clear = reach + radius + 1.0
    touch = np.abs(dy) < clear
    if not np.any(np.hypot(disp[touch, 0] - centre[0], dy[touch]) < clear[touch]):
        return 0.0
    half = np.sqrt(clear[touch] ** 2 - dy[touch] ** 2)
    right = max(float(np.max(centre[0] + half - disp[touch, 0])), 0.0)
    left = min(float(np.min(centre[0] - half - disp[touch, 0])), 0.0)
    return right if right <= -left else left


def _spread(fig: Any, ax: Any, movable: list,
            keep_clear: Sequence[tuple[float, float, float]] = ()) -> None:
    """Shift markers that sit on top of each other sideways (on the final layout), each
    tag's point with its marker (:func:`place_labels` then places the tag); a group
    that touches one of ``keep_clear`` (``(x, y, radius [pt])``: the knee's star) moves
    sideways off it as one."""
    from matplotlib.transforms import ScaledTranslation

    if not movable:
        return
    xy = np.array([[x, y] for _, _, x, y in movable])
    offsets, group = _dodge(ax, xy)
    px = fig.dpi / 72.0
    radius = np.array([0.5 * line.get_markersize() * px for line, _, _, _ in movable])
    disp = ax.transData.transform(xy)  # the markers before any shift [px]
    for x, y, r_pt in keep_clear:
        centre = ax.transData.transform((x, y))
        for g in np.unique(group):
            mine = group == g
            shifted = disp[mine] + np.column_stack([offsets[mine] * px,
                                                    np.zeros(int(mine.sum()))])
            offsets[mine] += _clear_of(shifted, radius[mine], centre, r_pt * px) / px
    for (line, note, _, _), dx in zip(movable, offsets, strict=True):
        shift = ax.transData + ScaledTranslation(dx / 72.0, 0.0, fig.dpi_scale_trans)
        line.set_transform(shift)
        if note is not None:
            note.xycoords = shift


def _labelled(front: list[Mapping[str, Any]], knee: int, y_name: str) -> list[int]:
    """Front points that carry a label: the shortest, the knee, the best in ``y``."""
    if not front:
        return []
    best = int(np.argmin([float(r[y_name]) for r in front]))
    return sorted({0, best, knee} - {-1})


def _setup_axes(ax: Any, rows: list[Mapping[str, Any]], x_name: str, y_name: str) -> None:
    ax.set_xlabel(PAIR_LABELS[x_name])
    ax.set_ylabel(PAIR_LABELS[y_name])
    for name, setter, axis in ((x_name, ax.set_xscale, ax.xaxis),
                               (y_name, ax.set_yscale, ax.yaxis)):
        if name != "move_duration_s" and _spans_decades([float(r[name]) for r in rows]):
            setter("log")
            readable_log_axis(axis)
    ax.grid(True, which="major", alpha=0.35)
    ax.grid(True, which="minor", alpha=0.12)
    xs = np.array([float(r[x_name]) for r in rows])
    ys = np.array([float(r[y_name]) for r in rows])
    ok = np.isfinite(xs) & np.isfinite(ys)
    for vals, scale, setter in ((xs[ok], ax.get_xscale(), ax.set_xlim),
                                (ys[ok], ax.get_yscale(), ax.set_ylim)):
        lo, hi = float(vals.min()), float(vals.max())
        if scale == "log":
            setter(lo / 1.35, hi * 1.35)
        else:
            pad = 0.06 * (hi - lo or abs(hi) or 1.0)
            setter(lo - pad, hi + pad)


def _draw_pair(ax: Any, rows: list[dict[str, Any]], x_name: str, y_name: str,
               reasons: Mapping[str, str], movable: list, callouts: list,
               keep_clear: list) -> list[tuple[Any, str]]:
    """One pair's axes; returns the (handle, text) pairs of the kind legend.

    The reference rows' markers and tags are appended to ``movable`` as (line,
    annotation or None, x, y), and the knee's star to ``keep_clear`` as (x, y, radius
    [pt]), for :func:`_spread` once the layout is final; the labels of the knee and the
    front's ends to ``callouts``, for :func:`place_labels`.
    """
    from matplotlib.lines import Line2D

    from motionopt.dominance import non_dominated_mask

    _setup_axes(ax, rows, x_name, y_name)
    front = sorted((r for r in rows if r["kind"] in ("front", "knee")),
                   key=lambda r: float(r["move_duration_s"]))
    knee = next((i for i, r in enumerate(front) if r["kind"] == "knee"), -1)
    fx = [float(r[x_name]) for r in front]
    fy = [float(r[y_name]) for r in front]
    # Every point of the three-objective front, and a line only through those that are
    # also non-dominated in this pair: a 2-D projection of a 3-D front has points that
    # only the third objective keeps, and a line through them would zig-zag.
    ax.plot(fx, fy, "o", color="tab:blue", ms=4.5, zorder=3)
    handles = [(Line2D([], [], ls="", color="tab:blue", marker="o", ms=4.5),
                "optimised front, 3 objectives (full-model verified)")]
    if front:
        xy = np.column_stack([fx, fy])
        pair = xy[non_dominated_mask(xy)]
        pair = pair[np.argsort(pair[:, 0])]
        ax.plot(pair[:, 0], pair[:, 1], "-", color="tab:blue", lw=1.2, zorder=3)
        handles.append((Line2D([], [], color="tab:blue", lw=1.2),
                        f"non-dominated in ({_SHORT[x_name]}, {_SHORT[y_name]})"))
    if knee >= 0:
        ax.plot(fx[knee], fy[knee], "*", ms=_KNEE_MS, color="tab:red", mec="darkred",
                zorder=5)
        keep_clear.append((fx[knee], fy[knee], 0.5 * _KNEE_MS))
        handles.append((Line2D([], [], ls="", marker="*", ms=12, color="tab:red",
                               mec="darkred"), "knee of the front"))
    others = [r for r in rows if r["kind"] in _KINDS]
    seen: set[tuple[str, bool]] = set()
    for r in others:
        x, y = float(r[x_name]), float(r[y_name])
        if not (math.isfinite(x) and math.isfinite(y)):
            continue
        kind, law, feasible = r["kind"], row_law(r["label"], r["kind"]), _truthy(r["feasible"])
        marker, size, text = _KINDS[kind]
        color = LAW_COLORS.get(law, "tab:pink" if kind == "family" else "0.3")
        face = color if feasible else "none"
        (line,) = ax.plot([x], [y], ls="", marker=marker, ms=size, mfc=face, mec=color,
                          mew=1.6 if not feasible else 0.8, zorder=4)
        tag = LAW_TAGS.get(law)
        note = None
        if tag and kind != "family":
            note = ax.annotate(tag, (x, y), textcoords="offset points", xytext=(6.0, 4.0),
                               fontsize=7, color="0.15" if feasible else "0.45",
                               arrowprops={"arrowstyle": "-", "color": "0.55", "lw": 0.5,
                                           "shrinkA": 0.0, "shrinkB": 4.0})
            # Out of the layout: placed inside the axes after it (place_labels); in it,
            # a tag at its first offset past the frame shrank the axes on the first draw
            # and no longer on the next, so every label moved against the markers.
            note.set_in_layout(False)
        movable.append((line, note, x, y))
        key = (kind, feasible)
        if key not in seen:
            seen.add(key)
            why = reasons.get(kind, _DEFAULT_REASON)
            handles.append((Line2D([], [], ls="", marker=marker, ms=size * 0.85,
                                   mfc="0.35" if feasible else "none", mec="0.35",
                                   mew=1.4 if not feasible else 0.8),
                            text + ("" if feasible else "\n" + textwrap.fill(
                                f"hollow: infeasible, {why}", 44, initial_indent="  ",
                                subsequent_indent="  "))))
    # The knee first: it gets the emptiest place (see place_labels).
    for k in sorted(_labelled(front, knee, y_name), key=lambda k: k != knee):
        callouts.append(ax.annotate(
            ("knee: " if k == knee else "") + _peaks_text(front[k]), (fx[k], fy[k]),
            textcoords="offset points", xytext=(14, 12), fontsize=6.5, zorder=6,
            bbox={"boxstyle": "round,pad=0.25", "fc": "white", "ec": "0.6", "alpha": 0.9},
            arrowprops={"arrowstyle": "-", "color": "0.5", "lw": 0.7}))
        callouts[-1].set_in_layout(False)  # as the tags'
    return handles


def _reasons(rows: list[dict[str, Any]], given: Mapping[str, str] | None) -> dict[str, str]:
    """The reason each kind's infeasible rows break the limits, in words."""
    out: dict[str, str] = {}
    for r in rows:
        if _truthy(r["feasible"]):
            continue
        text = (given or {}).get(r["label"]) or str(r.get("reason") or "").strip()
        if not text and r.get("violations"):
            from motionopt.explorer.sources import VIOLATION_TEXT

            text = ", ".join(VIOLATION_TEXT.get(v, v) for v in
                             str(r["violations"]).replace(";", ",").split(",") if v.strip())
        if text:
            parts = out.setdefault(r["kind"], "")
            out[r["kind"]] = ", ".join(dict.fromkeys(
                [p for p in parts.split(", ") if p] + text.split(", ")))
    return out


def plot_pareto(rows: Sequence[Sequence[Any]], columns: Sequence[str], out_dir: str | Path,
                *, problem_name: str | None = None, model: str | None = None,
                reasons: Mapping[str, str] | None = None) -> list[Path]:
    """One PNG per pair of objectives: the front (knee marked), laws, Ruckig references.

    Parameters
    ----------
    rows : sequence of rows
        Table rows with ``label``, ``kind`` ("front", "knee", "law", "law_feasible",
        "ruckig", "family"), ``feasible``, the objectives and the peaks
        (``v_max_m_s``, ``a_max_m_s2``, ``j_max_m_s3``); optional ``reason`` or
        ``violations`` columns name what an infeasible row breaks.
    columns : sequence of str
        Column names of ``rows``.
    out_dir : str or Path
        ``pareto_<x>_<y>.png`` go there.
    problem_name, model : str, optional
        Named in the title (the plant model of the search).
    reasons : mapping of str to str, optional
        Per row label, why it is infeasible (overrides the table's columns).

    Returns
    -------
    list of Path
    """
    table = [dict(zip(columns, r, strict=True)) for r in rows]
    paths = []
    for x_name, y_name in itertools.combinations(PAIR_LABELS, 2):
        fig = front_figure(table, x_name, y_name, problem_name=problem_name, model=model,
                           reasons=reasons)
        path = Path(out_dir) / f"pareto_{x_name}_{y_name}.png"
        paths.append(atomic_write_bytes(path, png_bytes(fig, 130)))
    return paths


def front_figure(table: list[dict[str, Any]], x_name: str, y_name: str, *,
                 problem_name: str | None = None, model: str | None = None,
                 reasons: Mapping[str, str] | None = None) -> Any:
    """One pair of objectives of a front table (rows as dicts, see :func:`plot_pareto`)
    with its title, legends and reasons: a matplotlib Figure, not shown, not saved.

    ``x_name`` and ``y_name`` are keys of :data:`PAIR_LABELS`.
    """
    why = _reasons(table, reasons)
    laws = [law for law in LAW_COLORS if any(row_law(r["label"], r["kind"]) == law
                                              and r["kind"] in _KINDS
                                              for r in table)]
    title = (f"{problem_name + ': ' if problem_name else ''}Pareto front of one move"
             + (f" ({model} model in the search, verified on the full model)" if model
                else " (verified on the full model)"))
    return pareto_figure(table, x_name, y_name, title=title, reasons=why, laws=laws)


def pareto_figure(table: list[dict[str, Any]], x_name: str, y_name: str, *, title: str,
                  reasons: Mapping[str, str], laws: Sequence[str]) -> Any:
    """The matplotlib Figure of one pair (rows as dicts; see :func:`plot_pareto`)."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    fig = Figure(figsize=(10.0, 5.0), layout="constrained")
    ax = fig.add_subplot()
    movable: list = []
    callouts: list = []
    keep_clear: list = []
    handles = _draw_pair(ax, table, x_name, y_name, reasons, movable, callouts, keep_clear)
    # Outside the axes, right: constrained layout makes room for "outside" legends.
    fig.legend([h for h, _ in handles], [t for _, t in handles],
               loc="outside right upper", fontsize=7, title="kind", title_fontsize=7.5,
               frameon=False)
    fig.legend([Line2D([], [], ls="", marker="s", ms=7, color=LAW_COLORS[law])
                for law in laws],
               [f"{LAW_TAGS[law]}: {law.replace('_', ' ')}" for law in laws],
               loc="outside right lower", fontsize=7, title="law (colour, tag)",
               title_fontsize=7.5, frameon=False)
    # Two lines: on one, the longest pair's title ran under the legend beside the axes.
    ax.set_title(f"{PAIR_LABELS[y_name].split(' [')[0]} against "
                 f"{PAIR_LABELS[x_name].split(' [')[0]}\n(all minimised; coincident "
                 "markers spread sideways)", fontsize=8.5, loc="left")
    fig.suptitle(title, fontsize=10, x=0.01, ha="left")
    fig.draw_without_rendering()  # the final layout: spreading works in real pixels
    _spread(fig, ax, movable, keep_clear)
    # The tags first, beside their markers; then the callouts, which may go further.
    tags = [(note, TAG_RADII_PT) for _, note, _, _ in movable if note is not None]
    place_labels(fig, ax, tags + [(note, CALLOUT_RADII_PT) for note in callouts])
    return fig


def write_pareto_figures(out_dir: str | Path, *, problem_name: str | None = None,
                         model: str | None = None,
                         reasons: Mapping[str, str] | None = None) -> list[Path]:
    """:func:`plot_pareto` of the ``pareto.csv`` in ``out_dir`` (figures beside it)."""
    from motionopt.errors import DataError

    path = Path(out_dir) / "pareto.csv"
    if not path.exists():
        raise DataError(f"{path}: no front table to draw")
    with path.open(encoding="utf-8", newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        rows = [[_cell(v) for v in r] for r in reader]
    return plot_pareto(rows, header, out_dir, problem_name=problem_name, model=model,
                       reasons=reasons)


def _cell(v: str) -> Any:
    if v == "":
        return math.nan
    try:
        return float(v) if v not in ("True", "False") else v
    except ValueError:
        return v
