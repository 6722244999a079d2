"""Benchmarks of the optimiser: the collocation against the black box, in one run.

Run with ``pytest -m bench tests/benchmarks/test_bench_optimize.py`` (or ``motionopt
bench``); the figures go to ``results/benchmarks/optimize.json``. Every target is a
ratio against the black box over the profile family measured in the same run, on the
case study as it is and with the speed loop's inertia feedforward switched on
(``acceleration_feedforward_gain = 1``), every optimum verified on the full model.
"""

from __future__ import annotations

import dataclasses
import os
import statistics
import time
from pathlib import Path

import numpy as np
import pytest

from motionopt.errors import SolverError
from motionopt.fileio import atomic_write_text, dumps_json
from motionopt.optimize.api import move_nlp, optimize_move, reference_scales
from motionopt.optimize.evaluate import evaluate_design
from motionopt.optimize.family import FamilyParams, family_peaks
from motionopt.optimize.window import move_case
from motionopt.problem import load_problem

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "results" / "benchmarks" / "optimize.json"
FIGURES: dict = {}
#: Repetitions of each cold optimum whose median wall time is compared.
REPEATS = 3


def _problem(feedforward: float = 0.0):
    p = load_problem(ROOT / "problems" / "vpr_gripper_arm.toml")
    if feedforward == p.plant.control.acceleration_feedforward_gain:
        return p
    control = dataclasses.replace(p.plant.control, acceleration_feedforward_gain=feedforward)
    return dataclasses.replace(p, plant=dataclasses.replace(p.plant, control=control))


#: The mesh refined at the ends with narrow NLP friction (``[optimize]
#: end_refinement_*``, widths this fraction of the defaults): a second configuration
#: measured at the family's min-JE duration.
END_REFINEMENT = {"end_refinement_pieces": 3, "end_refinement_split": 8}
NARROW_WIDTHS = 0.05


def _end_refined(problem):
    from motionopt.optimize.nlp_model import nlp_smoothing

    s = nlp_smoothing(problem)
    return dataclasses.replace(problem, optimize=dataclasses.replace(
        problem.optimize, **END_REFINEMENT,
        nlp_friction_speed_rad_s=NARROW_WIDTHS * s.speed_rad_s,
        nlp_friction_velocity_m_s=NARROW_WIDTHS * s.velocity_m_s))


#: The start and stop windows of the jerk energy's breakdown (:func:`_je_by_phase`) [s].
EDGE_S = 0.3


def _je_by_phase(problem, case, res):
    """The exact jerk energy of an optimum's move (normalised, as in its verification) in
    ``[0, EDGE_S]``, in the middle and from ``T - EDGE_S`` to the end of the settle
    window, from a new full-model simulation."""
    from motionopt.metrics import evaluate_jerk_energy
    from motionopt.optimize.window import MoveWindow
    from motionopt.plant.simulate import simulate

    move = res.trajectory(case)
    sim = simulate(problem, MoveWindow(move, case), model="full")
    keep = sim.t >= -1e-9
    t = sim.t[keep]
    je = evaluate_jerk_energy(problem, sim.signals["velocity_m_s"][keep],
                              problem.metrics.sample_time_s,
                              duration_s=case.reference_duration_s)
    total = je.jerk_energy_normalized
    share = je.cumulative / je.cumulative[-1] * total
    start = float(np.interp(EDGE_S, t, share))
    stop = float(total - np.interp(move.duration_s - EDGE_S, t, share))
    return {"total": total, "start": start, "middle": total - start - stop, "stop": stop}


def _write():
    atomic_write_text(RESULTS, dumps_json(FIGURES) + "\n")


@pytest.fixture(scope="module", autouse=True)
def _load_average():
    """The machine's 1/5/15-minute load average at the start and the end of the run:
    the wall times are shared-machine figures, the ratios are what count."""
    FIGURES["load_average"] = {"start": list(os.getloadavg())}
    yield
    FIGURES["load_average"]["end"] = list(os.getloadavg())
    _write()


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
        "profiles": n, "model": model, "spearman": rho,
        "relative_error_median": float(np.median(rel)),
        "relative_error_p95": float(np.percentile(rel, 95)),
        "relative_error_max": float(np.max(rel)), "wall_time_s": wall,
    }
    _write()
    assert rho >= 0.95


def _row(res, wall, error=None):
    if res is None:
        # A search that found no design meeting every limit: recorded as such, with the
        # solver's own message and the time it took to give up.
        return {"found": False, "verified": False, "error": error, "wall_time_s": wall}
    v = res.verification
    out = {"objective": res.spec_text, "verified": res.verified,
           "move_duration_s": v.move_duration_s,
           "jerk_energy_normalized": v.jerk_energy_normalized, "damage_miner": v.damage_miner,
           "wall_time_s": wall, "evaluations": res.evaluations}
    if res.method == "collocation":
        out |= {"ipopt_iterations": res.evaluations,
                "nlp_damage_relative_to_miner": res.nlp_damage / v.damage_miner - 1.0,
                # The same surrogate on the full model's torque: what of the NLP's error
                # is the surrogate's own, and what the NLP model's torque.
                "sampled_surrogate_relative_to_miner": v.damage_surrogate / v.damage_miner
                - 1.0,
                "backoff_rounds": res.rounds, "backoff": res.backoff, "status": res.status}
    return out


def _attempt(**kw):
    """``(result or None, SolverError message or None)`` of one optimum."""
    try:
        return optimize_move(**kw), None
    except SolverError as exc:
        return None, str(exc)


def _timed(repeats, **kw):
    """``(result or None, median wall time, all wall times, error message or None)`` of
    ``repeats`` identical runs (the searches are deterministic: one failure, all fail)."""
    walls, res, error = [], None, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res, error = _attempt(**kw)
        walls.append(time.perf_counter() - t0)
    return res, statistics.median(walls), walls, error


def _met(value, target):
    """``value <= target``, or None when not measured (a search found no design; its
    error is recorded in its row)."""
    return None if value is None else value <= target


def _ratio(num, den):
    """``num / den``, or None when either side was not found."""
    return None if num is None or den is None else num / den


def _blackbox_front(problem, points=15, max_evaluations=150):
    """Yesterday's front, the baseline of the front benchmark, as the commit before the
    collocation engine computed it: the black box over the family for the time
    optimum, one point aimed at each law at its shortest feasible duration (the same
    law scans as today's front), then ``min JE/JE_ref + D/D_ref s.t. T <= T_k`` on
    ``points - 1`` budgets up to 1.6 T_ref, each started from the best design so far
    within its budget; the Ruckig references."""
    from motionopt.errors import SolverError
    from motionopt.optimize.family import law_parameters
    from motionopt.optimize.pareto import LAWS, _ruckig_references, shortest_feasible_law

    case = move_case(problem)
    refs = reference_scales(problem, case)
    ref = problem.reference
    fastest = optimize_move(problem, objective="time", method="blackbox",
                            max_evaluations=max_evaluations)
    out = [fastest]
    for law in LAWS:
        at_ref = evaluate_design(problem, case, law_parameters(
            law, case.reference_duration_s, ref.blend_fraction, ref.cruise_fraction), "full")
        try:
            lp, lev = shortest_feasible_law(problem, case, law, at_reference=at_ref)
            out.append(optimize_move(
                problem, objective="weighted", method="blackbox",
                weights=(0.0, refs[1] / lev.jerk_energy_normalized, refs[2] / lev.damage_miner),
                max_time_s=lev.move_duration_s, max_jerk_energy=lev.jerk_energy_normalized,
                max_damage=lev.damage_miner, max_evaluations=max_evaluations, start=lp))
        except SolverError:
            pass
    t_lo = fastest.verification.move_duration_s
    for t_k in np.linspace(t_lo, max(1.6 * case.reference_duration_s, 1.2 * t_lo),
                           points)[1:]:
        within = [p for p in out if p.verification.move_duration_s <= t_k]
        start = min(within, key=lambda p: p.verification.jerk_energy_normalized / refs[1]
                    + p.verification.damage_miner / refs[2]).params
        try:
            out.append(optimize_move(problem, objective="weighted", weights=(0.0, 1.0, 1.0),
                                     max_time_s=float(t_k), method="blackbox",
                                     max_evaluations=max_evaluations, start=start))
        except SolverError:
            pass
    _ruckig_references(problem, case)
    return out


@pytest.mark.bench
@pytest.mark.parametrize("feedforward", [0.0, 1.0], ids=["ff_off", "ff_on"])
def test_collocation_against_the_black_box(feedforward):
    """The issue's targets, each a ratio in this run: quality of the time, JE and damage
    optima against the family's, cold wall time per objective, a warm front point, the
    15-point front against yesterday's."""
    from motionopt.optimize.pareto import pareto_front

    problem = _problem(feedforward)
    case = move_case(problem)
    t_max = 1.2 * case.reference_duration_s
    key = f"collocation_vs_blackbox_{'ff_on' if feedforward else 'ff_off'}"
    fig: dict = {"acceleration_feedforward_gain": feedforward}
    FIGURES[key] = fig

    # The one-time build, cached per problem (reported apart from the solves).
    t0 = time.perf_counter()
    nlp = move_nlp(problem)
    nlp.prepare(warm=False)
    nlp.prepare(warm=True)
    fig["nlp_build_s"] = time.perf_counter() - t0
    fig["nlp_size"] = {"variables": nlp._n_x, "constraints": nlp._n_g}

    objectives = {"time": {}, "jerk": {"max_time_s": t_max}, "damage": {"max_time_s": t_max},
                  "weighted": {}}
    rows, family, colloc = {}, {}, {}
    fig["cold_optima"] = rows
    for name, kw in objectives.items():
        bb, bb_wall, _, bb_err = _timed(REPEATS, problem=problem, objective=name,
                                        method="blackbox", max_evaluations=300, **kw)
        co, co_wall, walls, co_err = _timed(REPEATS, problem=problem, objective=name, **kw)
        family[name], colloc[name] = bb, co
        rows[name] = {"blackbox": _row(bb, bb_wall, bb_err),
                      "collocation": _row(co, co_wall, co_err),
                      "collocation_walls_s": walls,
                      "wall_time_ratio": (co_wall / bb_wall if bb is not None
                                          and co is not None else None)}
        _write()
    ratios = [r["wall_time_ratio"] for r in rows.values() if r["wall_time_ratio"] is not None]
    fig["cold_wall_time_ratio_median_over_objectives"] = (statistics.median(ratios)
                                                          if ratios else None)

    # Quality at the family's own operating points (the family's min-JE duration, or the
    # cold bound when the black box found no min-JE design).
    fb = {k: (v.verification if v is not None else None) for k, v in family.items()}
    t_fam = fb["jerk"].move_duration_s if fb["jerk"] is not None else t_max
    je_at, je_err = _attempt(problem=problem, objective="jerk", max_time_s=t_fam)
    d_at, d_err = _attempt(problem=problem, objective="damage", max_time_s=t_fam)
    ve = {k: (v.verification if v is not None else None)
          for k, v in (("je", je_at), ("d", d_at), ("time", colloc["time"]))}

    def _q(side, fam, field):
        return _ratio(getattr(ve[side], field, None), getattr(fb[fam], field, None))

    # The shortest move the drive could make at all (rigid drivetrain, torque and speed
    # limits only): how much of the family's duration any profile could still win.
    from motionopt.optimize.bound import shortest_rigid_move

    bound = shortest_rigid_move(problem).move_duration_s
    t_family = getattr(fb["time"], "move_duration_s", None)
    t_colloc = getattr(ve["time"], "move_duration_s", None)
    quality = {
        "time_optimum_ratio": _q("time", "time", "move_duration_s"),
        "rigid_time_lower_bound_s": bound,
        "rigid_bound_over_family_time": _ratio(bound, t_family),
        "time_optimum_over_rigid_bound": _ratio(t_colloc, bound),
        "family_time_over_rigid_bound": _ratio(t_family, bound),
        # The duration the 0.75 target asks for, against the rigid bound: how close to a
        # drivetrain without elasticity, lag or settling the move would have to come.
        "time_target_over_rigid_bound": _ratio(0.75 * t_family if t_family else None, bound),
        "family_min_je_duration_s": t_fam,
        "min_je_ratio_je": _q("je", "jerk", "jerk_energy_normalized"),
        "min_je_ratio_miner": _q("je", "jerk", "damage_miner"),
        "min_damage_ratio_miner": _q("d", "damage", "damage_miner"),
        # The family's min-JE optimum is a family design feasible at this bound, so the
        # family's min damage is at most its Miner sum: a ratio against it is a lower bound
        # of min_damage_ratio_miner (recorded for when the black box's damage search fails).
        "min_damage_miner_ratio_to_family_min_je_optimum": _q("d", "jerk", "damage_miner"),
        "verified": bool(je_at is not None and je_at.verified
                         and d_at is not None and d_at.verified),
        "min_je_at_family_duration": _row(je_at, getattr(je_at, "wall_time_s", None), je_err),
        "min_damage_at_family_duration": _row(d_at, getattr(d_at, "wall_time_s", None),
                                              d_err),
    }
    fig["quality"] = quality
    _write()

    # The same two optima on the mesh refined at the ends with narrow NLP friction
    # (README: the NLP's wide friction misses the stick and slip at the start and the
    # stop, which the payload's jerk sees).
    refined = _end_refined(problem)
    t0 = time.perf_counter()
    r_nlp = move_nlp(refined)
    r_nlp.prepare(warm=False)
    r_build = time.perf_counter() - t0
    je_r, je_r_err = _attempt(problem=refined, objective="jerk", max_time_s=t_fam)
    d_r, d_r_err = _attempt(problem=refined, objective="damage", max_time_s=t_fam)
    ve_r = {k: (v.verification if v is not None else None) for k, v in (("je", je_r),
                                                                         ("d", d_r))}
    quality["end_refined"] = {
        "settings": {**END_REFINEMENT, "nlp_friction_width_fraction_of_default":
                     NARROW_WIDTHS, "describe": r_nlp.describe()},
        "nlp_build_s": r_build,
        "nlp_size": {"variables": r_nlp._n_x, "constraints": r_nlp._n_g},
        "min_je_ratio_je": _ratio(getattr(ve_r["je"], "jerk_energy_normalized", None),
                                  getattr(fb["jerk"], "jerk_energy_normalized", None)),
        "min_je_ratio_miner": _ratio(getattr(ve_r["je"], "damage_miner", None),
                                     getattr(fb["jerk"], "damage_miner", None)),
        "min_damage_ratio_miner": _ratio(getattr(ve_r["d"], "damage_miner", None),
                                         getattr(fb["damage"], "damage_miner", None)),
        "min_je_at_family_duration": _row(je_r, getattr(je_r, "wall_time_s", None),
                                          je_r_err),
        "min_damage_at_family_duration": _row(d_r, getattr(d_r, "wall_time_s", None),
                                              d_r_err),
        "min_je_nlp_over_exact": _ratio(getattr(je_r, "nlp_jerk_energy", None),
                                        getattr(ve_r["je"], "jerk_energy_normalized", None)),
    }
    quality["min_je_nlp_over_exact"] = _ratio(getattr(je_at, "nlp_jerk_energy", None),
                                              getattr(ve["je"], "jerk_energy_normalized", None))
    # Where the exact JE of the three min-JE moves comes from: the start and the stop
    # (where the plant's friction sticks and slips) against the middle of the move.
    quality["je_by_phase"] = {"edge_s": EDGE_S} | {
        name: _je_by_phase(problem, case, res) for name, res in (
            ("family", family["jerk"]), ("collocation", je_at), ("end_refined", je_r))
        if res is not None and res.verification.success}
    _write()

    # The 15-point front against yesterday's (black box), both from a built NLP.
    t0 = time.perf_counter()
    front = pareto_front(problem, points=15)
    t_front = time.perf_counter() - t0
    t0 = time.perf_counter()
    old = _blackbox_front(problem, points=15)
    t_old = time.perf_counter() - t0
    warm = [p.wall_time_s for p in front.points if p.solution is not None
            and "given start" in p.status]
    one_bb = statistics.median(r["blackbox"]["wall_time_s"] for r in rows.values()
                               if r["blackbox"]["verified"])
    fig["front"] = {
        "status": front.status, "points": len(front.points), "wall_time_s": t_front,
        "blackbox_front_wall_time_s": t_old,
        "blackbox_front_points_verified": sum(p.verified for p in old),
        "ratio_to_blackbox_front": t_front / t_old,
        "warm_point_median_s": statistics.median(warm) if warm else None,
        "one_blackbox_optimum_median_s": one_bb,
        "warm_point_ratio_to_one_blackbox_optimum":
            statistics.median(warm) / one_bb if warm else None,
        "dominance_of_the_laws_at_their_shortest_feasible_duration": front.dominance,
        "paper_duration": front.paper_duration,
        "left_out": list(front.left_out),
    }
    fig["targets"] = {
        "time_optimum_ratio <= 0.75": _met(quality["time_optimum_ratio"], 0.75),
        "min_je: JE ratio <= 0.7": _met(quality["min_je_ratio_je"], 0.7),
        "min_je: Miner ratio <= 0.7": _met(quality["min_je_ratio_miner"], 0.7),
        "min_damage: Miner ratio <= 0.7": _met(quality["min_damage_ratio_miner"], 0.7),
        "end-refined min_je: JE ratio <= 0.7": _met(
            quality["end_refined"]["min_je_ratio_je"], 0.7),
        "end-refined min_je: Miner ratio <= 0.7": _met(
            quality["end_refined"]["min_je_ratio_miner"], 0.7),
        "cold median wall time ratio <= 0.5 (per objective)":
            {k: _met(r["wall_time_ratio"], 0.5) for k, r in rows.items()},
        "warm front point <= 0.1 x one black-box optimum":
            bool(warm) and statistics.median(warm) / one_bb <= 0.1,
        "15-point front <= 0.5 x the black box's": t_front / t_old <= 0.5,
    }
    _write()
    assert all(r["collocation"]["verified"] for r in rows.values())
    assert quality["verified"] and front.success
    assert all(p.verified for p in front.points)
