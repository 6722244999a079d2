"""One optimum of a move, verified on the full plant with exact metrics.

:func:`optimize_move` is what ``motionopt optimize`` runs. Two searches:

- ``"collocation"`` (default): the simultaneous collocation NLP of the move with a
  free-form reference (:class:`motionopt.optimize.collocation.MoveNLP`, built once per
  problem and move and cached), solved by IPOPT on the NLP model
  (:mod:`motionopt.optimize.nlp_model`). Its optimum is simulated on the full plant;
  when it exceeds a limit (or a requested bound), each limit the NLP could push past
  the full model's is tightened in the NLP by the model's error there (the full model's
  value minus the NLP's, :func:`next_backoff`) plus :data:`BACKOFF_MARGIN` and the NLP
  solved again, warm, at most :data:`BACKOFF_ROUNDS` times. A solve that fails is
  retried from the nearest verified optimum the caller offers, then from a law guess;
  if every start fails the search raises :class:`~motionopt.errors.SolverError` with
  IPOPT's status and the binding limits.
- ``"blackbox"``: COBYLA over the profile family with the simulation in the loop
  (:mod:`motionopt.optimize.blackbox`): the profiles a drive's own generator can run.

The objectives are normalised by the constant-acceleration law's exact values at the
paper's comparison duration (:func:`reference_scales`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from motionopt.errors import ParameterError, SimulationError, SolverError
from motionopt.optimize.evaluate import (
    DesignEvaluation,
    evaluate_design,
    evaluate_trajectory,
    limit_margins,
    limit_values,
)
from motionopt.optimize.family import FamilyParams, FamilyTrajectory, law_parameters
from motionopt.optimize.freeform import (
    FreeformParams,
    FreeformTrajectory,
    fit_freeform,
    polynomial_guess,
)
from motionopt.optimize.spec import ObjectiveSpec, objective_spec
from motionopt.optimize.window import MoveCase, move_case

__all__ = ["OptimumResult", "optimize_move", "reference_scales", "METHODS", "move_nlp",
           "limit_excess", "next_backoff", "bound_backoff", "backoff_text", "surrogate_agrees",
           "BACKOFF_ROUNDS", "BACKOFF_MARGIN", "law_guesses"]

METHODS: tuple[str, ...] = ("collocation", "blackbox")

#: Smallest simulation budget of the black box: COBYLA needs n + 2 for the family's 5.
MIN_EVALUATIONS = 7

#: Relative agreement of the surrogate with the exact Miner damage at a verified optimum.
SURROGATE_TOLERANCE = 0.10

#: Rounds of NLP solve -> full simulation -> back-off before giving up. A warm round
#: costs 5-60 IPOPT iterations and one full simulation. (With the back-off by the model's
#: error (:func:`next_backoff`) the time optima of the case study, feedforward on and off,
#: and of the second test machine verify in round 2, min-JE and min-damage points in
#: round 1-2; backing off by the excess alone took the case study's 3.31 s time optimum
#: 8 rounds, its limits exceeded one after another.)
BACKOFF_ROUNDS = 8
#: Extra margin added to each measured excess [fraction of the limit], doubled each time
#: the same limit is exceeded again.
BACKOFF_MARGIN = 0.01
#: Largest back-off of one limit [fraction].
BACKOFF_CAP = 0.9

#: The laws a cold start is taken from, in order (the first is the default start; the
#: others are the retries' "law guess"). The modified sinusoidal law reached the better
#: of the case study's two local time optima from more starts than the others; the
#: quintic polynomial is the plainest smooth move.
GUESS_LAWS: tuple[str, ...] = ("modified_sinusoidal", "polynomial", "trigonometric_jerk")

@dataclass(frozen=True)
class OptimumResult:
    """An optimum and its verification.

    Attributes
    ----------
    success : bool
        The search ended with a design.
    status : str
        What the search reported (for the collocation: IPOPT's status, the model the NLP
        used, the back-off rounds and how far they moved the limits).
    verified : bool
        The full-model simulation meets every limit and every requested bound (exact
        metrics).
    params : FreeformParams or FamilyParams
        The reference: a free-form move (collocation) or a family member (black box).
    verification : DesignEvaluation
        Exact metrics of the full-model simulation.
    method, model : str
        The search, and the model inside it (``"nlp"`` for the collocation).
    spec_text : str
        The scalarised problem in one line.
    evaluations : int
        IPOPT iterations over every round and every start tried, failed ones included
        (collocation), or simulations (black box).
    wall_time_s : float
        This optimum's wall time [s], failed starts included, the one-time NLP build
        excluded.
    unmet_bounds : tuple of str
        The requested bounds the exact metrics exceed.
    backoff : dict
        Limit or bound -> fraction it was tightened by in the NLP (collocation).
    rounds : int
        NLP solves of the back-off loop (collocation).
    build_time_s : float
        Time spent building the NLP and its solver for this call [s] (0 when cached).
    nlp_jerk_energy, nlp_damage : float
        The NLP's own values of JE and of the damage surrogate at the optimum [-].
    solution : NlpSolution or None
        The NLP's last solution (a warm start for a neighbouring optimum).
    """

    success: bool
    status: str
    verified: bool
    params: Any
    verification: DesignEvaluation
    method: str
    model: str
    spec_text: str
    evaluations: int
    wall_time_s: float
    unmet_bounds: tuple[str, ...] = ()
    backoff: dict[str, float] = field(default_factory=dict)
    rounds: int = 0
    build_time_s: float = 0.0
    nlp_jerk_energy: float = math.nan
    nlp_damage: float = math.nan
    solution: Any = field(default=None, repr=False, compare=False)

    def trajectory(self, case: MoveCase) -> Any:
        """The optimum's reference as a trajectory of ``case`` (starting at t = 0)."""
        if isinstance(self.params, FreeformParams):
            return FreeformTrajectory(case.displacement_m, self.params, x0=case.start_position_m)
        return FamilyTrajectory(case.displacement_m, self.params, x0=case.start_position_m)

    def unverified_reasons(self) -> list[str]:
        """Why the optimum is not verified (empty when it is)."""
        v = self.verification
        if not v.success:
            return [f"verification failed: {v.status}"]
        return [*v.violations, *self.unmet_bounds]

    def as_dict(self) -> dict[str, Any]:
        """The JSON document of ``motionopt optimize --json``."""
        v = self.verification
        rel = (abs(v.damage_surrogate - v.damage_miner) / v.damage_miner
               if v.damage_miner > 0 else math.nan)
        if isinstance(self.params, FreeformParams):
            profile = {"kind": "freeform", "module": "motionopt.optimize.freeform",
                       **self.params.as_dict()}
        else:
            profile = {"kind": "family", "module": "motionopt.optimize.family",
                       **self.params.as_dict()}
        doc = {
            "success": self.success,
            "status": self.status,
            "verified": self.verified,
            "move_duration_s": v.move_duration_s,
            "jerk_energy_normalized": v.jerk_energy_normalized,
            "damage_normalized": v.damage_normalized,
            "damage_miner": v.damage_miner,
            "damage_surrogate": v.damage_surrogate,
            "surrogate_relative_error": rel,
            "limits": {"v_max_m_s": v.v_max_m_s, "a_max_m_s2": v.a_max_m_s2,
                       "j_max_m_s3": v.j_max_m_s3},
            "profile": profile,
            "verification": v.metrics(),
            "unmet_bounds": list(self.unmet_bounds),
            "method": self.method,
            "model": self.model,
            "objective": self.spec_text,
            "evaluations": self.evaluations,
            "wall_time_s": self.wall_time_s,
        }
        if self.method == "collocation":
            doc["nlp"] = {
                "jerk_energy_normalized": self.nlp_jerk_energy,
                "damage_surrogate": self.nlp_damage,
                "damage_relative_to_miner": (self.nlp_damage / v.damage_miner - 1.0
                                             if v.damage_miner > 0 else math.nan),
                "backoff": dict(self.backoff),
                "rounds": self.rounds,
                "build_time_s": self.build_time_s,
            }
        return doc


def surrogate_agrees(v: DesignEvaluation) -> bool:
    """The sampled surrogate is within :data:`SURROGATE_TOLERANCE` of the exact Miner
    damage (reported by the benchmarks, not a condition of ``verified``)."""
    return bool(v.success and v.damage_miner > 0
                and abs(v.damage_surrogate - v.damage_miner)
                <= SURROGATE_TOLERANCE * v.damage_miner)


def limit_excess(problem: Any, ev: DesignEvaluation) -> dict[str, float]:
    """Limit -> how far the simulated design exceeds it [fraction of the limit].

    The names are the verification's (and the NLP's limit groups); a violated check
    without a measured value gets a nominal 2 %.
    """
    measured = limit_margins(problem, ev)
    return {name: (max(-measured[name], 0.0) if name in measured else 0.02)
            for name in ev.violations}


def reference_scales(problem: Any, case: MoveCase) -> tuple[float, float, float]:
    """``(T_ref, JE_ref, D_ref)``: the constant-acceleration law's exact values."""
    return _reference_scales(problem, case)


@functools.lru_cache(maxsize=8)
def _reference_scales(problem: Any, case: MoveCase) -> tuple[float, float, float]:
    ca_law = law_parameters("constant_acceleration", case.reference_duration_s,
                            problem.reference.blend_fraction)
    ev = evaluate_design(problem, case, ca_law, "reduced")
    return (case.reference_duration_s, ev.jerk_energy_normalized, ev.damage_miner)


def move_nlp(problem: Any, move_index: int = 0) -> Any:
    """The collocation NLP of the problem's move, built on first use and cached (its
    solvers too: a front or a sweep over one problem builds it once)."""
    return _move_nlp(problem, move_index)


@functools.lru_cache(maxsize=4)
def _move_nlp(problem: Any, move_index: int) -> Any:
    from motionopt.optimize.collocation import MoveNLP

    case = move_case(problem, move_index)
    return MoveNLP(problem, case, reference_scales(problem, case))


def law_guesses(problem: Any, case: MoveCase, intervals: int, duration_s: float
                ) -> list[tuple[str, FreeformParams]]:
    """``(name, reference)`` of the cold starts of :data:`GUESS_LAWS` at ``duration_s``."""
    out = []
    blend = problem.reference.blend_fraction
    for name in GUESS_LAWS:
        if name == "polynomial":
            out.append((name, polynomial_guess(case.displacement_m, duration_s, intervals)))
        else:
            law = FamilyTrajectory(case.displacement_m, law_parameters(name, duration_s, blend))
            out.append((name, fit_freeform(law, intervals)))
    return out


def _check_options(problem: Any, method: str, model: str | None,
                   max_evaluations: int) -> str:
    if method not in METHODS:
        raise ParameterError(f"method = {method!r}: expected one of {', '.join(METHODS)}")
    if model is not None and model not in ("full", "reduced"):
        raise ParameterError(f"model = {model!r}: expected 'full' or 'reduced'")
    if method == "collocation" and model is not None:
        raise ParameterError(
            f"model = {model!r}: the collocation solves its own NLP model "
            "(motionopt.optimize.nlp_model) and verifies on the full model; a model is "
            "chosen for the black box only (method = 'blackbox')")
    if isinstance(max_evaluations, bool) or not isinstance(max_evaluations, int) or \
            max_evaluations < MIN_EVALUATIONS:
        raise ParameterError(f"max_evaluations = {max_evaluations!r}: expected an integer "
                             f">= {MIN_EVALUATIONS}")
    return model or "full"


def optimize_move(
    problem: Any,
    *,
    objective: str = "time",
    weights: tuple[float, float, float] = (1.0, 1.0, 1.0),
    max_time_s: float | None = None,
    max_jerk_energy: float | None = None,
    max_damage: float | None = None,
    model: str | None = None,
    method: str = "collocation",
    move_index: int = 0,
    max_evaluations: int = 200,
    start: Any = None,
    retry_from: Sequence[OptimumResult] = (),
) -> OptimumResult:
    """Optimise one move and verify the optimum on the full model.

    Parameters
    ----------
    problem : Problem
        With an ``[optimize]`` section.
    objective, weights, max_time_s, max_jerk_energy, max_damage
        The scalarised objective and its epsilon bounds
        (:func:`motionopt.optimize.spec.objective_spec`).
    model : str, optional
        The plant simulated inside the black box (``"full"``, default, or ``"reduced"``);
        the collocation takes none (it has its own NLP model).
    method : str
        ``"collocation"`` (default) or ``"blackbox"``.
    move_index : int
        Which move of the duty cycle.
    max_evaluations : int
        Simulation budget of the black box (>= 7, checked whatever the method).
    start : optional
        Collocation: a FreeformParams or FamilyParams (cold start from it) or an
        OptimumResult of the collocation (primal-dual warm start); default the first
        law guess (:func:`law_guesses`). Black box: a FamilyParams.
    retry_from : sequence of OptimumResult
        Verified collocation optima to retry from when the solve fails (the nearest in
        move duration first).

    Raises
    ------
    ParameterError
        Bad options.
    SolverError
        Infeasible request, or no start solved (IPOPT's status and the binding limits).
    """
    from motionopt.optimize.blackbox import blackbox_optimize

    sim_model = _check_options(problem, method, model, max_evaluations)
    spec = objective_spec(objective, weights=weights, max_time_s=max_time_s,
                          max_jerk_energy=max_jerk_energy, max_damage=max_damage)
    o = problem.optimize
    if spec.max_time_s is not None and o is not None and spec.max_time_s < o.min_duration_s:
        raise SolverError(
            f"{spec.describe()}: infeasible: max_time_s = {spec.max_time_s:g} s is below the "
            f"shortest move searched ([optimize] min_duration_s = {o.min_duration_s:g} s)")
    case = move_case(problem, move_index)
    _check_kinematics(problem, case, spec)
    refs = reference_scales(problem, case)
    if method == "collocation":
        return _collocation(problem, case, spec, start, retry_from, move_index)
    # A smooth start slower than the reference move; where a time bound is requested
    # below it and no design is found from there, again from a start at the bound
    # (COBYLA started above the bound has to shorten the move and meet the end-of-move
    # limits at once: min damage at T <= 5.88 s on the case study without the
    # feedforward ended with no feasible design where the start at the bound found one).
    t_start = 1.3 * case.reference_duration_s
    durations = [t_start]
    if spec.max_time_s is not None and spec.max_time_s < t_start:
        durations.append(spec.max_time_s)
    starts = [start] if start is not None else [FamilyParams(t, 0.15, 0.15, 1.0, 0.0)
                                                for t in durations]
    spent_evaluations, spent_s = 0, 0.0
    for k, first in enumerate(starts):
        t0 = time.perf_counter()
        try:
            bb = blackbox_optimize(problem, case, spec, refs, first, model=sim_model,
                                   max_evaluations=max_evaluations)
            break
        except SolverError as exc:
            if k == len(starts) - 1:
                raise
            spent_evaluations += int(getattr(exc, "evaluations", 0))
            spent_s += time.perf_counter() - t0
    status = bb.status if k == 0 else (f"{bb.status} (from a start at the time bound; none "
                                       f"from the default start)")
    # On the full model the search's best evaluation is the verification already.
    ver = bb.evaluation if sim_model == "full" else evaluate_design(problem, case, bb.params,
                                                                     "full")
    unmet = _unmet(spec, ver)
    return OptimumResult(
        success=bb.success, status=status,
        verified=_verified(spec, ver),
        params=bb.params, verification=ver, method=method, model=sim_model,
        spec_text=spec.describe(), evaluations=bb.evaluations + spent_evaluations,
        wall_time_s=bb.wall_time_s + spent_s, unmet_bounds=unmet)


def _check_kinematics(problem: Any, case: MoveCase, spec: ObjectiveSpec) -> None:
    """Refuse at once a move the drive's limits on the reference make impossible: it
    needs at least ``|h| / v_max`` and ``2 sqrt(|h| / a_max)`` seconds (rest to rest)."""
    o = problem.optimize
    t_max = min(o.max_duration_s, spec.max_time_s or math.inf)
    h = abs(case.displacement_m)
    for name, key, need in (
        ("reference_velocity_m_s", "max_velocity_m_s", lambda lim: h / lim),
        ("reference_acceleration_m_s2", "max_acceleration_m_s2",
         lambda lim: 2.0 * math.sqrt(h / lim)),
    ):
        limit = getattr(o, key)
        if limit is not None and need(limit) > t_max:
            raise SolverError(
                f"{spec.describe()}: infeasible: {name}: the move of {h:g} m needs at least "
                f"{need(limit):.3g} s at [optimize] {key} = {limit:g}, more than the "
                f"{t_max:g} s allowed")


def _unmet(spec: ObjectiveSpec, ev: DesignEvaluation) -> tuple[str, ...]:
    if not ev.success:
        return ()
    return tuple(spec.unmet_bounds(ev.move_duration_s, ev.jerk_energy_normalized,
                                   ev.damage_miner))


# --------------------------------------------------------------------------- collocation


class _Failed(Exception):
    """One start of the collocation did not solve (internal)."""

    def __init__(self, what: str, sol: Any, iterations: int = 0) -> None:
        super().__init__(what)
        self.what, self.sol, self.iterations = what, sol, iterations


def _collocation(problem: Any, case: MoveCase, spec: ObjectiveSpec, start: Any,
                 retry_from: Sequence[OptimumResult], move_index: int) -> OptimumResult:
    t0 = time.perf_counter()
    cached = _move_nlp.cache_info().currsize
    nlp = move_nlp(problem, move_index)
    built = _move_nlp.cache_info().currsize > cached
    t_build = time.perf_counter() - t0 if built else 0.0
    failures: list[_Failed] = []
    # One start, the next only when it fails. (The time optimum was once solved from two
    # law guesses, for local optima about one wire period apart, 3.71 s and 4.08 s on an
    # earlier model of the case study. Measured on the present models: the first solve
    # from each of the three law guesses reaches the same time optimum on the case study
    # and on the second test machine, both moves, feedforward on and off, payload 4 t and
    # 8 t, wire stiffness halved, 40 intervals; the second start cost 0.7-1.5 s a time
    # optimum and never shortened it.)
    initial = bound_backoff(spec, start, nlp)
    # The starts that failed count in the optimum's iterations and wall time, as the
    # black box's failed starts count in its evaluations and time.
    spent_s = 0.0
    for label, first in _starts(problem, case, nlp, spec, start, retry_from):
        t_solver = time.perf_counter()
        nlp.prepare(warm=not isinstance(first, FreeformParams))
        t_build += time.perf_counter() - t_solver
        t_start = time.perf_counter()
        try:
            res = _backoff_loop(problem, case, nlp, spec, first, initial=initial)
        except _Failed as exc:
            spent = f", {exc.iterations} iterations" if exc.iterations else ""
            failures.append(_Failed(f"{label}: {exc.what}{spent}", exc.sol, exc.iterations))
            spent_s += time.perf_counter() - t_start
            continue
        res, label = _stretched_retry(problem, case, nlp, spec, res, label, initial)
        return _result(problem, case, nlp, spec, res, label, failures,
                       spent_s + time.perf_counter() - t_start, t_build, initial)
    last = failures[-1].sol if failures else None
    which = ", ".join(last.binding) if last is not None and last.binding else \
        "no single limit"
    tried = "; ".join(f.what for f in failures)
    raise SolverError(f"{spec.describe()}: not solved by the collocation (IPOPT, every start "
                      f"failed: {tried}); violated or binding at the last iterate: {which}")


def _starts(problem: Any, case: MoveCase, nlp: Any, spec: ObjectiveSpec, start: Any,
            retry_from: Sequence[OptimumResult]) -> list[tuple[str, Any]]:
    """The starts to try in order: the given one (or the first law guess), the nearest
    verified optimum offered, then one more law guess."""
    o = problem.optimize
    t0 = spec.max_time_s if spec.max_time_s is not None else 1.2 * case.reference_duration_s
    t0 = min(max(t0, o.min_duration_s), o.max_duration_s)
    laws = law_guesses(problem, case, nlp.n_move, t0)
    out: list[tuple[str, Any]] = []
    if start is None:
        out.append((f"cold start ({laws[0][0]} at {t0:.3g} s)", laws[0][1]))
        laws = laws[1:]
    else:
        out.append(("given start", _as_start(start, case, nlp)))
    verified = [r for r in retry_from if r.verified and r.solution is not None]
    if verified:
        near = min(verified, key=lambda r: abs(r.verification.move_duration_s - t0))
        out.append((f"nearest verified optimum (T = {near.verification.move_duration_s:.3f} s)",
                    _as_start(near.solution, case, nlp)))
    out += [(f"law guess ({name} at {t0:.3g} s)", ref) for name, ref in laws[:1]]
    return out


def _as_start(start: Any, case: MoveCase, nlp: Any) -> Any:
    """A start for ``nlp``: a solve of it (a warm start) or a reference (a cold start;
    another NLP's solve, e.g. on another mesh, gives its reference)."""
    from motionopt.optimize.collocation import NlpSolution

    intervals = nlp.n_move
    if isinstance(start, OptimumResult):
        start = start.solution if start.solution is not None else start.params
    if isinstance(start, NlpSolution):
        if nlp.owns(start):
            return start
        start = start.params
    if isinstance(start, FamilyParams):
        return fit_freeform(FamilyTrajectory(case.displacement_m, start), intervals)
    if isinstance(start, FreeformParams):
        if start.intervals == intervals:
            return start
        return fit_freeform(FreeformTrajectory(case.displacement_m, start), intervals)
    raise ParameterError(f"start = {start!r}: expected a FreeformParams, FamilyParams or "
                         "an OptimumResult")


@dataclass
class _Loop:
    sol: Any
    ev: DesignEvaluation
    backoff: dict[str, float]
    rounds: int
    iterations: int


#: A jerk or damage optimum shorter than this fraction of its time bound is solved
#: again from itself stretched to the bound (:func:`_stretched_retry`).
STRETCH_RETRY_FRACTION = 0.97


def _stretched_retry(problem: Any, case: MoveCase, nlp: Any, spec: ObjectiveSpec, res: _Loop,
                     label: str, initial: dict[str, float]) -> tuple[_Loop, str]:
    """For min jerk or min damage under a time bound: if the optimum ends well inside the
    bound, solve again from it stretched to the bound and keep the better verified one.

    Why: a longer move needs less of both (stretching a reference from T to T' scales its
    jerk energy by (T/T')^5), so an optimum inside the bound is a local one the bound
    did not reach. Measured (2026-12-24): min JE at T <= 5 s on the second test machine
    from the modified-sinusoidal start ended at T = 4.12 s with JE 0.925 (a_max 5.8
    m/s^2, j_max 102 m/s^3), where rounding-level changes of the start gave T = 5 s and
    JE 0.109; a restart from the optimum itself returned it. The stretched move keeps
    the shape and lowers every peak: jerk x (T/T')^3 on the same N intervals.
    """
    if spec.kind not in ("jerk", "damage") or spec.max_time_s is None or not res.ev.success:
        return res, label
    bound = min(spec.max_time_s, problem.optimize.max_duration_s)
    duration = res.ev.move_duration_s
    if duration >= STRETCH_RETRY_FRACTION * bound:
        return res, label
    k = duration / bound
    stretched = FreeformParams(bound, tuple(j * k**3 for j in res.sol.params.jerk_m_s3))
    try:
        other = _backoff_loop(problem, case, nlp, spec, stretched, initial=initial)
    except _Failed as exc:
        return (dataclasses.replace(res, iterations=res.iterations + exc.iterations),
                f"{label} (its optimum at T = {duration:.3f} s stretched to the bound: "
                f"not solved, {exc.what})")
    key = "jerk_energy_normalized" if spec.kind == "jerk" else "damage_miner"
    better = _verified(spec, other.ev) and (
        not _verified(spec, res.ev) or getattr(other.ev, key) < getattr(res.ev, key))
    if not better:
        return dataclasses.replace(res, iterations=res.iterations + other.iterations), \
            f"{label} (its optimum at T = {duration:.3f} s stretched to the bound: no better)"
    return (dataclasses.replace(other, iterations=res.iterations + other.iterations),
            f"{label}, then its optimum at T = {duration:.3f} s stretched to the bound")


def _backoff_loop(problem: Any, case: MoveCase, nlp: Any, spec: ObjectiveSpec,
                  first: Any, initial: dict[str, float] | None = None) -> _Loop:
    """Solve, verify on the full model, tighten the limits by the model's error there
    (:func:`next_backoff`) and the JE and D bounds by theirs, solve again (warm); at most
    :data:`BACKOFF_ROUNDS` solves. ``initial``: the back-offs of the first solve
    (:func:`bound_backoff`)."""
    sol, ev, iters, done_rounds = first, None, 0, 0
    backoff, used, repeats = dict(initial or {}), {}, {}
    for _ in range(BACKOFF_ROUNDS):
        used = dict(backoff)
        try:
            new = nlp.solve(spec, sol, backoff=backoff)
        except SimulationError as exc:  # the cold start's simulation failed
            raise _Failed(f"start not simulated ({exc})", None, iters) from None
        done_rounds += 1
        iters += max(new.iterations, 0)
        if not new.success:
            what = f"IPOPT {new.status}"
            if done_rounds > 1:
                what += f" after backing off {_describe(backoff)}"
            raise _Failed(what, new, iters)
        sol = new
        ev = evaluate_trajectory(problem, case, FreeformTrajectory(
            case.displacement_m, sol.params, x0=case.start_position_m), "full")
        if not ev.success:
            break
        excess = limit_excess(problem, ev)
        over = spec.unmet_bounds(ev.move_duration_s, ev.jerk_energy_normalized,
                                 ev.damage_miner)
        if not excess and not over:
            break
        backoff = next_backoff(backoff, excess, sol.limit_values, limit_values(problem, ev),
                               repeats)
        # A bound on JE or D: the NLP's value sits at its (backed-off) bound and the
        # exact value differs from it by the model's error (for JE mostly the jerk of the
        # plant's sharp Coulomb friction where the move starts and stops, which the NLP
        # smooths): back off by that measured gap, not by the excess over the bound.
        nlp_value = {"max_jerk_energy": sol.jerk_energy_normalized,
                     "max_damage": sol.damage_surrogate}
        bounds = {"max_time_s": spec.max_time_s, "max_jerk_energy": spec.max_jerk_energy,
                  "max_damage": spec.max_damage}
        exact = {"max_time_s": ev.move_duration_s, "max_jerk_energy": ev.jerk_energy_normalized,
                 "max_damage": ev.damage_miner}
        for name, value in over.items():
            gap = (exact[name] - nlp_value[name]) / bounds[name] if name in nlp_value \
                else value
            backoff[name] = min(max(backoff.get(name, 0.0) + BACKOFF_MARGIN,
                                    gap + BACKOFF_MARGIN), BACKOFF_CAP)
    return _Loop(sol, ev, used, done_rounds, iters)


def bound_backoff(spec: ObjectiveSpec, start: Any, nlp: Any = None) -> dict[str, float]:
    """The back-offs of the JE and D bounds of ``spec`` that a warm start's own
    verification predicts, for the first solve.

    A verified neighbour (``start``, an :class:`OptimumResult` of the collocation) states
    how far the full model's exact value lay above the NLP's there (JE: mostly the jerk
    of the plant's sharp Coulomb friction; D: the surrogate's error); near it the ratio
    moves little, so the NLP's bound is tightened at once to ``bound * nlp / exact`` (less
    :data:`BACKOFF_MARGIN`) instead of after a first round that exceeds it (measured: on
    the case study's damage budgets the first round exceeded every bound, a second solve
    and simulation each). Where the NLP's value is the larger, nothing.

    Parameters
    ----------
    spec : ObjectiveSpec
    start : any
        The start given.
    nlp : MoveNLP, optional
        The NLP about to be solved: a neighbour solved on another NLP (another mesh or
        model) predicts nothing about this one's errors.

    Returns
    -------
    dict
        ``{"max_jerk_energy": b, "max_damage": b}`` for the bounds ``spec`` has, each a
        fraction of its bound, at most :data:`BACKOFF_CAP`; empty for anything but a
        verified collocation optimum (of ``nlp``, when given).
    """
    if not isinstance(start, OptimumResult) or not start.verified or start.solution is None:
        return {}
    if nlp is not None and not nlp.owns(start.solution):
        return {}
    ver = start.verification
    pairs = {"max_jerk_energy": (spec.max_jerk_energy, start.nlp_jerk_energy,
                                 ver.jerk_energy_normalized),
             "max_damage": (spec.max_damage, start.nlp_damage, ver.damage_miner)}
    out: dict[str, float] = {}
    for name, (bound, nlp_value, exact) in pairs.items():
        if bound is not None and nlp_value > 0.0 and exact > nlp_value:
            out[name] = min(1.0 - nlp_value / exact + BACKOFF_MARGIN, BACKOFF_CAP)
    return out


def next_backoff(backoff: dict[str, float], excess: dict[str, float],
                 nlp_values: dict[str, float], full_values: dict[str, float],
                 repeats: dict[str, int]) -> dict[str, float]:
    """The back-offs of the next round from this round's verification.

    A limit the NLP states a value for is backed off by the model's error there, the
    full model's value minus the NLP's (a zero-order modifier: the NLP then holds its
    own value where the full model's would meet the limit), plus a margin; so is every
    such limit the NLP could push past the full model's limit (error above its present
    back-off), exceeded or not yet, so that the limits do not come up one round after
    another. A limit exceeded again gets twice its margin, so the loop settles where the
    error moves a little with the move. Limits without an NLP value (the drive's limits
    on the reference, whose peaks fall between collocation points) are backed off by
    their excess plus the margin, on top of their back-off.

    Parameters
    ----------
    backoff : dict
        Limit -> back-off of the round just verified [fraction of the limit].
    excess : dict
        Limit -> how far the full model exceeds it (:func:`limit_excess`).
    nlp_values, full_values : dict
        Limit -> value as a fraction of the limit, larger = worse, of the NLP's solution
        and of the full model (``NlpSolution.limit_values``,
        :func:`motionopt.optimize.evaluate.limit_values`).
    repeats : dict
        Limit -> times it was exceeded so far; updated in place.

    Returns
    -------
    dict
        The new back-offs, each at most :data:`BACKOFF_CAP`.
    """
    out = dict(backoff)
    # Sorted: the back-offs' order is the result files' (the same bytes on every run).
    for name in sorted(set(excess) | (set(nlp_values) & set(full_values))):
        old = backoff.get(name, 0.0)
        margin = BACKOFF_MARGIN
        if name in excess:
            repeats[name] = repeats.get(name, 0) + 1
            margin *= 2.0 ** (repeats[name] - 1)
        if name in nlp_values and name in full_values:
            error = full_values[name] - nlp_values[name]
            if name in excess or error > old:
                out[name] = min(max(old, error + margin), BACKOFF_CAP)
        else:
            out[name] = min(old + min(excess[name], BACKOFF_CAP) + margin, BACKOFF_CAP)
    return out


def _describe(backoff: dict[str, float]) -> str:
    return "(" + ", ".join(f"{k} {100 * v:.1f} %" for k, v in sorted(backoff.items())) + ")"


def _verified(spec: ObjectiveSpec, ev: DesignEvaluation) -> bool:
    """The full-model simulation meets every limit and the exact metrics every bound.

    The damage surrogates (the NLP's, the sampled one) are reported, not gates: every
    bound is checked on the exact Miner sum, and an optimum with a strong vibration (a
    time optimum) may be counted by rainflow in ways the smooth surrogate does not
    follow (measured: 32 % apart at 3.77 s) without being any less a verified move.
    """
    return bool(ev.success and ev.feasible and not _unmet(spec, ev))


def backoff_text(rounds: int, backoff: dict[str, float], initial: dict[str, float],
                 verified: bool) -> str:
    """The status's clause on the back-offs of the last solve (``backoff``) after
    ``rounds`` solves, of which the first had ``initial`` (:func:`bound_backoff`, the
    neighbouring optimum's measured error): after one solve they are that neighbour's,
    not this verification's."""
    if rounds == 1 and backoff:
        return ("; bounds backed off by the neighbouring optimum's measured model error "
                + _describe(backoff))
    if backoff:
        return "; verification moved the limits " + _describe(backoff) + (
            ", the first solve's bounds by the neighbouring optimum's measured model error "
            + _describe(initial) if initial else "")
    return "; verified without back-off" if verified else ""


def _result(problem: Any, case: MoveCase, nlp: Any, spec: ObjectiveSpec, res: _Loop,
            label: str, failures: list[_Failed], wall: float, build: float,
            initial: dict[str, float]) -> OptimumResult:
    ev, sol = res.ev, res.sol
    unmet = _unmet(spec, ev)
    verified = _verified(spec, ev)
    status = (f"{nlp.describe()}; {label}: IPOPT {sol.status}, {res.iterations} iterations in "
              f"{res.rounds} round{'s' if res.rounds > 1 else ''}")
    if failures:
        status += " (after " + "; ".join(f.what for f in failures) + ")"
    status += backoff_text(res.rounds, res.backoff, initial, verified)
    return OptimumResult(
        success=True, status=status, verified=verified, params=sol.params, verification=ev,
        method="collocation", model="nlp", spec_text=spec.describe(),
        evaluations=res.iterations + sum(f.iterations for f in failures),
        wall_time_s=wall, unmet_bounds=unmet,
        backoff=dict(res.backoff), rounds=res.rounds, build_time_s=build,
        nlp_jerk_energy=sol.jerk_energy_normalized, nlp_damage=sol.damage_surrogate,
        solution=sol)
