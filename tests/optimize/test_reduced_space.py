"""The reduced-space collocation solver: its gradients, its optimum, and the back-off.

Oracles: central finite differences of consistent (Newton-solved) trajectories for the
implicit-function-theorem gradients; the cvodes simulation of the optimum for the
collocated metrics; the black-box search over the same family with simulation in the
loop for the optimum itself (the collocation, with exact gradients, must do at least
as well on the same model).
"""

from __future__ import annotations

import numpy as np
import pytest

from motionopt.errors import ParameterError
from motionopt.optimize.api import (
    collocation_optimum,
    limit_excess,
    optimize_move,
    reference_scales,
)
from motionopt.optimize.blackbox import blackbox_optimize
from motionopt.optimize.collocation import MoveCollocation
from motionopt.optimize.evaluate import evaluate_design
from motionopt.optimize.family import FamilyParams
from motionopt.optimize.reduced_space import ReducedSpaceSolver
from motionopt.optimize.spec import objective_spec


@pytest.fixture(scope="module")
def start(case):
    return FamilyParams(1.3 * case.reference_duration_s, 0.15, 0.15, 1.0, 0.0)


@pytest.fixture(scope="module")
def solver(problem, case, start):
    return ReducedSpaceSolver(MoveCollocation(problem, case, "reduced", start))


@pytest.fixture(scope="module")
def refs(problem, case):
    return reference_scales(problem, case)


def test_gradients_match_differences_of_newton_solved_trajectories(solver, refs):
    nlp = solver.nlp
    spec = objective_spec("weighted", weights=(1.0, 1.0, 1.0))
    pval = nlp.parameter_vector(spec, refs)
    x0 = nlp.initial_point(None)
    x, _, _ = solver.solve_states(x0[solver.iu], x0, pval)
    u = x[solver.iu].copy()
    u[3], u[4] = 0.8, 0.05  # interior shape and cruise: no bound in the differences' way
    solver._warm, solver._dwdu = x, None
    pt = solver._evaluate(u, pval)
    for k, h in ((0, 1e-5), (1, 1e-5), (2, 1e-5), (3, 1e-5), (4, 1e-5)):
        up, um = u.copy(), u.copy()
        up[k] += h
        um[k] -= h
        fp = solver._evaluate(up, pval).f
        fm = solver._evaluate(um, pval).f
        fd = (fp - fm) / (2 * h)
        assert pt.df[k] == pytest.approx(fd, rel=2e-3, abs=1e-6), k
    # The constraint rows too (through the inequality Jacobian's column split).
    rows = np.flatnonzero(~np.isin(solver._row_names, ["epsilon"]))[::7]
    for k in (0, 1, 3):
        up, um = u.copy(), u.copy()
        up[k] += 1e-5
        um[k] -= 1e-5
        fd = (solver._evaluate(up, pval).g - solver._evaluate(um, pval).g) / 2e-5
        np.testing.assert_allclose(pt.dg[rows, k], fd[rows], rtol=2e-3,
                                   atol=1e-5 * max(1.0, np.max(np.abs(fd[rows]))))


def test_buffered_jacobian_splits_like_the_sparse_matrix(solver, refs):
    import scipy.sparse as sp

    nlp = solver.nlp
    pval = nlp.parameter_vector(objective_spec("time"), refs)
    x = nlp.initial_point(None)
    (nz,) = solver._jac(x, pval)
    full = sp.csc_matrix(solver._jac.fun(x, pval).sparse())
    split = solver._jac_split
    assert abs(split.states(nz) - full[:, solver.iw]).max() == 0.0
    np.testing.assert_array_equal(split.design(nz), full[:, solver.iu].toarray())


def test_chord_newton_reaches_the_newton_solution(solver, refs):
    """Started on a stale LU (another design's), the iteration converges to the same
    trajectory as Newton with a fresh Jacobian at every step."""
    nlp = solver.nlp
    pval = nlp.parameter_vector(objective_spec("time"), refs)
    x0 = nlp.initial_point(None)
    u = x0[solver.iu].copy()
    x_a, lu_a, _ = solver.solve_states(u, x0, pval)
    u_b = u.copy()
    u_b[0] *= 0.97
    u_b[3] = 0.6
    before = solver.factorizations
    x_newton, _, du_newton = solver.solve_states(u_b, x_a, pval)
    newton_lus = solver.factorizations - before
    before = solver.factorizations
    x_chord, _, du_chord = solver.solve_states(u_b, x_a, pval, lu=lu_a)
    chord_lus = solver.factorizations - before
    assert np.max(np.abs(solver._residual(x_chord, pval))) < 1e-7
    np.testing.assert_allclose(x_chord, x_newton, rtol=0, atol=1e-7)
    np.testing.assert_allclose(du_chord, du_newton, rtol=1e-6, atol=1e-9)
    # The stale LU was used: fewer factorisations than Newton from the same start.
    assert 1 <= chord_lus < newton_lus


def test_designs_beyond_the_family_edge_are_extended_linearly(solver, refs):
    """r + f > 1/2 (a plateau of negative length) has no trajectory: the solver
    evaluates the edge and extends to first order; the linear r + f row stays exact."""
    nlp = solver.nlp
    pval = nlp.parameter_vector(objective_spec("time"), refs)
    x0 = nlp.initial_point(None)
    solver._warm, _, _ = solver.solve_states(x0[solver.iu], x0, pval)
    solver._dwdu, solver._lu = None, None
    u = x0[solver.iu].copy()
    u[1], u[2] = 0.40, 0.11
    edge = u.copy()
    edge[1], edge[2] = 0.395, 0.105
    out = solver._evaluate_in_family(u, pval)
    at_edge = solver._evaluate(edge, pval)
    assert out.f == pytest.approx(at_edge.f + at_edge.df @ (u - edge), rel=1e-12)
    row = solver._row_names == "rise_plus_fall"
    assert out.g[row] == pytest.approx([0.51], rel=1e-12)
    np.testing.assert_array_equal(out.x, at_edge.x)


def test_backoff_is_validated(solver):
    with pytest.raises(ParameterError, match="unknown constraint groups"):
        solver.tightened_bounds({"no_such_limit": 0.1})
    with pytest.raises(ParameterError, match="expected 0 <= value < 1"):
        solver.tightened_bounds({"motor_speed_rad_s": 1.5})
    lo, hi = solver.tightened_bounds({"motor_speed_rad_s": 0.1})
    rows = solver._row_names == "motor_speed_rad_s"
    np.testing.assert_allclose(hi[rows], 0.9 * solver._hi_all[rows])
    np.testing.assert_allclose(lo[rows], 0.9 * solver._lo_all[rows])


def test_time_optimum_is_verified_and_beats_the_black_box(problem, case, start, refs, solver):
    spec = objective_spec("time")
    sol, backoff, _ = collocation_optimum(problem, case, spec, refs, start, "reduced")
    assert sol.success
    ev = evaluate_design(problem, case, sol.params, "full")
    assert ev.feasible, ev.violations
    # The back-off is what the full simulation measured, nothing invented.
    assert set(backoff) <= {name for name, _, _ in solver.nlp.blocks}
    # The collocated metrics are those of the simulated machine.
    assert sol.jerk_energy_normalized == pytest.approx(ev.jerk_energy_normalized, rel=0.15)
    assert sol.damage_surrogate == pytest.approx(ev.damage_surrogate, rel=0.05)
    bb = blackbox_optimize(problem, case, spec, refs, start, model="reduced",
                           max_evaluations=400)
    assert bb.success
    assert sol.cycle_time_s <= bb.params.duration_s * 1.001


def test_collocation_meets_a_requested_bound_on_exact_metrics(problem):
    """The bound holds on the collocated JE; the verification's exact JE must meet it
    too (the bound is backed off until it does)."""
    res = optimize_move(problem, objective="time", max_jerk_energy=0.1, model="reduced",
                        method="collocation")
    assert res.verified and not res.unmet_bounds
    assert res.verification.jerk_energy_normalized <= 0.1


def test_limit_excess_reads_the_evaluation(problem, case):
    fast = FamilyParams(4.0, 0.25, 0.25, 1.0, 0.0)
    ev = evaluate_design(problem, case, fast, "reduced")
    excess = limit_excess(problem, ev)
    assert set(excess) == {n if n != "current_A" else "current_1_A" for n in ev.violations} \
        | ({"current_2_A"} if "current_A" in ev.violations else set())
    if "residual_velocity_m_s" in excess:
        lim = problem.optimize.residual_velocity_m_s
        assert excess["residual_velocity_m_s"] == pytest.approx(
            abs(ev.final_velocity_m_s) / lim - 1.0)



def test_cli_collocation_prints_the_verified_optimum(tmp_path, capsys):
    import json
    from pathlib import Path

    from motionopt.cli import main

    problem_file = Path(__file__).resolve().parents[2] / "problems" / "vpr_gripper_arm.toml"
    code = main(["optimize", str(problem_file), "--method", "collocation", "--model",
                 "reduced", "--objective", "time", "--json", "--out", str(tmp_path)])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and doc["success"] and doc["verified"]
    assert doc["method"] == "collocation" and doc["model"] == "reduced"
    assert doc["verification"]["feasible"]
    assert json.loads((tmp_path / "optimum.json").read_text())["cycle_time_s"] == \
        doc["cycle_time_s"]


def test_infeasible_collocation_request_names_the_limits(problem):
    from motionopt.errors import SolverError
    from motionopt.optimize.api import optimize_move

    with pytest.raises(SolverError, match="infeasible.*solver status.*binding: .*max_time_s"):
        optimize_move(problem, objective="jerk", max_time_s=2.5, model="reduced",
                      method="collocation")


def test_full_model_collocation_from_the_reduced_optimum(problem, case, start, refs):
    # Collocation over the full closed loop (motors, DFOC with observer, drivetrain),
    # warm-started at the reduced model's optimum: verified, and at least as short as
    # the black box with the full simulation in the loop.
    from motionopt.optimize.api import optimize_move

    res = optimize_move(problem, objective="time", model="full", method="collocation")
    assert res.success and res.verified, res.status
    assert res.model == "full" and "warm start: reduced-model collocation" in res.status
    bb = blackbox_optimize(problem, case, objective_spec("time"), refs, start, model="full",
                           max_evaluations=300)
    assert res.verification.cycle_time_s <= bb.params.duration_s * 1.001
