"""One optimum of a move, verified by a full simulation with exact metrics.

:func:`optimize_move` is what ``motionopt optimize`` runs. The objectives are normalised
by the constant-acceleration law's exact values at the paper's comparison duration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from motionopt.errors import ParameterError, SolverError
from motionopt.optimize.evaluate import DesignEvaluation, evaluate_design, limit_margins
from motionopt.optimize.family import FamilyParams, law_parameters
from motionopt.optimize.spec import objective_spec
from motionopt.optimize.window import MoveCase, move_case

__all__ = ["OptimumResult", "optimize_move", "reference_scales", "METHODS", "collocation_optimum",
           "limit_excess", "surrogate_agrees"]

METHODS: tuple[str, ...] = ("blackbox", "collocation")

#: Smallest simulation budget of the black box: COBYLA needs n + 2 for the family's 5.
MIN_EVALUATIONS = 7

#: Relative agreement of the surrogate with the exact Miner damage at a verified optimum.
SURROGATE_TOLERANCE = 0.10


@dataclass(frozen=True)
class OptimumResult:
    """A verified optimum.

    Attributes
    ----------
    success : bool
        The search ended with a design.
    status : str
        What the search reported.
    verified : bool
        The full-model re-simulation meets every limit and every requested bound (exact
        metrics), and the surrogate is within 10 % of the exact damage.
    unmet_bounds : tuple of str
        The requested bounds (``max_time_s``, ``max_jerk_energy``, ``max_damage``) the
        exact metrics of the verification exceed.
    params : FamilyParams
    verification : DesignEvaluation
        Exact metrics of the full-model simulation.
    method, model : str
    spec_text : str
        The scalarised problem in one line.
    evaluations : int
        Simulations (black box) or IPOPT iterations (collocation).
    wall_time_s : float
    """

    success: bool
    status: str
    verified: bool
    params: FamilyParams
    verification: DesignEvaluation
    method: str
    model: str
    spec_text: str
    evaluations: int
    wall_time_s: float
    unmet_bounds: tuple[str, ...] = ()

    def unverified_reasons(self) -> list[str]:
        """Why the optimum is not verified (empty when it is)."""
        v = self.verification
        if not v.success:
            return [f"verification failed: {v.status}"]
        out = [*v.violations, *self.unmet_bounds]
        if not surrogate_agrees(v):
            out.append(f"surrogate damage off the exact damage by more than "
                       f"{100 * SURROGATE_TOLERANCE:g} %")
        return out

    def as_dict(self) -> dict[str, Any]:
        """The JSON document of ``motionopt optimize --json``."""
        v = self.verification
        rel = (abs(v.damage_surrogate - v.damage_miner) / v.damage_miner
               if v.damage_miner > 0 else math.nan)
        return {
            "success": self.success,
            "status": self.status,
            "verified": self.verified,
            "cycle_time_s": v.cycle_time_s,
            "jerk_energy_normalized": v.jerk_energy_normalized,
            "damage_normalized": v.damage_normalized,
            "damage_miner": v.damage_miner,
            "damage_surrogate": v.damage_surrogate,
            "surrogate_relative_error": rel,
            "limits": {"v_max_m_s": v.v_max_m_s, "a_max_m_s2": v.a_max_m_s2,
                       "j_max_m_s3": v.j_max_m_s3},
            "profile": {"family": "motionopt.optimize.family", **self.params.as_dict()},
            "verification": v.metrics(),
            "unmet_bounds": list(self.unmet_bounds),
            "method": self.method,
            "model": self.model,
            "objective": self.spec_text,
            "evaluations": self.evaluations,
            "wall_time_s": self.wall_time_s,
        }


def surrogate_agrees(v: DesignEvaluation) -> bool:
    """The surrogate is within :data:`SURROGATE_TOLERANCE` of the exact Miner damage."""
    return bool(v.success and v.damage_miner > 0
                and abs(v.damage_surrogate - v.damage_miner)
                <= SURROGATE_TOLERANCE * v.damage_miner)


#: Rounds of collocation -> full simulation -> back-off before giving up.
BACKOFF_ROUNDS = 4
#: Extra margin added to each measured excess [fraction of the limit].
BACKOFF_MARGIN = 0.01


def limit_excess(problem: Any, ev: DesignEvaluation) -> dict[str, float]:
    """Constraint group -> how far the simulated design exceeds its limit [fraction].

    The groups are those of :class:`~motionopt.optimize.collocation.MoveCollocation`;
    a violated check without a measured value gets a nominal 2 %.
    """
    measured = limit_margins(problem, ev)
    out: dict[str, float] = {}
    for name in ev.violations:
        excess = max(-measured[name], 0.0) if name in measured else 0.02
        if name == "current_A":
            for k in range(1, problem.plant.motor_count + 1):
                out[f"current_{k}_A"] = excess
        else:
            out[name] = excess
    return out


def _describe(backoff: dict[str, float]) -> str:
    return "(" + ", ".join(f"{k} {100 * v:.1f} %" for k, v in sorted(backoff.items())) + ")"


def collocation_optimum(problem: Any, case: MoveCase, spec: Any,
                        refs: tuple[float, float, float], start: FamilyParams, model: str
                        ) -> tuple[Any, dict[str, float], DesignEvaluation]:
    """Radau collocation optimum whose full-model simulation meets every limit.

    The collocation (on ``model``) is solved in the design space
    (:class:`~motionopt.optimize.reduced_space.ReducedSpaceSolver`); the optimum is
    simulated with the full model, and each limit the simulation exceeds, and each
    requested bound its exact metrics exceed, is tightened in the collocation by the
    measured excess plus :data:`BACKOFF_MARGIN` (constraint
    back-off: it absorbs the grid's and, on the reduced model, the model's error), then
    re-solved from the previous optimum, at most :data:`BACKOFF_ROUNDS` times.

    Returns
    -------
    (CollocationSolution, dict, DesignEvaluation)
        The last solution (its ``solve_time_s`` and ``iterations`` summed over the
        rounds, including the build), the back-off it was solved with, and its
        full-model evaluation.

    Raises
    ------
    SolverError
        A round that did not converge (names the binding limits).
    """
    import dataclasses
    import time

    from motionopt.optimize.collocation import MoveCollocation, raise_unless_solved
    from motionopt.optimize.reduced_space import ReducedSpaceSolver

    t0 = time.perf_counter()
    solver = ReducedSpaceSolver(MoveCollocation(problem, case, model, start))
    backoff: dict[str, float] = {}
    # The requested bounds hold on the collocated JE and surrogate; the verification's
    # exact values may exceed them by a few percent, so they are backed off as well.
    bound_backoff: dict[str, float] = {}
    sol, iters, used = None, 0, {}
    for _ in range(BACKOFF_ROUNDS):
        used = backoff | bound_backoff  # what this round is solved with (for the status)
        sol = raise_unless_solved(solver.solve(spec.tightened(bound_backoff), refs, start=sol,
                                               backoff=backoff), spec)
        iters += max(sol.iterations, 0)
        ev = evaluate_design(problem, case, sol.params, "full")
        excess = limit_excess(problem, ev) if ev.success else {}
        over = (spec.unmet_bounds(ev.cycle_time_s, ev.jerk_energy_normalized, ev.damage_miner)
                if ev.success else {})
        if not excess and not over:
            break
        for table, found in ((backoff, excess), (bound_backoff, over)):
            for name, value in found.items():
                table[name] = min(table.get(name, 0.0) + min(value, 0.9) + BACKOFF_MARGIN,
                                  0.9)
    sol = dataclasses.replace(sol, iterations=iters, solve_time_s=time.perf_counter() - t0)
    return sol, used, ev


def reference_scales(problem: Any, case: MoveCase) -> tuple[float, float, float]:
    """``(T_ref, JE_ref, D_ref)``: the constant-acceleration law's exact values."""
    ca_law = law_parameters("constant_acceleration", case.reference_duration_s,
                            problem.reference.blend_fraction)
    ev = evaluate_design(problem, case, ca_law, "reduced")
    return (case.reference_duration_s, ev.jerk_energy_normalized, ev.damage_miner)


def optimize_move(
    problem: Any,
    *,
    objective: str = "time",
    weights: tuple[float, float, float] = (1.0, 1.0, 1.0),
    max_time_s: float | None = None,
    max_jerk_energy: float | None = None,
    max_damage: float | None = None,
    model: str = "full",
    method: str = "blackbox",
    move_index: int = 0,
    max_evaluations: int = 200,
    start: FamilyParams | None = None,
) -> OptimumResult:
    """Optimise one move and verify the optimum with the full model.

    Raises
    ------
    ParameterError
        Bad options.
    SolverError
        Infeasible request or a search that did not converge (names the limits).
    """
    from motionopt.optimize.blackbox import blackbox_optimize

    if method not in METHODS:
        raise ParameterError(f"method = {method!r}: expected one of {', '.join(METHODS)}")
    if model not in ("full", "reduced"):
        raise ParameterError(f"model = {model!r}: expected 'full' or 'reduced'")
    if isinstance(max_evaluations, bool) or not isinstance(max_evaluations, int) or \
            max_evaluations < MIN_EVALUATIONS:
        raise ParameterError(f"max_evaluations = {max_evaluations!r}: expected an integer "
                             f">= {MIN_EVALUATIONS}")
    spec = objective_spec(objective, weights=weights, max_time_s=max_time_s,
                          max_jerk_energy=max_jerk_energy, max_damage=max_damage)
    o = problem.optimize
    if spec.max_time_s is not None and o is not None and spec.max_time_s < o.min_duration_s:
        raise SolverError(
            f"{spec.describe()}: infeasible: max_time_s = {spec.max_time_s:g} s is below the "
            f"shortest move searched ([optimize] min_duration_s = {o.min_duration_s:g} s)")
    case = move_case(problem, move_index)
    refs = reference_scales(problem, case)
    if start is None:
        # A smooth, slower start: inside the residual-vibration limits for the case study.
        start = FamilyParams(1.3 * case.reference_duration_s, 0.15, 0.15, 1.0, 0.0)
    if method == "collocation":
        status, evals, wall = "", 0, 0.0
        if model == "full":
            # The full model's collocation equations are too nonlinear in the design for
            # Newton far from their solution: start the full-model search at the
            # reduced model's collocation optimum (said so in the status).
            warm, backoff, _ = collocation_optimum(problem, case, spec, refs, start,
                                                   "reduced")
            start, evals, wall = warm.params, warm.iterations, warm.solve_time_s
            status = f"warm start: reduced-model collocation ({warm.status}); full model: "
        sol, backoff, ver = collocation_optimum(problem, case, spec, refs, start, model)
        params, evals, wall = sol.params, evals + sol.iterations, wall + sol.solve_time_s
        status += sol.status + (f"; limits backed off {_describe(backoff)}" if backoff else "")
        ok = True
    else:
        bb = blackbox_optimize(problem, case, spec, refs, start, model=model,
                               max_evaluations=max_evaluations)
        params, status, evals, wall, ok = (bb.params, bb.status, bb.evaluations,
                                           bb.wall_time_s, bb.success)
        # On the full model the search's best evaluation is the verification already.
        ver = bb.evaluation if model == "full" else evaluate_design(problem, case, params,
                                                                     "full")
    unmet = (tuple(spec.unmet_bounds(ver.cycle_time_s, ver.jerk_energy_normalized,
                                     ver.damage_miner)) if ver.success else ())
    return OptimumResult(
        success=ok,
        status=status,
        verified=bool(ver.success and ver.feasible and surrogate_agrees(ver) and not unmet),
        params=params,
        verification=ver,
        method=method,
        model=model,
        spec_text=spec.describe(),
        evaluations=evals,
        wall_time_s=wall,
        unmet_bounds=unmet,
    )
