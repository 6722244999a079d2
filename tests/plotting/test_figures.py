"""Figures for a report: what each one must show, checked on the drawn matplotlib objects."""

from __future__ import annotations

import csv
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
FRONT_CSV = ROOT / "results" / "vpr_gripper_arm" / "pareto" / "pareto.csv"


@pytest.fixture(scope="module")
def front_table() -> list[dict]:
    from motionopt.plotting.pareto import _cell

    with FRONT_CSV.open(newline="") as fh:
        return [{k: _cell(v) for k, v in r.items()} for r in csv.DictReader(fh)]


def _marker_discs(fig, ax):
    """Centres [px] and radii [px] of the axes' markers."""
    lines = [ln for ln in ax.lines if ln.get_marker() not in ("None", "", " ")]
    centres = np.vstack([ln.get_transform().transform(np.column_stack(ln.get_data()))
                         for ln in lines])
    radii = np.concatenate([np.full(len(ln.get_xdata()), 0.5 * ln.get_markersize()
                                    * fig.dpi / 72.0) for ln in lines])
    return centres, radii


def _reached(box, centres, radii):
    """Which markers' discs reach into ``box`` (pixels)."""
    gap = np.hypot(np.maximum(np.maximum(box.x0 - centres[:, 0], centres[:, 0] - box.x1), 0.0),
                   np.maximum(np.maximum(box.y0 - centres[:, 1], centres[:, 1] - box.y1), 0.0))
    return gap < radii


def _distance_to(box, xy) -> float:
    """From the point ``xy`` to the nearest point of ``box`` [px]."""
    return float(np.hypot(max(box.x0 - xy[0], 0.0, xy[0] - box.x1),
                          max(box.y0 - xy[1], 0.0, xy[1] - box.y1)))


def _pair(front_table, y_name):
    from motionopt.plotting.pareto import LAW_COLORS, pareto_figure

    fig = pareto_figure(front_table, "move_duration_s", y_name, title="winch: front (full)",
                        reasons={"law": "residual vibration at the end of the move"},
                        laws=list(LAW_COLORS))
    fig.draw_without_rendering()
    return fig, fig.axes[0]


def test_pareto_figure_has_units_log_damage_title_and_outside_legends(front_table):
    fig, ax = _pair(front_table, "damage_miner")
    assert ax.get_xlabel() == "move duration T [s]"
    assert ax.get_yscale() == "log"  # the damage spans two decades
    assert fig._suptitle.get_text() == "winch: front (full)"
    box = ax.get_window_extent()
    legends = fig.legends
    assert len(legends) == 2
    for leg in legends:
        lb = leg.get_window_extent()
        assert lb.x0 >= box.x1 - 1.0, "legend overlaps the axes"
    texts = [t.get_text() for t in legends[0].get_texts()]
    assert any("hollow: infeasible" in t and "residual vibration" in t for t in texts)


def test_pareto_figure_labels_knee_and_ends_with_T_and_peaks(front_table):
    _, ax = _pair(front_table, "damage_miner")
    notes = [t.get_text() for t in ax.texts if "T = " in t.get_text()]
    knee = next(r for r in front_table if r["kind"] == "knee")
    assert any(n.startswith(f"knee: T = {knee['move_duration_s']:.2f} s") for n in notes)
    assert len(notes) == 3 and all("m/s²" in n and "m/s³" in n for n in notes)


#: The three pairs of objectives of a Pareto figure.
PAIRS = [("move_duration_s", "jerk_energy_normalized"), ("move_duration_s", "damage_miner"),
         ("jerk_energy_normalized", "damage_miner")]


def _drawn(front_table, pair):
    """The committed front's figure of ``pair``, drawn (its final layout): (fig, axes)."""
    from motionopt.plotting.pareto import LAW_COLORS, pareto_figure

    fig = pareto_figure(front_table, *pair, title="t", reasons={}, laws=list(LAW_COLORS))
    fig.draw_without_rendering()
    return fig, fig.axes[0]


@pytest.mark.parametrize("pair", PAIRS)
def test_callouts_cover_no_marker_tag_or_other_callout(front_table, pair):
    # The committed front crowds the laws, Ruckig references and eleven front points at
    # the paper's duration; the knee sits in that cluster.
    from matplotlib.text import Text

    fig, ax = _drawn(front_table, pair)
    callouts = [t for t in ax.texts if "T = " in t.get_text()]
    tags = [t for t in ax.texts if t not in callouts]
    assert len(callouts) == 3
    markers = np.vstack([ln.get_transform().transform(np.column_stack(ln.get_data()))
                         for ln in ax.lines if ln.get_marker() not in ("None", "", " ")])
    frame = ax.get_window_extent()
    boxes = [Text.get_window_extent(t) for t in callouts]
    for i, b in enumerate(boxes):
        assert frame.x0 <= b.x0 and b.x1 <= frame.x1 and frame.y0 <= b.y0 and b.y1 <= frame.y1
        inside = ((markers[:, 0] > b.x0) & (markers[:, 0] < b.x1)
                  & (markers[:, 1] > b.y0) & (markers[:, 1] < b.y1))
        assert not inside.any(), (callouts[i].get_text(), markers[inside])
        others = boxes[:i] + [Text.get_window_extent(t) for t in tags]
        assert not any(b.overlaps(o) for o in others), callouts[i].get_text()


@pytest.mark.parametrize("pair", PAIRS)
def test_law_tags_sit_by_their_marker_and_cover_no_other_marker_or_label(front_table, pair):
    # The committed front's cluster at the paper's duration: eleven law and Ruckig
    # markers and the knee within ~40 px, where tags at one fixed offset ran into each
    # other and under the knee's star.
    from matplotlib.text import Text
    from matplotlib.transforms import Transform

    from motionopt.plotting.labels import TAG_RADII_PT

    fig, ax = _drawn(front_table, pair)
    tags = [t for t in ax.texts if "T = " not in t.get_text()]
    assert len(tags) >= 8
    centres, radii = _marker_discs(fig, ax)
    boxes = [Text.get_window_extent(t) for t in ax.texts]
    for tag in tags:
        b = Text.get_window_extent(tag)
        assert isinstance(tag.xycoords, Transform)  # its marker's, spread sideways
        own = tag.xycoords.transform(tag.xy)
        # Beside its own marker: the nearest corner within the largest offset (+ its size).
        assert _distance_to(b, own) <= (TAG_RADII_PT[-1] + 1.0) * fig.dpi / 72.0, \
            tag.get_text()
        # No other marker's disc reaches into the tag.
        hit = _reached(b, centres, radii) & (np.hypot(*(centres - own).T) > 0.5)
        assert not np.any(hit), (tag.get_text(), centres[hit])
        assert not any(b.overlaps(o) for o in boxes if o is not boxes[ax.texts.index(tag)]), \
            tag.get_text()


def test_coincident_law_markers_are_spread_and_infeasible_ones_hollow(front_table):
    _, ax = _pair(front_table, "damage_miner")
    laws = [r for r in front_table if r["kind"] == "law"]
    assert len({r["move_duration_s"] for r in laws}) == 1  # all at the paper's T
    squares = [ln for ln in ax.lines if ln.get_marker() == "s"]
    assert len(squares) == len(laws)
    xs = [ln.get_transform().transform(np.column_stack(ln.get_data()))[0, 0] for ln in squares]
    ys = [ln.get_transform().transform(np.column_stack(ln.get_data()))[0, 1] for ln in squares]
    pts = np.column_stack([xs, ys])
    gaps = [np.hypot(*(pts[i] - pts[j])) for i in range(len(pts)) for j in range(i)]
    assert min(gaps) >= 6.0  # no two markers on top of each other (pixels)
    # Infeasible laws hollow, feasible ones filled (in the table's order).
    for ln, r in zip(squares, laws, strict=True):
        hollow = ln.get_markerfacecolor() == "none"
        assert hollow == (str(r["feasible"]) != "True"), r["label"]


def test_profile_figure_of_a_real_move_is_in_si_units():
    import matplotlib.pyplot as plt

    from motionopt.plotting.profiles import profile_figure
    from motionopt.profiles.laws import peak_factors

    fig = profile_figure(h_m=6.0, T_s=4.9)
    try:
        labels = [ax.get_ylabel() for ax in fig.axes]
        assert labels == ["jerk [m/s³]", "acceleration [m/s²]", "velocity [m/s]",
                          "position [m]"]
        assert fig.axes[-1].get_xlabel() == "time [s]"
        pos = fig.axes[3].lines[0].get_ydata()
        t = fig.axes[3].lines[0].get_xdata()
        assert t[-1] == pytest.approx(4.9) and pos[-1] == pytest.approx(6.0)
        v_peak = max(np.max(ln.get_ydata()) for ln in fig.axes[2].lines[:4])
        expected = max(peak_factors(law).velocity for law in (
            "constant_acceleration", "modified_trapezoidal", "modified_sinusoidal",
            "trigonometric_jerk")) * 6.0 / 4.9
        assert v_peak == pytest.approx(expected, rel=1e-3)
    finally:
        plt.close(fig)
    norm = profile_figure()
    try:
        assert norm.axes[2].get_ylabel() == "velocity [h/T]"
    finally:
        plt.close(norm)


def test_zoom_fits_the_y_axis_to_the_window():
    from matplotlib.figure import Figure

    from motionopt.plotting.compare import _fit_y_to_window

    ax = Figure().add_subplot()
    t = np.linspace(0.0, 100.0, 10001)
    ax.plot(t, np.where(t < 50.0, 1000.0, 0.0) + np.sin(t))
    ax.set_xlim(60.0, 70.0)
    _fit_y_to_window(ax, (60.0, 70.0))
    lo, hi = ax.get_ylim()
    assert -1.2 < lo < -0.9 and 0.9 < hi < 1.2


def test_count_colour_bar_has_readable_ticks():
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure

    from motionopt.plotting.compare import count_colorbar

    fig = Figure()
    ax = fig.add_subplot()
    mesh = ax.pcolormesh(np.array([[0.5, 30.0], [2.0, 7.0]]), norm=LogNorm(0.5, 30.0))
    bar = count_colorbar(fig, mesh, ax, "cycles")
    fig.draw_without_rendering()
    ticks = [t for t in bar.ax.yaxis.get_majorticklocs() if 0.5 <= t <= 30.0]
    assert ticks == pytest.approx([0.5, 1, 2, 5, 10, 20])


def _sweep_table(rows):
    from motionopt.sweeps.journal import SweepTable

    cols = tuple(rows[0])
    return SweepTable(columns=cols, rows=tuple(rows))


def _grid_rows():
    """Two laws x two a_max fractions x two payloads; damage grows with payload."""
    rows, k = [], 0
    for law in ("modified_trapezoidal", "trigonometric_jerk"):
        for frac, v in ((0.03, 1.5), (0.06, 2.5)):
            for mass in (3000.0, 9000.0):
                d = (0.01 if law == "modified_trapezoidal" else 0.5) * frac * mass / 90.0
                rows.append({"point": k, "status": "ok", "reference.law": law,
                             "travel.max_acceleration_fraction_per_s2": frac,
                             "plant.payload.mass_kg": mass, "cycle_duration_s": 100.0 / frac,
                             "peak_velocity_m_s": v, "peak_acceleration_m_s2": v / 2,
                             "jerk_energy_normalized": 0.1 * frac * mass / 90.0,
                             "damage_miner": d})
                k += 1
    return rows


def test_spec_setting_holds_for_the_worst_payload():
    from motionopt.plotting.sweep import _worst_case

    table = _sweep_table(_grid_rows())
    law = np.array([r["reference.law"] == "modified_trapezoidal" for r in table.rows])
    lim = np.array([r["peak_velocity_m_s"] for r in table.rows])
    met = np.array([r["damage_miner"] for r in table.rows])
    glim, gmet = _worst_case(table, law, lim, met, ["travel.max_acceleration_fraction_per_s2"])
    # Each a_max design counts with its heavy-payload damage, the worst case.
    order = np.argsort(gmet)
    assert gmet[order] == pytest.approx([0.01 * 0.03 * 100.0, 0.01 * 0.06 * 100.0])
    assert list(glim[order]) == [1.5, 2.5]
    # A design that failed under one payload is allowed under no budget.
    met[0] = np.nan
    _, gmet = _worst_case(table, law, lim, met, ["travel.max_acceleration_fraction_per_s2"])
    assert np.isinf(gmet).sum() == 1


def test_heatmaps_share_one_colour_scale_per_metric(tmp_path, monkeypatch):
    import motionopt.plotting.sweep as sweep_plots

    captured = []
    monkeypatch.setattr(sweep_plots, "_save", lambda fig, stem: captured.append(fig) or [])
    sweep_plots.plot_heatmaps(_sweep_table(_grid_rows()), (
        "plant.payload.mass_kg", "travel.max_acceleration_fraction_per_s2"), tmp_path / "h")
    (fig,) = captured
    meshes = [ax.collections[0] for ax in fig.axes
              if ax.collections and ax.get_label() != "<colorbar>"]
    by_metric: dict[str, set] = {}
    for m in meshes:
        by_metric.setdefault(m.axes.get_title().split(": ")[1], set()).add(
            (m.norm.vmin, m.norm.vmax))
    assert len(by_metric) == 2 and all(len(v) == 1 for v in by_metric.values())
    import matplotlib.pyplot as plt

    plt.close(fig)


@pytest.mark.parametrize("pair", PAIRS)
def test_no_reference_marker_covers_the_knee(front_table, pair):
    # The committed front's knee lies at the paper's duration among the laws' markers
    # there; spread sideways, one of them sat on its star.
    fig, ax = _drawn(front_table, pair)
    px = fig.dpi / 72.0
    (star,) = [ln for ln in ax.lines if ln.get_marker() == "*"]
    knee = star.get_transform().transform(np.column_stack(star.get_data()))[0]
    reach = 0.5 * star.get_markersize() * px
    others = [ln for ln in ax.lines if ln.get_marker() not in ("None", "", " ", "*", "o")]
    assert len(others) >= 8
    for ln in others:
        centre = ln.get_transform().transform(np.column_stack(ln.get_data()))[0]
        assert np.hypot(*(centre - knee)) >= reach + 0.5 * ln.get_markersize() * px, \
            ln.get_marker()


def _limits_row(budget: float, t_gen: float, t_pt: float) -> SimpleNamespace:
    peaks = (2.0 + t_gen / 10, 1.0 / t_gen, 20.0 / t_gen**2)
    point = SimpleNamespace(move_duration_s=t_gen, reached=("j_max_m_s3",),
                            limits=SimpleNamespace(as_tuple=lambda: peaks))
    table = SimpleNamespace(verification=SimpleNamespace(
        move_duration_s=t_pt, v_max_m_s=peaks[0] + 0.05, a_max_m_s2=peaks[1] * 1.2,
        j_max_m_s3=peaks[2] * 2.0))
    return SimpleNamespace(
        budget=SimpleNamespace(max_damage=budget, max_jerk_energy=None,
                               describe=lambda: f"D <= {budget:g}"),
        success=True, verified=True, point=point, pointtable=table,
        pointtable_verified=True, time_saved_fraction=lambda: 1.0 - t_pt / t_gen)


def _limits_result(times: list[tuple[float, float]]) -> SimpleNamespace:
    budgets = np.geomspace(0.0014, 0.028, len(times))
    return SimpleNamespace(rows=[_limits_row(b, *t) for b, t in zip(budgets, times, strict=True)],
                           generator="ruckig", model="full", problem_name="winch",
                           move_index=0)


LIMITS_CASES = {
    # The case study's committed limits, where two budgets' labels touched: all shown.
    "five budgets": ([(5.75, 5.61), (5.02, 4.90), (4.55, 4.39), (4.17, 4.02), (3.93, 3.70)],
                     10),
    # Twice as many budgets, times closer still: the generator's times all shown, and
    # most of the point table's (one without a free place may be left out).
    "ten budgets": ([(5.8 - 0.2 * k, 5.7 - 0.2 * k) for k in range(10)], 18),
}


@pytest.mark.parametrize(("times", "shown"), LIMITS_CASES.values(), ids=LIMITS_CASES.keys())
def test_limits_time_labels_sit_by_their_marker_and_cover_no_other(times, shown):
    """The limits figure's move-time labels: each by its marker, none on another label
    or marker, all inside the axes. The rows are stand-ins with the attributes the
    figure reads; their times are those where labels at one fixed offset ran into each
    other (the generator's and the point table's close at each budget, a budget's longer
    time close to the next budget's shorter one)."""
    from matplotlib.text import Text

    from motionopt.plotting.labels import TAG_RADII_PT
    from motionopt.plotting.limits import limits_figure

    fig = limits_figure(_limits_result(times))
    fig.draw_without_rendering()
    ax = fig.axes[3]
    assert ax.get_ylabel() == "move time [s]"
    assert len(ax.texts) == 2 * len(times)
    notes = [t for t in ax.texts if t.get_visible()]
    assert len(notes) >= shown
    generator = {f"{gen:.2f} s" for gen, _ in times}
    assert generator <= {t.get_text() for t in notes}
    frame = ax.get_window_extent()
    centres, radii = _marker_discs(fig, ax)
    boxes = [Text.get_window_extent(t) for t in notes]
    for i, (note, b) in enumerate(zip(notes, boxes, strict=True)):
        assert frame.x0 <= b.x0 and b.x1 <= frame.x1 and frame.y0 <= b.y0 \
            and b.y1 <= frame.y1, note.get_text()
        assert not any(b.overlaps(o) for j, o in enumerate(boxes) if j != i), note.get_text()
        own = ax.transData.transform(note.xy)
        assert _distance_to(b, own) <= (TAG_RADII_PT[-1] + 1.0) * fig.dpi / 72.0, \
            note.get_text()
        assert not np.any(_reached(b, centres, radii)), note.get_text()
    # The labels say the times and the point table's saving, each at its own marker.
    expected = {(round(gen, 6), f"{gen:.2f} s") for gen, _ in times} | {
        (round(pt, 6), f"{pt:.2f} s ({-100 * (1 - pt / gen):+.1f} %)") for gen, pt in times}
    assert {(round(t.xy[1], 6), t.get_text()) for t in notes} <= expected
