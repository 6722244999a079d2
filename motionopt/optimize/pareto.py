"""Pareto front of one move: move duration against jerk energy and damage.

The front comes from warm-started epsilon-constraint sweeps of the collocation
(:func:`motionopt.optimize.api.optimize_move`), every point verified on the full model:

1. the shortest move (``min T``);
2. over time: for budgets ``T_k`` from ``1.6 T_ref`` down towards it (the paper's
   comparison duration ``T_ref`` among them), ``min JE s.t. T <= T_k`` and
   ``min D s.t. T <= T_k``, each warm-started from the previous (longer) budget's
   optimum;
3. over damage at the paper's duration: ``min JE s.t. T <= T_ref, D <= D_k`` for damage
   budgets between the two optima there (the three-objective trade-off at that
   duration);
4. for each law at its shortest feasible duration, the point aimed at it:
   ``min JE/JE_law + D/D_law s.t. T <= T_law``.

Only the verified, non-dominated optima make the front (``D`` is the Miner sum of the
move throughout). The four laws are evaluated on the full model at the paper's duration,
where they break the end-of-move limits, and at their own shortest feasible duration (a
1 % scan refined by bisection); the Ruckig references and the family's time optimum
(the black box, :mod:`motionopt.optimize.blackbox`) go on the same axes. A failed or
unverified optimum is counted and said, never kept.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from motionopt.dominance import knee_index, non_dominated_mask
from motionopt.errors import ParameterError, SolverError
from motionopt.optimize.api import OptimumResult, optimize_move, reference_scales
from motionopt.optimize.blackbox import scalarise
from motionopt.optimize.evaluate import DesignEvaluation, evaluate_design
from motionopt.optimize.family import FamilyTrajectory, law_parameters
from motionopt.optimize.spec import objective_spec
from motionopt.optimize.window import MoveCase, move_case

__all__ = ["ParetoFront", "FrontRow", "pareto_front", "law_dominance", "write_pareto_results",
           "shortest_feasible_law", "CSV_COLUMNS", "LAWS", "MIN_POINTS", "front_rows"]

LAWS: tuple[str, ...] = ("constant_acceleration", "modified_trapezoidal",
                         "modified_sinusoidal", "trigonometric_jerk")

#: Fewest optima of a front: the shortest move, one time budget (two objectives) and one
#: damage budget.
MIN_POINTS = 4

CSV_COLUMNS: tuple[str, ...] = (
    "label", "kind", "objective", "move_duration_s", "jerk_energy_normalized",
    "damage_normalized", "damage_miner", "damage_surrogate", "feasible", "verified",
    "v_max_m_s", "a_max_m_s2", "j_max_m_s3",
)


@dataclass(frozen=True)
class ParetoFront:
    """A verified front and the references beside it.

    Attributes
    ----------
    success : bool
        At least two front points were found.
    status : str
        How many optima were solved, verified, kept; why any were left out.
    points : tuple of OptimumResult
        The verified non-dominated optima in order of increasing duration (equal to
        the millisecond: by increasing JE).
    laws : dict of str to DesignEvaluation
        The four laws at the paper's comparison duration (full model, exact metrics).
    laws_feasible : dict of str to DesignEvaluation
        The four laws at their shortest feasible duration.
    ruckig : dict of str to (DesignEvaluation, Trajectory)
        The Ruckig time-optimal move with each law's peaks (at the paper's duration).
    family : OptimumResult or None
        The family's time optimum (black box), None if it failed.
    knee_index : int
        Index of the knee point in ``points`` (-1 without one).
    dominance, dominance_paper : dict of str to dict
        Per law at its shortest feasible duration (at the paper's duration): whether a
        front point dominates it, and by how much (:func:`law_dominance`).
    paper_duration : dict
        The best verified free-form moves within the paper's duration against each law
        there, on JE and on damage (:func:`_paper_duration_comparison`).
    left_out : tuple of str
        One line per optimum that failed or was not verified.
    wall_time_s : float
    """

    success: bool
    status: str
    points: tuple[OptimumResult, ...]
    laws: dict[str, DesignEvaluation]
    laws_feasible: dict[str, DesignEvaluation]
    ruckig: dict[str, tuple[DesignEvaluation, Any]]
    family: OptimumResult | None
    knee_index: int
    dominance: dict[str, dict[str, Any]]
    dominance_paper: dict[str, dict[str, Any]]
    paper_duration: dict[str, Any]
    left_out: tuple[str, ...] = ()
    wall_time_s: float = 0.0
    case: MoveCase | None = field(default=None, repr=False)


def _objectives(ev: DesignEvaluation) -> np.ndarray:
    return np.array([ev.move_duration_s, ev.jerk_energy_normalized, ev.damage_miner])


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
        "relative_move_duration": float(rel[0]),
        "relative_jerk_energy": float(rel[1]),
        "relative_damage_miner": float(rel[2]),
    }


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


def _law_trajectory(problem: Any, case: MoveCase, law: str, duration_s: float) -> Any:
    ref = problem.reference
    return FamilyTrajectory(case.displacement_m, law_parameters(
        law, duration_s, ref.blend_fraction, ref.cruise_fraction), x0=case.start_position_m)


def _ruckig_references(problem: Any, case: Any) -> dict[str, tuple[DesignEvaluation, Any]]:
    from motionopt.optimize.evaluate import evaluate_trajectory
    from motionopt.profiles.ruckig_ref import ruckig_for_law

    ref = problem.reference
    out = {}
    for law in LAWS:
        fastest, _ = ruckig_for_law(law, case.displacement_m, case.reference_duration_s,
                                    ref.blend_fraction, ref.cruise_fraction,
                                    x0=case.start_position_m)
        out[law] = (evaluate_trajectory(problem, case, fastest, "full"), fastest)
    return out


def _knee(points: tuple[OptimumResult, ...]) -> int:
    if len(points) < 3:
        return -1
    f = np.array([_objectives(p.verification) for p in points])
    return int(knee_index(f))


def _budgets(points: int, t_min: float, t_ref: float) -> tuple[np.ndarray, int]:
    """The time budgets of the sweeps (the paper's duration among them when it lies in
    the range) and the number of damage budgets, for ``points`` optima in all."""
    n_time = max(1, (points - 1) // 3)
    n_damage = max(1, points - 1 - 2 * n_time)
    t_hi = max(1.6 * t_ref, 1.2 * t_min)
    grid = np.linspace(t_min, t_hi, n_time + 1)[1:]
    if t_min < t_ref < t_hi and not np.any(np.isclose(grid, t_ref, rtol=1e-6)):
        # The budget nearest the paper's duration moves onto it.
        grid[int(np.argmin(np.abs(grid - t_ref)))] = t_ref
    return np.sort(grid), n_damage


def pareto_front(
    problem: Any,
    *,
    points: int = 15,
    move_index: int = 0,
    progress: bool = False,
    aim_at_laws: bool = True,
    family: bool = True,
    scan_step: float = 0.01,
) -> ParetoFront:
    """Compute the verified front of one move (see the module docstring).

    Parameters
    ----------
    problem : Problem
    points : int
        Optima the sweeps solve (>= :data:`MIN_POINTS`): the shortest move, two per time
        budget, the rest damage budgets at the paper's duration; the law-targeted points
        come on top. Only the verified non-dominated ones are kept.
    move_index : int
    progress : bool
        Show a progress bar on stderr.
    aim_at_laws : bool
        Solve the point aimed at each feasible law (step 4).
    family : bool
        Add the family's time optimum (the black box) on the same axes.
    scan_step : float
        Relative step of the scan for each law's shortest feasible duration
        (:func:`shortest_feasible_law`).

    Raises
    ------
    ParameterError
        Fewer than :data:`MIN_POINTS` points.
    SolverError
        If not even the shortest move is solved.
    """
    if isinstance(points, bool) or not isinstance(points, int) or points < MIN_POINTS:
        raise ParameterError(f"points = {points!r}: expected an integer >= {MIN_POINTS}")
    t_start = time.perf_counter()
    case = move_case(problem, move_index)
    refs = reference_scales(problem, case)
    t_ref = case.reference_duration_s
    # Laws at the paper's duration and at their shortest feasible one: the scans are
    # simulations (each ~0.03 s), done first so the progress bar's total is known.
    laws = {law: evaluate_design(problem, case, law_parameters(
        law, t_ref, problem.reference.blend_fraction, problem.reference.cruise_fraction),
        "full") for law in LAWS}
    laws_feasible: dict[str, DesignEvaluation] = {}
    for law in LAWS:
        try:
            _, laws_feasible[law] = shortest_feasible_law(problem, case, law, step=scan_step,
                                                          at_reference=laws[law])
        except SolverError:
            pass
    bar = _progress(progress, points + (len(laws_feasible) if aim_at_laws else 0)
                    + (1 if family else 0))
    solved: list[OptimumResult] = []
    left_out: list[str] = []

    def run(label: str, **kw: Any) -> OptimumResult | None:
        try:
            res = optimize_move(problem, move_index=move_index,
                                retry_from=[r for r in solved if r.verified], **kw)
        except SolverError as exc:
            left_out.append(f"{label}: {exc}")
            res = None
        else:
            solved.append(res)
            if not res.verified:
                left_out.append(f"{label}: not verified ({', '.join(res.unverified_reasons())})")
        bar(1)
        return res

    fastest = run("shortest move", objective="time")
    if fastest is None or not fastest.verified:
        bar(None)
        raise SolverError(f"pareto: the shortest move was not solved and verified "
                          f"({left_out[-1] if left_out else 'unknown'}); no front")
    grid, n_damage = _budgets(points, fastest.verification.move_duration_s, t_ref)
    at_paper: dict[str, OptimumResult] = {}
    for objective in ("jerk", "damage"):
        # From the longest budget down: the previous optimum is then a near neighbour
        # that the tighter bound moves a little (a warm start), where the climb from the
        # time optimum would have to reshape the move entirely.
        prev: OptimumResult | None = None
        for t_k in grid[::-1]:
            res = run(f"min {objective} s.t. T <= {t_k:.4g} s", objective=objective,
                      max_time_s=float(t_k), start=prev)
            if res is not None and res.verified:
                prev = res
                if np.isclose(t_k, t_ref, rtol=1e-9):
                    at_paper[objective] = res
    # Damage budgets at the paper's duration, between its min-JE and min-D optima.
    if len(at_paper) == 2:
        d_hi = at_paper["jerk"].verification.damage_miner
        d_lo = at_paper["damage"].verification.damage_miner
        prev = at_paper["jerk"]
        for d_k in np.geomspace(d_hi, d_lo, n_damage + 2)[1:-1] if d_hi > d_lo else []:
            res = run(f"min jerk s.t. T <= {t_ref:.4g} s, D <= {d_k:.4g}", objective="jerk",
                      max_time_s=t_ref, max_damage=float(d_k), start=prev)
            if res is not None and res.verified:
                prev = res
    else:
        bar(n_damage)
    # One point aimed at each feasible law.
    for law, ev in (laws_feasible if aim_at_laws else {}).items():
        weights = (0.0, refs[1] / ev.jerk_energy_normalized, refs[2] / ev.damage_miner)
        aim = objective_spec("weighted", weights=weights, max_time_s=ev.move_duration_s)
        near = [r for r in solved if r.verified
                and r.verification.move_duration_s <= ev.move_duration_s]
        # From the verified optimum best by this point's own objective (exact values):
        # nearer the optimum's shape than the nearest in duration (measured on the case
        # study: 5-22 instead of 20-38 IPOPT iterations a point).
        start = min(near, key=lambda r: scalarise(r.verification, aim, refs)) \
            if near else None
        # No JE or D bound: the law's own values would make the NLP infeasible where the
        # plant's sharp friction adds jerk the NLP does not see; the verdict against the
        # law is taken on the exact metrics (:func:`law_dominance`).
        run(f"aimed at {law}", objective="weighted", weights=weights,
            max_time_s=ev.move_duration_s, start=start)
    family_optimum = None
    if family:
        try:
            family_optimum = optimize_move(problem, objective="time", method="blackbox",
                                           move_index=move_index)
        except SolverError as exc:
            left_out.append(f"family time optimum (black box): {exc}")
        bar(1)
    bar(None)
    found = [p for p in solved if p.verified]
    keep = (non_dominated_mask(np.array([_objectives(p.verification) for p in found]))
            if found else np.zeros(0, dtype=bool))
    # By duration to the millisecond, then by JE: the many points at one time budget
    # (their durations differ by IPOPT's tolerance, ~3e-5 s) run along its JE-D trade-off.
    pts = tuple(sorted((p for p, k in zip(found, keep, strict=True) if k),
                       key=lambda p: (round(p.verification.move_duration_s, 3),
                                      p.verification.jerk_energy_normalized)))
    status = (f"{len(pts)} non-dominated of {len(found)} verified optima "
              f"({len(solved)} solved, {len(left_out)} left out: failed or not verified)")
    return ParetoFront(
        success=len(pts) >= 2,
        status=status,
        points=pts,
        laws=laws,
        laws_feasible=laws_feasible,
        ruckig=_ruckig_references(problem, case),
        family=family_optimum,
        knee_index=_knee(pts),
        dominance={name: law_dominance(pts, ev) for name, ev in laws_feasible.items()},
        dominance_paper={name: law_dominance(pts, ev) for name, ev in laws.items()},
        paper_duration=_paper_duration_comparison(found, laws, t_ref),
        left_out=tuple(left_out),
        wall_time_s=time.perf_counter() - t_start,
        case=case,
    )


def _progress(enabled: bool, total: int) -> Callable[[int | None], None]:
    """``tick(n)`` advances a tqdm bar by ``n``; ``tick(None)`` closes it."""
    if not enabled:
        return lambda n: None
    from tqdm import tqdm

    bar = tqdm(total=total, desc="pareto", unit="optimum")

    def tick(n: int | None) -> None:
        if n is None:
            bar.close()
        else:
            bar.update(n)

    return tick


def _paper_duration_comparison(found: list[OptimumResult], laws: dict[str, DesignEvaluation],
                               t_ref: float) -> dict[str, Any]:
    """At the paper's duration: the best verified free-form moves on JE and on damage
    against each law there, and whether one move beats the best law on both."""
    within = [p for p in found if p.verification.move_duration_s <= t_ref * (1.0 + 1e-9)]
    if not within:
        return {"move_duration_s": t_ref, "points": 0}

    def summary(p: OptimumResult) -> dict[str, float]:
        v = p.verification
        return {"objective": p.spec_text, "move_duration_s": v.move_duration_s,
                "jerk_energy_normalized": v.jerk_energy_normalized,
                "damage_miner": v.damage_miner}

    best_je = min(within, key=lambda p: p.verification.jerk_energy_normalized)
    best_d = min(within, key=lambda p: p.verification.damage_miner)
    law_je = {n: ev.jerk_energy_normalized for n, ev in laws.items()}
    law_d = {n: ev.damage_miner for n, ev in laws.items()}
    both = [p for p in within if p.verification.jerk_energy_normalized <= min(law_je.values())
            and p.verification.damage_miner <= min(law_d.values())]
    per_law = {}
    for name in laws:
        beats = [p for p in within if p.verification.jerk_energy_normalized <= law_je[name]
                 and p.verification.damage_miner <= law_d[name]]
        per_law[name] = {
            "law_jerk_energy_normalized": law_je[name],
            "law_damage_miner": law_d[name],
            "law_feasible": laws[name].feasible,
            "best_jerk_energy_relative": best_je.verification.jerk_energy_normalized
            / law_je[name] - 1.0,
            "best_damage_relative": best_d.verification.damage_miner / law_d[name] - 1.0,
            "one_move_beats_it_on_both": bool(beats),
        }
    return {
        "move_duration_s": t_ref,
        "points": len(within),
        "best_jerk_energy": summary(best_je),
        "best_damage": summary(best_d),
        "laws": per_law,
        "one_move_beats_the_best_law_on_both": bool(both),
        "best_law_jerk_energy": min(law_je, key=law_je.get),
        "best_law_damage": min(law_d, key=law_d.get),
    }


# --------------------------------------------------------------------------- rows


@dataclass(frozen=True)
class FrontRow:
    """One row of the front's table and of ``pareto_points.json``.

    Attributes
    ----------
    label, kind : str
        ``front``/``knee`` (verified optima), ``law`` (paper's duration),
        ``law_feasible``, ``ruckig``, ``family``.
    objective : str
        What was optimised (empty for references).
    evaluation : DesignEvaluation
        Full-model exact metrics.
    verified : bool
    reason : str
        Why not verified (empty when verified).
    trajectory : Trajectory
        The reference (starting at t = 0).
    """

    label: str
    kind: str
    objective: str
    evaluation: DesignEvaluation
    verified: bool
    reason: str
    trajectory: Any = field(repr=False)

    def values(self) -> list[Any]:
        """The row of :data:`CSV_COLUMNS`."""
        ev = self.evaluation
        return [self.label, self.kind, self.objective, ev.move_duration_s,
                ev.jerk_energy_normalized, ev.damage_normalized, ev.damage_miner,
                ev.damage_surrogate, ev.feasible, self.verified, ev.v_max_m_s, ev.a_max_m_s2,
                ev.j_max_m_s3]


def front_rows(problem: Any, front: ParetoFront) -> list[FrontRow]:
    """The front's points, the laws, the Ruckig references and the family optimum."""
    case = front.case if front.case is not None else move_case(problem)
    rows = []
    for i, p in enumerate(front.points):
        rows.append(FrontRow(f"front_{i}", "knee" if i == front.knee_index else "front",
                             p.spec_text, p.verification, True, "", p.trajectory(case)))

    def ref_row(label: str, kind: str, ev: DesignEvaluation, traj: Any) -> FrontRow:
        why = ", ".join(ev.violations)
        return FrontRow(label, kind, "", ev, bool(ev.success and ev.feasible), why, traj)

    t_ref = case.reference_duration_s
    for name, ev in front.laws.items():
        rows.append(ref_row(name, "law", ev, _law_trajectory(problem, case, name, t_ref)))
    for name, ev in front.laws_feasible.items():
        rows.append(ref_row(f"{name}_feasible", "law_feasible", ev,
                            _law_trajectory(problem, case, name, ev.move_duration_s)))
    for name, (ev, traj) in front.ruckig.items():
        rows.append(ref_row(f"ruckig_{name}", "ruckig", ev, traj))
    if front.family is not None:
        f = front.family
        rows.append(FrontRow("family_time_optimum", "family", f.spec_text, f.verification,
                             f.verified, ", ".join(f.unverified_reasons()), f.trajectory(case)))
    return rows


# --------------------------------------------------------------------------- files


#: Sample steps of the references and torque histories in ``pareto_points.json`` [s].
REFERENCE_STEP_S = 0.02
TORQUE_STEP_S = 0.01


def _rounded(values: Any, digits: int = 5) -> list[float | None]:
    """Floats to ``digits`` significant digits (NaN as null), for compact JSON."""
    out: list[float | None] = []
    for v in np.asarray(values, dtype=float).ravel():
        out.append(None if not math.isfinite(v) else float(f"{v:.{digits}g}"))
    return out


#: The explorer's kind (``motionopt.explorer.points.KINDS``) of each kind of row: the
#: knee is a front point flagged ``knee``; "freeform" is the kind of older tables.
_EXPLORER_KIND: dict[str, str] = {
    "front": "front", "knee": "front", "law": "law", "law_feasible": "law",
    "ruckig": "ruckig", "freeform": "freeform",
}


def row_law(label: str, kind: str) -> str:
    """The law a table row stands for (its label without the kind's affix), else ""."""
    if kind == "ruckig":
        return label.removeprefix("ruckig_")
    if kind == "law_feasible":
        return label.removesuffix("_feasible")
    return label if kind == "law" else ""


def explorer_kind(kind: str, label: str) -> tuple[str, str]:
    """The explorer's (kind, group) of a table row: the group is the row's law, which
    colours and tags its markers ("" for the optima and the family)."""
    return _EXPLORER_KIND.get(kind, "family"), row_law(label, kind)


def point_records(rows: list[FrontRow]) -> list[dict[str, Any]]:
    """What the browser explorer needs of each row, in its record format
    (:mod:`motionopt.explorer.points`): metrics, verdict, the reference (t, x, v, a, j)
    and, for verified rows, the simulated gearbox input torque (t, T); the table's kind
    and the exact profile parameters ride along (the explorer shows them)."""
    out = []
    for r in rows:
        ev, traj = r.evaluation, r.trajectory
        T = float(traj.duration_s)
        t = np.linspace(0.0, T, max(2, int(math.ceil(T / REFERENCE_STEP_S)) + 1))
        kin = traj.sample(float(traj.t_start_s) + t)
        kind, group = explorer_kind(r.kind, r.label)
        rec: dict[str, Any] = {
            "label": r.label, "kind": kind, "group": group, "knee": r.kind == "knee",
            "table_kind": r.kind, "objective": r.objective,
            "move_duration_s": ev.move_duration_s,
            "v_max_m_s": ev.v_max_m_s, "a_max_m_s2": ev.a_max_m_s2, "j_max_m_s3": ev.j_max_m_s3,
            "jerk_energy_normalized": ev.jerk_energy_normalized,
            "damage_miner": ev.damage_miner, "feasible": ev.feasible, "verified": r.verified,
            "reason": r.reason,
            "profile": _profile_of(traj),
            "reference": {"t_s": _rounded(t), "position_m": _rounded(kin.position, 6),
                          "velocity_m_s": _rounded(kin.velocity),
                          "acceleration_m_s2": _rounded(kin.acceleration),
                          "jerk_m_s3": _rounded(kin.jerk)},
        }
        if r.verified and ev.torque_history is not None:
            th, tq = ev.torque_history
            grid = np.arange(float(th[0]), float(th[-1]) + 1e-12, TORQUE_STEP_S)
            rec["torque"] = {"t_s": _rounded(grid),
                             "torque_Nm": _rounded(np.interp(grid, th, tq)),
                             "signal": "gearbox input"}
        out.append(rec)
    return out


def _profile_of(traj: Any) -> dict[str, Any] | None:
    """The exact parameters of a row's reference (None for a Ruckig trajectory): a
    free-form move (``FreeformParams``: T and the interval jerks, full precision, so it
    can be rebuilt and exported exactly) or a family member (a law)."""
    from motionopt.optimize.family import FamilyParams
    from motionopt.optimize.freeform import FreeformParams

    params = getattr(traj, "params", None)
    if isinstance(params, FreeformParams):
        return {"kind": "freeform", **params.as_dict()}
    if isinstance(params, FamilyParams):
        return {"kind": "family", **params.as_dict()}
    return None


def _scalar(v: Any) -> Any:
    return float(f"{v:.6g}") if isinstance(v, float) and math.isfinite(v) else v


def pareto_summary(problem: Any, front: ParetoFront) -> dict[str, Any]:
    """The document of ``pareto.json``."""
    case = front.case if front.case is not None else move_case(problem)
    fam = front.family
    fastest = front.points[0].verification if front.points else None
    return {
        "status": front.status,
        "knee_index": front.knee_index,
        "dominance": front.dominance,
        "dominance_at_paper_duration": front.dominance_paper,
        "paper_duration": front.paper_duration,
        "family_time_optimum": None if fam is None else {
            "move_duration_s": fam.verification.move_duration_s,
            "verified": fam.verified,
            "freeform_shortest_move_s": None if fastest is None else fastest.move_duration_s,
            "freeform_relative_to_family": None if fastest is None else
            fastest.move_duration_s / fam.verification.move_duration_s - 1.0,
        },
        "references": dict(zip(("T_ref_s", "jerk_energy_ref", "damage_ref"),
                               reference_scales(problem, case), strict=True)),
        "left_out": list(front.left_out),
        "wall_time_s": front.wall_time_s,
        "note": "front points are free-form moves from the collocation, each verified on "
                "the full model with exact metrics; 'dominance' compares them with each "
                "law at its shortest feasible duration (same limits), "
                "'dominance_at_paper_duration' with the laws at the paper's duration, "
                "where they violate the end-of-move limits",
        "damage_measure": "the damage objective, the dominance and the figures use "
                          "damage_miner (Miner sum of the move, rated-cycle equivalents); "
                          "damage_normalized is the paper's DTN (a mean per cycle), kept "
                          "for comparison with its Table II, not an objective",
    }


def pareto_readme(problem: Any, front: ParetoFront, rows: list[FrontRow]) -> str:
    """The text of ``pareto/README.md``: every number computed from ``front``."""
    case = front.case if front.case is not None else move_case(problem)
    t_ref = case.reference_duration_s
    lines = [
        f"# Pareto front of {problem.name}, move {case.move_index} ({case.displacement_m:+g} m)",
        "",
        "Computed by `motionopt pareto` (the collocation with a free-form reference; every "
        "point simulated on the full plant and counted with the exact rainflow damage and "
        "jerk energy). Do not edit: it is regenerated with the front.",
        "",
        f"{front.status}.",
        "",
        "| point | objective | T [s] | JE [-] | Miner damage [-] | v_max [m/s] | "
        "a_max [m/s^2] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if r.kind in ("front", "knee"):
            ev = r.evaluation
            lines.append(f"| {r.label}{' (knee)' if r.kind == 'knee' else ''} | "
                         f"{r.objective} | {ev.move_duration_s:.3f} | "
                         f"{ev.jerk_energy_normalized:.4g} | {ev.damage_miner:.4g} | "
                         f"{ev.v_max_m_s:.3f} | {ev.a_max_m_s2:.3f} |")
    lines += ["", "## The laws", "",
              "| law | duration | T [s] | JE [-] | Miner damage [-] | meets the limits | "
              "dominated by a front point |", "|---|---|---|---|---|---|---|"]
    for name in LAWS:
        for which, ev, dom in (
                ("the paper's", front.laws.get(name), front.dominance_paper.get(name)),
                ("shortest feasible", front.laws_feasible.get(name), front.dominance.get(name))):
            if ev is None:
                continue
            d = "yes" if dom and dom.get("dominated") else "no"
            if dom and dom.get("point", -1) >= 0:
                d += (f" (best front point relative to the law: T "
                      f"{100 * dom['relative_move_duration']:+.1f} %, JE "
                      f"{100 * dom['relative_jerk_energy']:+.1f} %, D "
                      f"{100 * dom['relative_damage_miner']:+.1f} %)")
            lines.append(f"| {name} | {which} | {ev.move_duration_s:.3f} | "
                         f"{ev.jerk_energy_normalized:.4g} | {ev.damage_miner:.4g} | "
                         f"{'yes' if ev.feasible else 'no: ' + ', '.join(ev.violations)} | "
                         f"{d} |")
    pd = front.paper_duration
    lines += ["", f"## At the paper's duration, T = {t_ref:.3f} s", ""]
    if pd.get("points", 0):
        bj, bd = pd["best_jerk_energy"], pd["best_damage"]
        lines += [
            f"The best verified free-form moves within it: on jerk energy JE "
            f"{bj['jerk_energy_normalized']:.4g} (Miner {bj['damage_miner']:.4g}, "
            f"{bj['objective']}); on damage Miner {bd['damage_miner']:.4g} (JE "
            f"{bd['jerk_energy_normalized']:.4g}, {bd['objective']}).",
            "",
            "| law | law JE [-] | law Miner [-] | law meets the limits | best JE relative to the "
            "law's [%] | best damage relative to the law's [%] | one move better on both |",
            "|---|---|---|---|---|---|---|",
        ]
        for name, c in pd["laws"].items():
            lines.append(f"| {name} | {c['law_jerk_energy_normalized']:.4g} | "
                         f"{c['law_damage_miner']:.4g} | {'yes' if c['law_feasible'] else 'no'} | "
                         f"{100 * c['best_jerk_energy_relative']:+.1f} % | "
                         f"{100 * c['best_damage_relative']:+.1f} % | "
                         f"{'yes' if c['one_move_beats_it_on_both'] else 'no'} |")
        verdict = ("One verified move beats the best law on jerk energy "
                   f"({pd['best_law_jerk_energy']}) and the best law on damage "
                   f"({pd['best_law_damage']}) at once."
                   if pd["one_move_beats_the_best_law_on_both"] else
                   "No verified move beats the best law on jerk energy "
                   f"({pd['best_law_jerk_energy']}) and the best law on damage "
                   f"({pd['best_law_damage']}) at once (the laws there break the "
                   "end-of-move limits, which every verified move meets).")
        lines += ["", verdict]
    else:
        lines.append("No verified move is as short (the shortest move is longer).")
    fam = front.family
    if fam is not None and front.points:
        f, s = fam.verification.move_duration_s, front.points[0].verification.move_duration_s
        lines += ["", "## Against the profile family", "",
                  f"Shortest verified free-form move {s:.3f} s against the family's time "
                  f"optimum (black box) {f:.3f} s ({100 * (s / f - 1.0):+.1f} %)."]
    if front.left_out:
        lines += ["", "## Left out", ""] + [f"- {why}" for why in front.left_out]
    return "\n".join(lines) + "\n"


def write_pareto_results(problem: Any, out_dir: str | Path, front: ParetoFront
                         ) -> tuple[list[Path], list[FrontRow]]:
    """Write ``pareto.csv``, ``pareto.json``, ``pareto_points.json`` and ``README.md``.

    Returns
    -------
    (list of Path, list of FrontRow)
        The files written (each atomically) and the rows (for the figures).

    Raises
    ------
    SolverError
        The front has fewer than two points (nothing is written).
    """
    import json

    from motionopt.fileio import (
        atomic_write_text,
        dumps_json,
        to_jsonable,
        without_timings,
        write_csv,
    )

    if not front.success:
        raise SolverError(f"pareto: no front: {front.status}; no file written")
    out = Path(out_dir)
    rows = front_rows(problem, front)
    paths = [write_csv(out / "pareto.csv", CSV_COLUMNS, [r.values() for r in rows])]
    summary = _tree(pareto_summary(problem, front))
    paths.append(atomic_write_text(out / "pareto.json",
                                   dumps_json(without_timings(summary)) + "\n"))
    case = front.case if front.case is not None else move_case(problem)
    records = {"problem": problem.name, "columns_note": "SI units in the key names",
               "move": {"index": case.move_index, "displacement_m": case.displacement_m,
                        "start_position_m": case.start_position_m},
               "points": point_records(rows)}
    compact = json.dumps(to_jsonable(records), separators=(",", ":"), allow_nan=False)
    paths.append(atomic_write_text(out / "pareto_points.json", compact + "\n"))
    paths.append(atomic_write_text(out / "README.md", pareto_readme(problem, front, rows)))
    return paths, rows


def _tree(obj: Any) -> Any:
    """``obj`` with its floats rounded to 6 significant digits (lists left as given)."""
    if isinstance(obj, dict):
        return {k: _tree(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_tree(v) for v in obj]
    return _scalar(obj)
