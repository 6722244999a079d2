"""Black-box search over the family: simulation and exact metrics in the loop.

The natural alternative to collocation: scipy's COBYLA (derivative-free, inequality
constraints) over the family parameters ``(T, r, f, s, c)``; every evaluation simulates
the move window with the plant and computes the exact metrics
(:func:`motionopt.optimize.evaluate.evaluate_design`). Evaluations are cached by the
parameter vector, so the objective and the constraints of one point cost one
simulation. Deterministic: a fixed start and no randomness.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from motionopt.errors import ParameterError, SolverError
from motionopt.optimize.evaluate import (
    DesignEvaluation,
    evaluate_design,
    limit_margins,
    reference_limits,
)
from motionopt.optimize.family import FamilyParams
from motionopt.optimize.spec import ObjectiveSpec
from motionopt.optimize.window import MoveCase

__all__ = ["BlackBoxResult", "SEARCH_BOUNDS", "blackbox_optimize", "constraint_margins",
           "cobyla_search", "scalarise"]

#: Bounds of ``(r, f, s, c)`` searched (T is bounded by the problem's [optimize]).
SEARCH_BOUNDS: tuple[tuple[float, float], ...] = ((0.01, 0.5), (0.01, 0.5), (0.0, 1.0),
                                                  (0.0, 0.6))


@dataclass(frozen=True)
class BlackBoxResult:
    """Outcome of :func:`blackbox_optimize`.

    Attributes
    ----------
    success : bool
        A feasible point was found (see ``status`` for how COBYLA ended).
    status : str
        COBYLA's message.
    params : FamilyParams or FreeformParams
        The best feasible design found.
    evaluation : DesignEvaluation
        Its exact metrics (full simulation).
    objective : float
        Its scalarised objective [-].
    evaluations : int
        Simulations run.
    wall_time_s : float
    history : ndarray, shape (n, 2)
        ``(wall time [s], best feasible objective so far)`` after each evaluation.
    """

    success: bool
    status: str
    params: Any
    evaluation: DesignEvaluation
    objective: float
    evaluations: int
    wall_time_s: float
    history: np.ndarray


def scalarise(ev: DesignEvaluation, spec: ObjectiveSpec, refs: tuple[float, float, float]
              ) -> float:
    """``w_t T/T_ref + w_j JE/JE_ref + w_d D/D_ref`` of an exact evaluation."""
    w = spec.weights
    return (w[0] * ev.move_duration_s / refs[0] + w[1] * ev.jerk_energy_normalized / refs[1]
            + w[2] * ev.damage_miner / refs[2])


def margin_count(problem: Any) -> int:
    """Length of :func:`constraint_margins`: ten limits, three epsilon bounds and the
    drive's limits on the reference that the problem sets."""
    return 13 + len(reference_limits(problem))


def constraint_margins(ev: DesignEvaluation, problem: Any, spec: ObjectiveSpec) -> np.ndarray:
    """Normalised margins (>= 0 feasible) of every limit and epsilon bound."""
    if not ev.success:
        return np.full(margin_count(problem), -1.0)
    lm = limit_margins(problem, ev)

    def flag(name: str) -> float:
        return 0.0 if name not in ev.violations else -1.0

    m = [lm["current_A"], lm["voltage_limit_ratio"], lm["motor_speed_rad_s"],
         lm["wire_tension_N"], lm["final_position_m"], lm["residual_velocity_m_s"],
         lm["residual_vibration_energy_J"], flag("torque_limit_ratio"),
         flag("torque_gearbox_input_Nm"), flag("current_A")]
    m += [lm[name] for name, _, _ in reference_limits(problem)]
    for value, bound in zip(
        (ev.move_duration_s, ev.jerk_energy_normalized, ev.damage_miner), spec.bounds(), strict=True
    ):
        m.append(1.0 - value / bound if math.isfinite(bound) else 1.0)
    return np.asarray(m)


def blackbox_optimize(
    problem: Any,
    case: MoveCase,
    spec: ObjectiveSpec,
    refs: tuple[float, float, float],
    start: FamilyParams,
    *,
    model: str = "full",
    max_evaluations: int = 300,
) -> BlackBoxResult:
    """Minimise the scalarised exact objective over the family with COBYLA.

    Parameters
    ----------
    problem : Problem
        With an [optimize] section.
    case : MoveCase
    spec : ObjectiveSpec
    refs : tuple of float
        ``(T_ref, JE_ref, D_ref)`` scales of the objective.
    start : FamilyParams
        Start point.
    model : str
        Plant model simulated in the loop.
    max_evaluations : int
        Simulation budget.

    Raises
    ------
    SolverError
        If no feasible point is found (names the limits violated at the best point).
    """
    o = problem.optimize
    t_lo, t_hi = o.min_duration_s, o.max_duration_s
    t_ref = refs[0]

    def decode(z: np.ndarray) -> FamilyParams | None:
        T = float(np.clip(z[0] * t_ref, t_lo, t_hi))
        r, f, s, c = (float(np.clip(v, lo, hi)) for v, (lo, hi) in
                      zip(z[1:], SEARCH_BOUNDS, strict=True))
        if r + f > 0.5:
            f = 0.5 - r
        try:
            return FamilyParams(T, r, f, s, c)
        except ParameterError:
            return None

    def box(z: np.ndarray) -> list[float]:
        out = [z[0] * t_ref - t_lo, t_hi - z[0] * t_ref]
        for v, (lo, hi) in zip(z[1:], SEARCH_BOUNDS, strict=True):
            out += [v - lo, hi - v]
        out.append(0.5 - z[1] - z[2])
        return out

    z0 = np.array([start.duration_s / t_ref, start.rise_fraction, start.fall_fraction,
                   start.shape, start.cruise_fraction])
    return cobyla_search(problem, spec, refs, decode,
                         lambda params: evaluate_design(problem, case, params, model),
                         box, z0, max_evaluations, "design")


def cobyla_search(
    problem: Any,
    spec: ObjectiveSpec,
    refs: tuple[float, float, float],
    decode: Callable[[np.ndarray], Any],
    evaluate: Callable[[Any], DesignEvaluation],
    box: Callable[[np.ndarray], list[float]],
    z0: np.ndarray,
    max_evaluations: int,
    what: str,
) -> BlackBoxResult:
    """COBYLA over search variables ``z`` with the exact metrics in the loop.

    ``decode(z)`` gives the design (None: not a valid one), ``evaluate(design)`` its
    simulation and exact metrics, ``box(z)`` extra ``>= 0`` margins of the search box.
    Evaluations are cached by ``z``; the best feasible design found is returned (COBYLA's
    own last iterate need not be feasible). Shared by the family search and the
    free-form search.

    Raises
    ------
    SolverError
        If no feasible design is found (names the limits violated at the closest one).
    """
    from scipy.optimize import minimize

    if max_evaluations < len(z0) + 2:
        raise ParameterError(f"max_evaluations = {max_evaluations}: expected >= {len(z0) + 2} "
                             f"(COBYLA's minimum for {len(z0)} variables)")
    cache: dict[tuple[float, ...], tuple[DesignEvaluation | None, Any]] = {}
    best: dict[str, Any] = {"obj": math.inf, "params": None, "ev": None}
    least_bad: dict[str, Any] = {"viol": math.inf, "ev": None}
    history: list[tuple[float, float]] = []
    t_start = time.perf_counter()

    def run(z: np.ndarray) -> DesignEvaluation | None:
        key = tuple(np.round(z, 12))
        if key not in cache:
            params = decode(z)
            ev = evaluate(params) if params is not None else None
            cache[key] = (ev, params)
            if ev is not None and ev.success:
                margins = constraint_margins(ev, problem, spec)
                if np.all(margins >= 0.0):
                    obj = scalarise(ev, spec, refs)
                    if obj < best["obj"]:
                        best.update(obj=obj, params=params, ev=ev)
                viol = float(np.sum(np.minimum(margins, 0.0) ** 2))
                if viol < least_bad["viol"]:
                    least_bad.update(viol=viol, ev=ev)
            history.append((time.perf_counter() - t_start, best["obj"]))
        return cache[key][0]

    def objective(z: np.ndarray) -> float:
        ev = run(z)
        return scalarise(ev, spec, refs) if ev is not None and ev.success else 1e3

    def margins(z: np.ndarray) -> np.ndarray:
        ev = run(z)
        base = (constraint_margins(ev, problem, spec) if ev is not None
                else np.full(margin_count(problem), -1.0))
        return np.concatenate([base, box(z)])

    res = minimize(objective, z0, method="COBYLA",
                   constraints=[{"type": "ineq", "fun": margins}],
                   options={"maxiter": max_evaluations, "rhobeg": 0.1, "tol": 1e-5})
    wall = time.perf_counter() - t_start
    if best["params"] is None:
        ev = least_bad["ev"]
        if ev is None:
            which = "simulation failed"
        else:
            # The plant's limits and the requested bounds, on the exact metrics.
            names = (*ev.violations, *spec.unmet_bounds(
                ev.move_duration_s, ev.jerk_energy_normalized, ev.damage_miner))
            which = ", ".join(names) if names else "no single limit"
        err = SolverError(
            f"{spec.describe()}: infeasible: no evaluated {what} meets every limit "
            f"(COBYLA: {res.message}); closest {what} violates: {which}"
        )
        err.evaluations = len(cache)  # what the search spent (a caller that retries adds it)
        raise err
    return BlackBoxResult(
        # A feasible design was found; COBYLA's message says whether it converged or the
        # budget ran out.
        success=True,
        status=str(res.message),
        params=best["params"],
        evaluation=best["ev"],
        objective=float(best["obj"]),
        evaluations=len(cache),
        wall_time_s=wall,
        history=np.asarray(history),
    )
