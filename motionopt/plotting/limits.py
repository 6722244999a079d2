"""The spec-setting figure of ``motionopt limits``: drive limits against the budget.

Four panels share the budget axis: the largest v_max, a_max and j_max to give the
drive's generator, and the move time it then runs, beside the free-form point-table
optimum of the same budget. Only computed points are drawn (markers, no lines: nothing
is known between two budgets). The move times are labelled beside their markers, clear of
each other (:mod:`motionopt.plotting.labels`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from motionopt.plotting import write_png
from motionopt.plotting.labels import TAG_RADII_PT, place_labels

__all__ = ["plot_limits", "limits_figure"]

_LIMITS = (("v_max_m_s", "v_max [m/s]", 0), ("a_max_m_s2", "a_max [m/s²]", 1),
           ("j_max_m_s3", "j_max [m/s³]", 2))
_GENERATOR_LABELS = {"ruckig": "Ruckig (jerk-limited S-curve)"}


def _budget_axis(rows: list[Any]) -> tuple[np.ndarray, str, list[str] | None]:
    """x positions, axis label, and tick labels for budgets of both kinds (else None)."""
    kinds = {(r.budget.max_damage is not None, r.budget.max_jerk_energy is not None)
             for r in rows}
    if kinds == {(True, False)}:
        return (np.array([r.budget.max_damage for r in rows]),
                "damage budget: Miner sum of the move [-]", None)
    if kinds == {(False, True)}:
        return (np.array([r.budget.max_jerk_energy for r in rows]),
                "jerk-energy budget: normalised JE of the move [-]", None)
    return (np.arange(len(rows), dtype=float), "budget",
            [r.budget.describe().replace(", ", "\n") for r in rows])


def _label_times(ax: Any, x: np.ndarray, rows: list[Any], met: list[int],
                 pts: list[int]) -> list[Any]:
    """Label each move time (the generator's in its colour, the point table's grey, with
    its saving): the labels, the generator's first, to be placed on the final layout
    (:func:`place_labels`)."""
    generator, table = [], []
    for k in sorted(met):
        t = rows[k].point.move_duration_s
        generator.append(_time_label(ax, x[k], t, f"{t:.2f} s", "C0"))
    for k in sorted(pts):
        t = rows[k].pointtable.verification.move_duration_s
        saved = rows[k].time_saved_fraction()
        text = f"{t:.2f} s" + (f" ({-100 * saved:+.1f} %)" if math.isfinite(saved) else "")
        table.append(_time_label(ax, x[k], t, text, "0.3"))
    return generator + table


def _time_label(ax: Any, x: float, t: float, text: str, color: str) -> Any:
    """One move-time label at ``(x, t)``, with a leader line shown when placed away."""
    return ax.annotate(text, (x, t), textcoords="offset points", xytext=(7, 5), fontsize=8,
                       color=color, arrowprops={"arrowstyle": "-", "lw": 0.6, "color": color,
                                                "shrinkA": 0, "shrinkB": 4})


def plot_limits(result: Any, path: str | Path, dpi: int = 120) -> Path:
    """Draw ``result`` (a :class:`~motionopt.optimize.limits.LimitsResult`) to ``path``
    (:func:`limits_figure`)."""
    return write_png(limits_figure(result), path, dpi)


def limits_figure(result: Any) -> Any:
    """The matplotlib Figure of a :class:`~motionopt.optimize.limits.LimitsResult`.

    Filled markers: limits the generated move reaches; open markers: limits it does not
    reach (their value is the move's peak: any larger value gives the same move). Grey
    diamonds: the peaks and the duration of the point-table (free-form) optimum, which a
    drive runs from a point table, not from limits.
    """
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.ticker import NullFormatter

    rows = list(result.rows)
    x, xlabel, ticks = _budget_axis(rows)
    gen = _GENERATOR_LABELS.get(result.generator, f"{result.generator} law sized to limits")
    fig = Figure(figsize=(10.0, 7.2))
    axes = fig.subplots(2, 2, sharex=True)
    flat = axes.ravel()
    met = [k for k, r in enumerate(rows) if r.success and r.point is not None]
    pts = [k for k, r in enumerate(rows) if r.pointtable_verified]
    for ax, (name, label, idx) in zip(flat[:3], _LIMITS, strict=True):
        for k in met:
            p = rows[k].point
            value = p.limits.as_tuple()[idx]
            if not math.isfinite(value):
                continue
            reached = name in p.reached
            ax.plot(x[k], value, "o", ms=7, color="C0",
                    mfc="C0" if reached else "white", mew=1.5)
        for k in pts:
            v = rows[k].pointtable.verification
            ax.plot(x[k], (v.v_max_m_s, v.a_max_m_s2, v.j_max_m_s3)[idx], "D", ms=6,
                    color="0.45", mfc="0.75")
        ax.set_ylabel(f"largest {label}")
        ax.grid(True, alpha=0.3)
    ax_t = flat[3]
    for k in met:
        r = rows[k]
        ax_t.plot(x[k], r.point.move_duration_s, "o" if r.verified else "X", ms=7,
                  color="C0" if r.verified else "C3")
    for k in pts:
        ax_t.plot(x[k], rows[k].pointtable.verification.move_duration_s, "D", ms=6,
                  color="0.45", mfc="0.75")
    notes = _label_times(ax_t, x, rows, met, pts)
    ax_t.set_ylabel("move time [s]")
    ax_t.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel(xlabel)
        if ticks is not None:
            ax.set_xticks(x, ticks, fontsize=8)
        else:
            if x.size > 1 and x.min() > 0 and x.max() / x.min() >= 5:
                ax.set_xscale("log")
                ax.xaxis.set_minor_formatter(NullFormatter())
            # Ticks at the budgets computed, nowhere else.
            ax.set_xticks(x, [f"{b:.3g}" for b in x], rotation=30, fontsize=8)
    for ax in flat:
        ax.margins(x=0.1, y=0.12)
    handles = [
        Line2D([], [], ls="", marker="o", ms=7, color="C0",
                   label=f"{gen}: limit reached by the move"),
        Line2D([], [], ls="", marker="o", ms=7, color="C0", mfc="white", mew=1.5,
                   label="limit not reached (the move's peak; any larger value: same move)"),
        Line2D([], [], ls="", marker="D", ms=6, color="0.45", mfc="0.75",
                   label="point-table (free-form) optimum of the same budget: its peaks "
                         "and move time (%: against the generator's)"),
    ]
    if any(not rows[k].verified for k in met):
        handles.append(Line2D([], [], ls="", marker="X", ms=7, color="C3",
                                  label="move not verified by the full model"))
    fig.legend(handles=handles, loc="lower center", ncol=1, fontsize=8.5, frameon=False)
    unmet = [r.budget.describe() for r in rows if not r.success]
    where = ("every move simulated on the full model" if result.model == "full" else
             f"searched on the {result.model} model, verified on the full model")
    title = (f"Drive limits within a budget ({result.problem_name}, move "
             f"{result.move_index}): {gen}, {where}")
    if unmet:
        title += f"\nnot met (no point): {'; '.join(unmet)}"
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0.0, 0.11, 1.0, 1.0))
    # Each time label beside its marker, clear of the others and of every marker (two
    # budgets' labels ran into each other where their times were close); where budgets
    # crowd, the generator's times first, and a label with no free place is left out
    # (the table has every time).
    fig.draw_without_rendering()
    place_labels(fig, ax_t, [(note, TAG_RADII_PT) for note in notes], drop_colliding=True)
    return fig
