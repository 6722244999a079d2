"""Pareto front of one move: cycle time against jerk energy and damage.

Epsilon-constraint scalarisation on the cycle time: first the shortest feasible move,
then for a grid of time budgets ``T_k`` from it up to ``1.6 T_ref`` the design that
minimises ``JE / JE_ref + D / D_ref`` subject to ``T <= T_k``, each search warm-started
from the best design found so far within its budget (so the front is monotone). Only the
verified, non-dominated optima are kept. Every point is verified by a full-model simulation
with exact metrics; the four laws are evaluated the same way and compared by dominance.

The comparison with the laws is made under the same limits. At the paper's comparison
duration every law ends its move with more residual vibration than the problem's
``[optimize]`` limits allow, so no feasible design can be as short as they are; they
are reported there, and also at their own *shortest feasible duration* (the shortest T
on a 1 % grid, refined by bisection, at which the law meets every limit). For each law
at that duration the front gets one more epsilon-constraint point, ``min JE/JE_ref +
D/D_ref`` s.t. ``T <= T_law, JE <= JE_law, D <= D_law``, started from the law itself (a
member of the family): the front point that dominates it, if the search can improve on
the law. The headline claim is that it can, for every law, by a margin worth having.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from motionopt.dominance import knee_index, non_dominated_mask
from motionopt.errors import ParameterError, SolverError
from motionopt.optimize.api import OptimumResult, optimize_move, reference_scales
from motionopt.optimize.evaluate import DesignEvaluation, evaluate_design
from motionopt.optimize.family import law_parameters
from motionopt.optimize.window import move_case

__all__ = ["ParetoFront", "pareto_front", "law_dominance", "write_pareto_results",
           "shortest_feasible_law", "CSV_COLUMNS", "LAWS"]

CSV_COLUMNS: tuple[str, ...] = (
    "label", "kind", "cycle_time_s", "jerk_energy_normalized", "damage_normalized",
    "damage_miner", "damage_surrogate", "feasible", "v_max_m_s", "a_max_m_s2", "j_max_m_s3",
    "duration_s", "rise_fraction", "fall_fraction", "shape", "cruise_fraction",
)


@dataclass(frozen=True)
class ParetoFront:
    """A verified front and the laws beside it.

    Attributes
    ----------
    success : bool
        At least two front points were found.
    status : str
    points : tuple of OptimumResult
        Front points in order of increasing time budget.
    laws : dict of str to DesignEvaluation
        The four laws at the paper's comparison duration (full model, exact metrics).
    laws_feasible : dict of str to DesignEvaluation
        The four laws at their shortest feasible duration.
    ruckig : dict of str to DesignEvaluation
        The Ruckig time-optimal move with each law's peaks (at the paper's duration).
    knee_index : int
        Index of the knee point in ``points`` (-1 without one).
    dominance : dict of str to dict
        Per law at its shortest feasible duration: whether a front point dominates it,
        and by how much (the headline comparison).
    dominance_paper : dict of str to dict
        The same against the laws at the paper's duration (not feasible designs).
    """

    success: bool
    status: str
    points: tuple[OptimumResult, ...]
    laws: dict[str, DesignEvaluation]
    laws_feasible: dict[str, DesignEvaluation]
    ruckig: dict[str, DesignEvaluation]
    knee_index: int
    dominance: dict[str, dict[str, Any]]
    dominance_paper: dict[str, dict[str, Any]]


def _objectives(ev: DesignEvaluation) -> np.ndarray:
    return np.array([ev.cycle_time_s, ev.jerk_energy_normalized, ev.damage_miner])


def law_dominance(points: tuple[OptimumResult, ...], law: DesignEvaluation) -> dict[str, Any]:
    """Whether a front point is no longer, with no more jerk energy and damage than ``law``.

    Returns the best such point's relative margins (negative: better than the law), or,
    without one, the smallest excess over the law among the front points.
    """
    target = _objectives(law)
    best, best_gap = None, math.inf
    for i, p in enumerate(points):
        rel = _objectives(p.verification) / target - 1.0
        gap = float(np.max(rel))
        if gap < best_gap:
            best, best_gap = (i, rel), gap
    if best is None:
        return {"dominated": False, "point": -1}
    i, rel = best
    return {
        "dominated": bool(best_gap <= 0.0),
        "point": i,
        "relative_time": float(rel[0]),
        "relative_jerk_energy": float(rel[1]),
        "relative_damage_miner": float(rel[2]),
    }


LAWS: tuple[str, ...] = ("constant_acceleration", "modified_trapezoidal",
                         "modified_sinusoidal", "trigonometric_jerk")


def shortest_feasible_law(problem: Any, case: Any, law: str, *, model: str = "full",
                          step: float = 0.01, max_factor: float = 2.0,
                          at_reference: DesignEvaluation | None = None
                          ) -> tuple[Any, DesignEvaluation]:
    """The shortest duration at which ``law`` meets every ``[optimize]`` limit.

    A scan upwards from the paper's comparison duration in steps of ``step`` (relative),
    then bisection between the last infeasible and the first feasible duration to 0.1 %
    (residual vibration is not monotone in T, so the scan, not bisection alone, decides
    which feasible window is the first).

    Parameters
    ----------
    at_reference : DesignEvaluation, optional
        The law's evaluation at the comparison duration on ``model``, when the caller
        has it (the scan's first point is then not simulated again).

    Returns
    -------
    (FamilyParams, DesignEvaluation)

    Raises
    ------
    SolverError
        No feasible duration up to ``max_factor`` times the comparison duration.
    """
    ref = problem.reference

    def at(T: float) -> tuple[Any, DesignEvaluation]:
        params = law_parameters(law, T, ref.blend_fraction, ref.cruise_fraction)
        if T == case.reference_duration_s and at_reference is not None:
            return params, at_reference
        return params, evaluate_design(problem, case, params, model)

    t0 = case.reference_duration_s
    lo, hi, found = t0, None, None
    for k in range(int(round((max_factor - 1.0) / step)) + 1):
        T = t0 * (1.0 + k * step)
        params, ev = at(T)
        if ev.success and ev.feasible:
            hi, found = T, (params, ev)
            break
        lo = T
    if found is None:
        raise SolverError(f"{law}: no feasible duration up to {max_factor * t0:.3f} s "
                          "(the [optimize] limits)")
    if hi > t0:
        while hi - lo > 1e-3 * t0:
            mid = 0.5 * (lo + hi)
            params, ev = at(mid)
            if ev.success and ev.feasible:
                hi, found = mid, (params, ev)
            else:
                lo = mid
    return found


def _ruckig_references(problem: Any, case: Any) -> dict[str, DesignEvaluation]:
    from motionopt.optimize.evaluate import evaluate_trajectory
    from motionopt.profiles.ruckig_ref import ruckig_for_law

    ref = problem.reference
    out = {}
    for law in LAWS:
        fastest, _ = ruckig_for_law(law, case.displacement_m, case.reference_duration_s,
                                    ref.blend_fraction, ref.cruise_fraction,
                                    x0=case.start_position_m)
        out[law] = evaluate_trajectory(problem, case, fastest, "full")
    return out


def _knee(points: tuple[OptimumResult, ...]) -> int:
    if len(points) < 3:
        return -1
    f = np.array([_objectives(p.verification) for p in points])
    return int(knee_index(f))


def pareto_front(
    problem: Any,
    *,
    points: int = 15,
    model: str = "full",
    move_index: int = 0,
    max_evaluations: int = 150,
    progress: bool = False,
) -> ParetoFront:
    """Compute the verified front of one move (see the module docstring).

    Raises
    ------
    ParameterError
        Fewer than 2 points.
    SolverError
        If not even the shortest move is feasible.
    """
    if points < 2:
        raise ParameterError(f"points = {points}: expected >= 2")
    case = move_case(problem, move_index)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=points + 2 * len(LAWS), desc="pareto", unit="point")

    def tick() -> None:
        if bar is not None:
            bar.update(1)

    fastest = optimize_move(problem, objective="time", model=model, move_index=move_index,
                            max_evaluations=max_evaluations)
    tick()
    # The laws first: each at its shortest feasible duration, and the front point that
    # dominates it (started from the law, a feasible member of the family).
    laws, laws_feasible, law_points = {}, {}, []
    ref = problem.reference
    refs = reference_scales(problem, case)
    for law in LAWS:
        params = law_parameters(law, case.reference_duration_s, ref.blend_fraction,
                                ref.cruise_fraction)
        laws[law] = evaluate_design(problem, case, params, "full")
        try:
            lp, lev = shortest_feasible_law(problem, case, law, at_reference=laws[law])
        except SolverError:
            tick()
            tick()
            continue
        laws_feasible[law] = lev
        tick()
        # Weights normalised by the law's own values: improve both in proportion.
        w_law = (0.0, refs[1] / lev.jerk_energy_normalized, refs[2] / lev.damage_miner)
        try:
            law_points.append(optimize_move(
                problem, objective="weighted", weights=w_law,
                max_time_s=lev.cycle_time_s, max_jerk_energy=lev.jerk_energy_normalized,
                max_damage=lev.damage_miner, model=model, move_index=move_index,
                max_evaluations=max_evaluations, start=lp))
        except SolverError:
            pass
        tick()

    def trade(p: OptimumResult) -> float:
        v = p.verification
        return v.jerk_energy_normalized / refs[1] + v.damage_miner / refs[2]

    t_lo = fastest.params.duration_s
    t_hi = max(1.6 * case.reference_duration_s, 1.2 * t_lo)
    out = [fastest]
    for t_k in np.linspace(t_lo, t_hi, points)[1:]:
        # Warm start: the best point found so far within this budget (so each budget's
        # optimum is at least as good as every shorter point: the front is monotone).
        within = [p for p in out + law_points if p.verification.cycle_time_s <= t_k]
        start = min(within, key=trade).params
        try:
            out.append(optimize_move(problem, objective="weighted", weights=(0.0, 1.0, 1.0),
                                     max_time_s=float(t_k), model=model,
                                     move_index=move_index, max_evaluations=max_evaluations,
                                     start=start))
        except SolverError:
            pass
        tick()
    if bar is not None:
        bar.close()
    found = [p for p in out + law_points if p.verified]
    dropped = [p for p in out + law_points if not p.verified]
    why = (f"; {len(dropped)} unverified optima left out"
           + (f" (the shortest move: {', '.join(fastest.unverified_reasons())})"
              if not fastest.verified else "")) if dropped else ""
    keep = (non_dominated_mask(np.array([_objectives(p.verification) for p in found]))
            if found else np.zeros(0, dtype=bool))
    # Only the non-dominated, verified optima make the front (a COBYLA point that another
    # point beats in all three objectives is not on it).
    pts = tuple(sorted((p for p, k in zip(found, keep, strict=True) if k),
                       key=lambda p: p.verification.cycle_time_s))
    dominance = {name: law_dominance(pts, ev) for name, ev in laws_feasible.items()}
    return ParetoFront(
        success=len(pts) >= 2,
        status=(f"{len(pts)} non-dominated of {len(out)} budget and {len(law_points)} "
                f"law-targeted optima ({points} budgets){why}"),
        points=pts,
        laws=laws,
        laws_feasible=laws_feasible,
        ruckig=_ruckig_references(problem, case),
        knee_index=_knee(pts),
        dominance=dominance,
        dominance_paper={name: law_dominance(pts, ev) for name, ev in laws.items()},
    )


def _freeform_gap(problem: Any, case: Any, front: ParetoFront, max_evaluations: int) -> Any:
    """The free-form (piecewise-linear jerk) time optimum, started from the family's."""
    from motionopt.optimize.freeform import freeform_optimize
    from motionopt.optimize.spec import objective_spec

    if not front.points:
        return None
    try:
        res = freeform_optimize(problem, case, objective_spec("time"),
                                reference_scales(problem, case), front.points[0].params,
                                model="full", max_evaluations=max_evaluations)
    except SolverError:
        return None
    return res if res.success and res.evaluation.feasible else None


def _row(label: str, kind: str, ev: DesignEvaluation, params: Any) -> list[Any]:
    pd = params.as_dict() if params is not None else dict.fromkeys(
        ("duration_s", "rise_fraction", "fall_fraction", "shape", "cruise_fraction"), math.nan)
    return [label, kind, ev.cycle_time_s, ev.jerk_energy_normalized, ev.damage_normalized,
            ev.damage_miner, ev.damage_surrogate, ev.feasible, ev.v_max_m_s, ev.a_max_m_s2,
            ev.j_max_m_s3, *pd.values()]


def write_pareto_results(problem: Any, out_dir: str | Path, *, points: int = 15,
                         model: str = "full", progress: bool = False,
                         max_evaluations: int = 150) -> list[Path]:
    """Compute the case study's front and write ``pareto.csv``, ``pareto.json`` and figures.

    Returns
    -------
    list of Path
        The files written (each atomically).
    """
    from motionopt.fileio import atomic_write_text, dumps_json, write_csv
    from motionopt.plotting.pareto import plot_pareto

    front = pareto_front(problem, points=points, model=model, progress=progress,
                         max_evaluations=max_evaluations)
    if not front.success:
        raise SolverError(f"pareto: no front: {front.status}; no file written")
    out = Path(out_dir)
    rows = [_row(f"front_{i}", "knee" if i == front.knee_index else "front", p.verification,
                 p.params) for i, p in enumerate(front.points)]
    case = move_case(problem)
    ref = problem.reference
    for name, ev in front.laws.items():
        rows.append(_row(name, "law", ev, law_parameters(
            name, case.reference_duration_s, ref.blend_fraction, ref.cruise_fraction)))
    for name, ev in front.laws_feasible.items():
        rows.append(_row(f"{name}_feasible", "law_feasible", ev, law_parameters(
            name, ev.cycle_time_s, ref.blend_fraction, ref.cruise_fraction)))
    for name, ev in front.ruckig.items():
        rows.append(_row(f"ruckig_{name}", "ruckig", ev, None))
    freeform = _freeform_gap(problem, case, front, max(2 * max_evaluations, 40))
    if freeform is not None:
        rows.append(_row("freeform_time_optimum", "freeform", freeform.evaluation, None))
    paths = [write_csv(out / "pareto.csv", CSV_COLUMNS, rows)]
    summary = {
        "freeform_time_optimum": None if freeform is None else {
            "status": freeform.status,
            "feasible": freeform.evaluation.feasible,
            "cycle_time_s": freeform.evaluation.cycle_time_s,
            "family_cycle_time_s": front.points[0].verification.cycle_time_s,
            "relative_to_family": (freeform.evaluation.cycle_time_s
                                   / front.points[0].verification.cycle_time_s - 1.0),
            "jerk_nodes": len(freeform.params.jerk_nodes_m_s3),
            "note": "COBYLA from the family's time optimum: a local optimum, so a lower "
                    "bound on how far the family is from the best profile",
        },
        "status": front.status,
        "knee_index": front.knee_index,
        "dominance": front.dominance,
        "dominance_at_paper_duration": front.dominance_paper,
        "references": reference_scales(problem, case),
        "note": "front points meet the [optimize] end-of-move limits; 'dominance' compares "
                "them with each law at its shortest feasible duration (same limits), "
                "'dominance_at_paper_duration' with the laws at the paper's duration, "
                "where they violate the residual-vibration limits",
        "damage_measure": "the damage objective, the dominance and the figures use "
                          "damage_miner (Miner sum of the move, rated-cycle equivalents); "
                          "damage_normalized is the paper's DTN (a mean per cycle), kept "
                          "for comparison with its Table II, not an objective",
    }
    paths.append(atomic_write_text(out / "pareto.json", dumps_json(summary) + "\n"))
    paths += plot_pareto(rows, CSV_COLUMNS, out)
    return paths
