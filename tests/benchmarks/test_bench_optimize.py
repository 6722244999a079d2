"""Benchmarks of the optimiser: the surrogate's validation study and the optimum's cost.

Run with ``pytest -m bench tests/benchmarks/test_bench_optimize.py``; the figures go to
``results/benchmarks/optimize.json``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from motionopt.fileio import atomic_write_text, dumps_json
from motionopt.optimize.api import optimize_move
from motionopt.optimize.evaluate import evaluate_design
from motionopt.optimize.family import FamilyParams, family_peaks
from motionopt.optimize.window import move_case
from motionopt.problem import load_problem

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "results" / "benchmarks" / "optimize.json"
FIGURES: dict = {}


def _problem():
    return load_problem(ROOT / "problems" / "vpr_gripper_arm.toml")


def _random_profiles(problem, case, n, model, seed=2026):
    """Random family members of the hoisting move within the drive's limits, simulated."""
    rng = np.random.default_rng(seed)
    k = problem.plant.load_per_motor_rad
    out = []
    while len(out) < n:
        r = rng.uniform(0.02, 0.25)
        p = FamilyParams(case.reference_duration_s * rng.uniform(0.85, 1.6), r,
                         rng.uniform(0.02, 0.5 - r), rng.uniform(), rng.uniform(0.0, 0.4))
        if family_peaks(case.displacement_m, p).velocity_m_s / k > \
                problem.optimize.max_motor_speed_rad_s:
            continue
        ev = evaluate_design(problem, case, p, model)
        if ev.success and not {"current_A", "voltage_limit_ratio", "torque_limit_ratio"} & set(
            ev.violations
        ):
            out.append(ev)
    return out


def _write():
    atomic_write_text(RESULTS, dumps_json(FIGURES) + "\n")


@pytest.mark.bench
@pytest.mark.parametrize("model, n", [("reduced", 200), ("full", 50)])
def test_surrogate_rank_correlation(model, n):
    from scipy.stats import spearmanr

    problem = _problem()
    case = move_case(problem)
    start = time.perf_counter()
    evs = _random_profiles(problem, case, n, model)
    wall = time.perf_counter() - start
    exact = np.array([e.damage_miner for e in evs])
    sur = np.array([e.damage_surrogate for e in evs])
    rel = np.abs(sur / exact - 1.0)
    rho = float(spearmanr(exact, sur)[0])
    FIGURES[f"surrogate_study_{model}"] = {
        "profiles": n,
        "model": model,
        "spearman": rho,
        "relative_error_median": float(np.median(rel)),
        "relative_error_p95": float(np.percentile(rel, 95)),
        "relative_error_max": float(np.max(rel)),
        "wall_time_s": wall,
    }
    _write()
    assert rho >= 0.95


@pytest.mark.bench
def test_optima_verified_and_cost_against_one_simulation():
    problem = _problem()
    case = move_case(problem)
    # Baseline in the same run: one full-model simulation with exact metrics.
    start = time.perf_counter()
    evaluate_design(problem, case, FamilyParams(case.reference_duration_s, 0.125, 0.125, 0.0,
                                                0.0))
    t_sim = time.perf_counter() - start
    rows = []
    t_max = 1.2 * case.reference_duration_s
    for objective, kw in (("time", {}), ("jerk", {"max_time_s": t_max}),
                          ("damage", {"max_time_s": t_max}), ("weighted", {})):
        start = time.perf_counter()
        res = optimize_move(problem, objective=objective, model="full", max_evaluations=300,
                            **kw)
        wall = time.perf_counter() - start
        v = res.verification
        rows.append({
            "objective": res.spec_text,
            "verified": res.verified,
            "cycle_time_s": v.cycle_time_s,
            "jerk_energy_normalized": v.jerk_energy_normalized,
            "damage_miner": v.damage_miner,
            "damage_surrogate": v.damage_surrogate,
            "surrogate_relative_error": abs(v.damage_surrogate - v.damage_miner) / v.damage_miner,
            "evaluations": res.evaluations,
            "wall_time_s": wall,
            "ratio_to_one_simulation": wall / t_sim,
        })
    FIGURES["blackbox_optima_full_model"] = {"one_simulation_s": t_sim, "optima": rows}
    _write()
    assert all(r["surrogate_relative_error"] <= 0.10 for r in rows)


@pytest.mark.bench
def test_collocation_against_the_black_box():
    """Same objectives, same run: the collocation (reduced-space Radau; on the reduced
    model, and on the full model started from the reduced model's optimum; limits backed
    off until the full simulation meets them) against COBYLA with the full simulation and
    exact metrics in the loop. The figure of merit is the wall time each takes to reach
    an objective within 1 % of the black box's best."""
    from motionopt.optimize.api import reference_scales
    from motionopt.optimize.blackbox import blackbox_optimize, scalarise
    from motionopt.optimize.spec import objective_spec

    problem = _problem()
    case = move_case(problem)
    refs = reference_scales(problem, case)
    start = FamilyParams(1.3 * case.reference_duration_s, 0.15, 0.15, 1.0, 0.0)
    t_max = 1.2 * case.reference_duration_s
    rows = []
    for objective, kw in (("time", {}), ("jerk", {"max_time_s": t_max}),
                          ("damage", {"max_time_s": t_max}), ("weighted", {})):
        spec = objective_spec(objective, **kw)
        bb = blackbox_optimize(problem, case, spec, refs, start, model="full",
                               max_evaluations=300)
        hist = bb.history
        reach = hist[hist[:, 1] <= bb.objective * 1.01 + 1e-12, 0]
        t_bb = float(reach[0]) if reach.size else float("nan")
        row = {"objective": spec.describe(), "objective_blackbox_best": bb.objective,
               "blackbox_time_to_within_1pct_s": t_bb, "blackbox_total_s": bb.wall_time_s,
               "blackbox_evaluations": bb.evaluations}
        for model in ("reduced", "full"):
            t0 = time.perf_counter()
            try:
                res = optimize_move(problem, objective=objective, method="collocation",
                                    model=model, **kw)
                wall = time.perf_counter() - t0
                obj = scalarise(res.verification, spec, refs)
                row[f"collocation_{model}"] = {
                    "time_s": wall, "objective": obj, "verified": res.verified,
                    "cycle_time_s": res.verification.cycle_time_s,
                    "within_1pct": bool(obj <= bb.objective * 1.01),
                    "speedup_vs_blackbox": t_bb / wall, "status": res.status}
            except Exception as exc:  # recorded: a benchmark reports, it does not hide
                row[f"collocation_{model}"] = {"time_s": time.perf_counter() - t0,
                                               "error": str(exc), "verified": False}
        rows.append(row)
    FIGURES["collocation_vs_blackbox"] = {
        "target": "collocation reaches within 1 % of the black box's best >= 10x faster",
        "rows": rows,
    }
    _write()
    assert all(r[f"collocation_{m}"]["verified"] for r in rows for m in ("reduced", "full"))


@pytest.mark.bench
def test_collocation_cost_floor():
    """What any design-space collocation of the full model pays before its first design
    step, against what 10x the black box's speed would allow (same run).

    The floor: build the NLP, its exact Jacobians, one state solve (Newton from the
    simulated guess) and the full simulation that verifies the optimum. Each design
    iteration then costs at least one sparse LU of the collocation Jacobian, measured
    here against one simulation with exact metrics (the black box's iteration)."""
    from motionopt.optimize.api import reference_scales
    from motionopt.optimize.blackbox import blackbox_optimize
    from motionopt.optimize.collocation import MoveCollocation
    from motionopt.optimize.reduced_space import ReducedSpaceSolver
    from motionopt.optimize.spec import objective_spec

    problem = _problem()
    case = move_case(problem)
    refs = reference_scales(problem, case)
    start = FamilyParams(1.3 * case.reference_duration_s, 0.15, 0.15, 1.0, 0.0)
    t0 = time.perf_counter()
    evaluate_design(problem, case, start, "full")
    t_sim = time.perf_counter() - t0
    rows = {}
    for objective, kw in (("time", {}), ("weighted", {})):
        spec = objective_spec(objective, **kw)
        bb = blackbox_optimize(problem, case, spec, refs, start, model="full",
                               max_evaluations=300)
        hist = bb.history
        rows[spec.describe()] = float(hist[hist[:, 1] <= bb.objective * 1.01 + 1e-12, 0][0])
    t0 = time.perf_counter()
    nlp = MoveCollocation(problem, case, "full", start)
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    solver = ReducedSpaceSolver(nlp)
    t_jac = time.perf_counter() - t0
    pval = nlp.parameter_vector(objective_spec("time"), refs)
    x0 = nlp.initial_point(None)
    t0 = time.perf_counter()
    x, _, _ = solver.solve_states(x0[solver.iu], x0, pval)
    t_state = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(5):
        solver._factor(x, pval)
    t_lu = (time.perf_counter() - t0) / 5
    floor = t_build + t_jac + t_state + t_sim
    FIGURES["collocation_floor_full_model"] = {
        "nlp_build_s": t_build,
        "exact_jacobians_s": t_jac,
        "first_state_solve_s": t_state,
        "one_simulation_with_metrics_s": t_sim,
        "floor_before_any_design_step_s": floor,
        "one_jacobian_and_lu_s": t_lu,
        "lu_per_simulation": t_lu / t_sim,
        "blackbox_time_to_within_1pct_s": rows,
        "time_allowed_for_10x_s": {k: v / 10.0 for k, v in rows.items()},
    }
    _write()
    assert np.max(np.abs(solver._residual(x, pval))) < 1e-7  # the state solve converged


@pytest.mark.bench
def test_fifteen_point_front():
    """The case study's 15-budget front with warm starts (full model), against one
    optimum in the same run; plus the law scans and law-targeted points."""
    from motionopt.optimize.pareto import pareto_front

    problem = _problem()
    start = time.perf_counter()
    optimize_move(problem, objective="time", model="full", max_evaluations=150)
    t_one = time.perf_counter() - start
    start = time.perf_counter()
    front = pareto_front(problem, points=15, model="full", max_evaluations=150)
    wall = time.perf_counter() - start
    FIGURES["pareto_front_15"] = {
        "status": front.status,
        "wall_time_s": wall,
        "one_optimum_s": t_one,
        "ratio_to_one_optimum": wall / t_one,
        "target": "15-point front with warm starts within a minute",
        "dominance": front.dominance,
    }
    _write()
    assert front.success
