"""The optimiser on the case study's hoisting move and on a second machine.

Oracles: the full-model simulation with exact metrics (the verification is the referee,
re-run here independently), the family optimum a free-form search starts from, and a
deliberately wrong NLP (another payload) whose optimum the verification must reject.
"""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from motionopt.cli import main
from motionopt.errors import ParameterError, SolverError
from motionopt.optimize import api
from motionopt.optimize.api import optimize_move, reference_scales
from motionopt.optimize.blackbox import scalarise
from motionopt.optimize.collocation import MoveNLP
from motionopt.optimize.evaluate import evaluate_trajectory
from motionopt.optimize.freeform import FreeformParams
from motionopt.optimize.nlp_model import nlp_smoothing
from motionopt.optimize.spec import objective_spec

from .conftest import CASE_STUDY, SECOND_MACHINE


@pytest.fixture(scope="module")
def time_optimum(problem):
    return optimize_move(problem, objective="time")


def test_time_optimum_is_a_verified_free_form_move(problem, case, time_optimum):
    res = time_optimum
    assert res.success and res.verified, res.status
    assert res.method == "collocation" and isinstance(res.params, FreeformParams)
    # The referee, re-run here: the full model with exact metrics meets every limit.
    again = evaluate_trajectory(problem, case, res.trajectory(case), "full")
    assert again.feasible and again.move_duration_s == res.verification.move_duration_s
    assert again.jerk_energy_normalized == pytest.approx(
        res.verification.jerk_energy_normalized, rel=1e-6)
    assert "IPOPT Solve_Succeeded" in res.status and "NLP model" in res.status
    assert res.build_time_s >= 0.0 and res.evaluations > 0


def test_every_law_guess_reaches_the_same_time_optimum(problem, case):
    """The premise of a single cold start for the time optimum: the first solve from each
    of the law guesses that the retries use ends at one optimum, not at local optima a
    wire period apart (as on an earlier model of the case study, 3.71 s and 4.08 s). If a
    model change breaks this, the time objective needs a multi-start again."""
    nlp = api.move_nlp(problem)
    spec = objective_spec("time")
    t0 = 1.2 * case.reference_duration_s
    durations = []
    for name, guess in api.law_guesses(problem, case, nlp.n_move, t0):
        sol = nlp.solve(spec, guess)
        assert sol.success, f"{name}: {sol.status}"
        durations.append(sol.move_duration_s)
    assert max(durations) - min(durations) < 1e-3 * min(durations), durations


@pytest.mark.parametrize("objective, bound", [("time", None), ("jerk", 1.2), ("damage", 1.2),
                                              ("weighted", None)])
def test_free_form_is_never_worse_than_the_family_optimum_it_starts_from(
        problem, case, objective, bound):
    kw = {} if bound is None else {"max_time_s": bound * case.reference_duration_s}
    family = optimize_move(problem, objective=objective, method="blackbox",
                           max_evaluations=40, **kw)
    assert family.verified
    free = optimize_move(problem, objective=objective, start=family.params, **kw)
    assert free.verified, free.status
    spec = objective_spec(objective, **kw)
    refs = reference_scales(problem, case)
    assert scalarise(free.verification, spec, refs) <= \
        scalarise(family.verification, spec, refs) * (1 + 1e-9)


def test_verification_rejects_the_optimum_of_a_wrong_model(problem, case, monkeypatch,
                                                           tmp_path, capsys):
    """The NLP of a lighter payload finds a time optimum the true plant cannot follow
    within its limits (the torque that accelerates 3 t does not accelerate the true
    payload as fast): with the back-off disabled the verification must refuse it, name
    the broken limits, and the command must write nothing and exit 1."""
    light = dataclasses.replace(problem, plant=dataclasses.replace(
        problem.plant, payload=dataclasses.replace(problem.plant.payload, mass_kg=3000.0)))
    wrong = MoveNLP(light, move_case_of(light), reference_scales(problem, case))
    monkeypatch.setattr(api, "move_nlp", lambda p, i=0: wrong)
    monkeypatch.setattr(api, "BACKOFF_ROUNDS", 1)
    res = optimize_move(problem, objective="time")
    assert res.success and not res.verified
    reasons = res.unverified_reasons()
    assert reasons and set(reasons) <= set(res.verification.violations)
    # The same move on the true plant, simulated here: the same verdict.
    again = evaluate_trajectory(problem, case, res.trajectory(case), "full")
    assert set(again.violations) == set(reasons)
    out = tmp_path / "out"
    code = main(["optimize", str(CASE_STUDY), "--objective", "time", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and "not verified" in err[-1] and not out.exists()


def move_case_of(p):
    from motionopt.optimize.window import move_case

    return move_case(p)


def test_a_failed_solve_retries_and_says_so(problem, monkeypatch):
    """The retry is said in the status, and the failed start's iterations and time count
    in the optimum's (as a black box's failed start counts in its evaluations)."""
    real = MoveNLP.solve
    iterations, walls = [], []

    def first_fails(self, spec, start, *, backoff=None):
        sol = real(self, spec, start, backoff=backoff)
        iterations.append(sol.iterations)
        walls.append(sol.solve_time_s)
        if len(iterations) == 1:
            return dataclasses.replace(sol, success=False, status="Restoration_Failed")
        return sol

    monkeypatch.setattr(MoveNLP, "solve", first_fails)
    res = optimize_move(problem, objective="jerk", max_time_s=6.0)
    assert res.verified and "after cold start" in res.status
    assert "Restoration_Failed" in res.status and "law guess" in res.status
    assert len(iterations) >= 2 and iterations[0] > 0
    assert res.evaluations == sum(iterations)
    assert f"Restoration_Failed, {iterations[0]} iterations" in res.status
    assert res.wall_time_s > sum(walls)


def test_an_interrupt_is_not_a_failed_solve(problem, monkeypatch):
    def interrupted(self, spec, start, *, backoff=None):
        raise KeyboardInterrupt

    monkeypatch.setattr(MoveNLP, "solve", interrupted)
    with pytest.raises(KeyboardInterrupt):
        optimize_move(problem, objective="jerk", max_time_s=6.0)


def test_a_solver_failure_reports_ipopt_and_the_binding_limit(problem, monkeypatch, tmp_path,
                                                              capsys):
    real = MoveNLP.solve

    def fails(self, spec, start, *, backoff=None):
        sol = real(self, spec, start, backoff=backoff)
        return dataclasses.replace(sol, success=False, status="Infeasible_Problem_Detected",
                                   binding=("torque_limit_ratio",))

    monkeypatch.setattr(MoveNLP, "solve", fails)
    with pytest.raises(SolverError, match=r"not solved by the collocation.*"
                                          r"IPOPT Infeasible_Problem_Detected.*"
                                          r"binding at the last iterate: torque_limit_ratio"):
        optimize_move(problem, objective="jerk", max_time_s=6.0)
    out = tmp_path / "out"
    code = main(["optimize", str(CASE_STUDY), "--objective", "jerk", "--max-time", "6",
                 "--json", "--out", str(out)])
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    assert code == 1 and doc["success"] is False and doc["verified"] is False
    assert "IPOPT" in doc["status"] and doc["move_duration_s"] is None
    assert len(captured.err.strip().splitlines()) == 1 and not out.exists()


def test_impossible_requests_are_refused_at_once(problem, case):
    # Below the shortest move searched, or beyond what the drive's speed limit allows.
    with pytest.raises(SolverError, match="infeasible.*min_duration_s = 2 s"):
        optimize_move(problem, objective="jerk", max_time_s=1.5)
    slow = dataclasses.replace(problem, optimize=dataclasses.replace(
        problem.optimize, max_velocity_m_s=0.5 * case.displacement_m
        / problem.optimize.max_duration_s))
    with pytest.raises(SolverError, match="infeasible: reference_velocity_m_s"):
        optimize_move(slow, objective="time")


@pytest.mark.parametrize("kwargs, field", [
    ({"max_evaluations": 5}, "max_evaluations"),
    ({"max_evaluations": 0, "method": "blackbox"}, "max_evaluations"),
    ({"weights": (math.nan, 1.0, 1.0)}, "weights"),
    ({"model": "reduced"}, "model"),
    ({"method": "newton"}, "method"),
])
def test_bad_options_raise_whatever_the_method(problem, kwargs, field):
    with pytest.raises(ParameterError, match=rf"^{field} = "):
        optimize_move(problem, objective="time", **kwargs)


@pytest.mark.parametrize("argv", [["--objective", "fast"], ["--model", "tiny"]])
def test_cli_bad_option_exits_2(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["optimize", str(CASE_STUDY), *argv])
    assert exc.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_cli_json_prints_only_the_object_and_writes_the_verified_optimum(tmp_path, capsys):
    code = main(["optimize", str(CASE_STUDY), "--objective", "jerk", "--max-time", "6.0",
                 "--json", "--out", str(tmp_path)])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and doc["verified"] and doc["method"] == "collocation"
    for key in ("success", "status", "move_duration_s", "jerk_energy_normalized",
                "damage_normalized", "damage_surrogate", "damage_miner", "profile", "nlp"):
        assert key in doc
    assert doc["profile"]["kind"] == "freeform" and len(doc["profile"]["jerk_m_s3"]) == 60
    kept = json.loads((tmp_path / "optimum.json").read_text())
    assert kept["move_duration_s"] == doc["move_duration_s"] <= 6.0


def test_cli_unusable_out_is_refused_before_the_run(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    code = main(["optimize", str(CASE_STUDY), "--out", str(blocker / "sub")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "is a file, not a folder" in err[0]


@pytest.mark.parametrize("objective, kw", [("time", {}), ("jerk", {"max_time_s": 5.0}),
                                           ("damage", {"max_time_s": 5.0})])
def test_second_machine_optimises_and_verifies_with_no_code_change(second_machine, objective,
                                                                   kw):
    res = optimize_move(second_machine, objective=objective, **kw)
    assert res.verified, res.status
    v = res.verification
    assert v.feasible and v.model == "full"
    if "max_time_s" in kw:
        assert v.move_duration_s <= kw["max_time_s"] * (1 + 1e-9)


def test_second_machine_optimises_on_a_mesh_refined_at_the_ends(second_machine):
    """Narrow NLP friction on a mesh refined where the move starts and stops: the same
    code builds, solves and verifies it (its status says so).

    0.1 x the default widths. At 0.03 x (this test's earlier choice) the cold start is
    chaotic: multiplying the NLP rest state's flux integrator by 1 +/- 1e-3 (2e-16
    absolute) or 1 + 1e-4 gave a failure after IPOPT's wall time in its restoration
    phase, or verified optima with JE 0.097-0.140 (measured 2026-12-24, on the plant
    before and after the gear friction's stick term); at 0.1 x the same perturbations
    gave JE 0.1283-0.1284 in one round each."""
    s0 = nlp_smoothing(second_machine)
    problem = dataclasses.replace(second_machine, optimize=dataclasses.replace(
        second_machine.optimize, end_refinement_pieces=3, end_refinement_split=8,
        nlp_friction_speed_rad_s=0.1 * s0.speed_rad_s,
        nlp_friction_velocity_m_s=0.1 * s0.velocity_m_s))
    res = optimize_move(problem, objective="jerk", max_time_s=5.0)
    assert res.verified, res.status
    assert res.verification.feasible and res.verification.move_duration_s <= 5.0 * (1 + 1e-9)
    assert "(the first and last 3 split in 8)" in res.status
    # Started from the uniform mesh's optimum (another NLP: its vectors do not fit this
    # one's): a cold start from its reference, without its model errors as back-offs.
    coarse = optimize_move(second_machine, objective="jerk", max_time_s=5.0)
    fine_nlp = api.move_nlp(problem)
    assert not fine_nlp.owns(coarse.solution) and api.move_nlp(second_machine).owns(
        coarse.solution)
    spec = objective_spec("damage", max_time_s=5.0,
                          max_jerk_energy=coarse.verification.jerk_energy_normalized)
    assert api.bound_backoff(spec, coarse)  # its own NLP's JE error, measured
    assert api.bound_backoff(spec, coarse, fine_nlp) == {}
    warm = optimize_move(problem, objective="jerk", max_time_s=5.0, start=coarse)
    assert warm.verified and "given start" in warm.status, warm.status


def test_an_optimum_inside_its_time_bound_is_tried_again_stretched_to_the_bound(second_machine):
    """Min JE under T <= 5 s handed an optimum that ends at 4.2 s (the one under
    T <= 4.2 s): the retry solves from it stretched to the bound and returns the longer,
    smoother move, verified; an optimum at its bound is returned as it is."""
    short = optimize_move(second_machine, objective="jerk", max_time_s=4.2)
    assert short.verified and short.verification.move_duration_s <= 4.2 * (1 + 1e-9)
    nlp = api.move_nlp(second_machine)
    loop = api._Loop(sol=short.solution, ev=short.verification, backoff={}, rounds=1,
                     iterations=short.evaluations)
    spec = objective_spec("jerk", max_time_s=5.0)
    res, label = api._stretched_retry(second_machine, nlp.case, nlp, spec, loop, "start", {})
    assert "stretched to the bound" in label and "no better" not in label
    assert res.ev.move_duration_s >= api.STRETCH_RETRY_FRACTION * 5.0
    assert res.ev.move_duration_s <= 5.0 * (1 + 1e-9)
    assert api._verified(spec, res.ev)
    assert res.ev.jerk_energy_normalized < short.verification.jerk_energy_normalized
    assert res.iterations > loop.iterations
    # At its bound (T <= 4.2 s for the same optimum): nothing to retry.
    same, text = api._stretched_retry(second_machine, nlp.case, nlp,
                                      objective_spec("jerk", max_time_s=4.2), loop, "start", {})
    assert same is loop and text == "start"


def test_second_machine_cli(capsys):
    code = main(["optimize", str(SECOND_MACHINE), "--objective", "weighted", "--json"])
    assert code == 0 and json.loads(capsys.readouterr().out)["verified"]


def test_the_nlp_states_each_limit_as_the_verification_measures_it(second_machine):
    """The back-off subtracts the NLP's value of a limit from the full model's: both must
    be the same quantity in the same units. Where the NLP's model is the plant's (the
    path limits of a gentle move: currents, voltage, torques, speed, wire tension) they
    agree; a wrong scale or sign would show as an error of the order of the value."""
    from motionopt.optimize.evaluate import limit_values

    res = optimize_move(second_machine, objective="jerk", max_time_s=5.0)
    assert res.verified and res.solution is not None
    nlp, full = res.solution.limit_values, limit_values(second_machine, res.verification)
    for name in ("current_A", "voltage_limit_ratio", "torque_limit_ratio",
                 "motor_speed_rad_s", "torque_gearbox_input_Nm", "wire_tension_N"):
        assert abs(full[name] - nlp[name]) <= 0.02 * max(1.0, abs(full[name])), name
    assert set(nlp) <= set(full)


def test_back_off_by_the_model_error_verifies_in_the_next_round():
    """A plant whose value of each limit is the NLP's plus a fixed error (the model's
    error at the limit): after one round the NLP, at its backed-off bounds, gives values
    the plant keeps within every limit, whether the limit was exceeded, active only in
    the NLP, or not yet reached; limits without an NLP value back off by their excess."""
    error = {"residual_velocity_m_s": 0.69, "residual_vibration_energy_J": 0.3,
             "torque_limit_ratio": 0.02, "motor_speed_rad_s": -0.05}
    nlp = {"residual_velocity_m_s": 1.0, "residual_vibration_energy_J": 0.5,
           "torque_limit_ratio": 1.0, "motor_speed_rad_s": 1.0}
    full = {k: nlp[k] + error[k] for k in nlp}
    excess = {k: v - 1.0 for k, v in full.items() if v > 1.0}
    excess["max_velocity_m_s"] = 0.004  # a reference limit: no NLP value
    repeats: dict[str, int] = {}
    b = api.next_backoff({}, excess, nlp, full, repeats)
    assert set(excess) <= set(b) and "motor_speed_rad_s" not in b
    # Round 2: each NLP value at most its bound; the plant's is then within the limit
    # by the margin, also for the vibration energy that round 1 did not exceed.
    for name, e in error.items():
        if name in b:
            assert (1.0 - b[name]) + e <= 1.0 - api.BACKOFF_MARGIN + 1e-12, name
    assert b["residual_vibration_energy_J"] == pytest.approx(0.3 + api.BACKOFF_MARGIN)
    assert b["max_velocity_m_s"] == pytest.approx(0.004 + api.BACKOFF_MARGIN)
    # Exceeded again (the error grew): twice the margin, never less than before.
    full2 = {k: (1.0 - b.get(k, 0.0)) + error[k] + 0.05 for k in nlp}
    nlp2 = {k: 1.0 - b.get(k, 0.0) for k in nlp}
    excess2 = {k: v - 1.0 for k, v in full2.items() if v > 1.0}
    b2 = api.next_backoff(b, excess2, nlp2, full2, repeats)
    assert b2["residual_velocity_m_s"] == pytest.approx(0.69 + 0.05 + 2 * api.BACKOFF_MARGIN)
    assert all(b2[k] >= b[k] for k in b)
    # An error the NLP cannot absorb is capped.
    b3 = api.next_backoff({}, {"current_A": 2.0}, {"current_A": 1.0}, {"current_A": 3.0}, {})
    assert b3["current_A"] == api.BACKOFF_CAP


def test_no_verified_time_optimum_beats_the_rigid_bound(problem, time_optimum):
    from motionopt.optimize.bound import shortest_rigid_move

    bound = shortest_rigid_move(problem)
    assert time_optimum.verified
    assert bound.move_duration_s < time_optimum.verification.move_duration_s


def test_a_warm_start_carries_its_measured_bound_errors(time_optimum):
    """A verified neighbour whose exact D and JE lay above the NLP's by a ratio: the
    first solve's bounds are tightened so that the same ratio lands on the bound less
    the margin; a neighbour whose NLP value was the larger, or an unverified one, or a
    bound the spec does not have, gives nothing."""
    ver = time_optimum.verification
    start = dataclasses.replace(time_optimum, nlp_damage=0.8 * ver.damage_miner,
                                nlp_jerk_energy=1.2 * ver.jerk_energy_normalized)
    spec = objective_spec("jerk", max_time_s=5.0, max_damage=1.0, max_jerk_energy=2.0)
    b = api.bound_backoff(spec, start)
    assert set(b) == {"max_damage"}
    # The NLP at its backed-off bound, scaled by the neighbour's ratio 1 / 0.8.
    assert (1.0 - b["max_damage"]) / 0.8 == pytest.approx(1.0 - api.BACKOFF_MARGIN / 0.8)
    assert api.bound_backoff(objective_spec("jerk", max_time_s=5.0), start) == {}
    assert api.bound_backoff(spec, dataclasses.replace(start, verified=False)) == {}
    assert api.bound_backoff(spec, start.params) == {}


def test_a_bound_backed_off_by_the_neighbour_is_not_called_the_verifications(problem,
                                                                             time_optimum):
    """The status says where a back-off came from: a first solve's bound tightened by
    the warm start's measured error is not "verification moved the limits"."""
    ver = time_optimum.verification
    start = dataclasses.replace(time_optimum, nlp_damage=0.8 * ver.damage_miner)
    spec = objective_spec("jerk", max_time_s=1.2 * ver.move_duration_s,
                          max_damage=ver.damage_miner)
    initial = api.bound_backoff(spec, start)
    assert set(initial) == {"max_damage"}
    res = api.optimize_move(problem, objective="jerk", max_time_s=spec.max_time_s,
                            max_damage=spec.max_damage, start=start)
    assert res.verified
    told = "neighbouring optimum's measured model error " + api._describe(initial)
    assert told in res.status
    if res.rounds == 1:
        assert res.backoff == initial and "verification moved" not in res.status


def test_the_back_off_clause_names_its_source():
    nb = {"max_damage": 0.21}
    later = {"max_damage": 0.25, "current_A": 0.012}
    one = api.backoff_text(1, nb, nb, True)
    assert "neighbouring optimum's measured model error (max_damage 21.0 %)" in one
    assert "verification" not in one
    two = api.backoff_text(2, later, nb, True)
    assert two.startswith("; verification moved the limits (current_A 1.2 %, max_damage 25.0 %)")
    assert two.endswith("neighbouring optimum's measured model error (max_damage 21.0 %)")
    assert api.backoff_text(2, later, {}, True) == \
        "; verification moved the limits (current_A 1.2 %, max_damage 25.0 %)"
    assert api.backoff_text(1, {}, {}, True) == "; verified without back-off"
    assert api.backoff_text(1, {}, {}, False) == ""


def test_the_black_box_retries_from_the_time_bound_when_its_start_finds_nothing(
        problem, case, monkeypatch):
    """The family search starts above the reference duration; under a tighter time bound
    a search that finds no feasible design is run again from a start at the bound, and
    its cost (simulations, wall time) includes the failed attempt's. Unbounded, or when
    the first search succeeds, there is one search."""
    from motionopt.optimize import blackbox

    real, calls = blackbox.blackbox_optimize, []

    def first_fails(problem, case, spec, refs, start, **kw):
        calls.append(start.duration_s)
        if len(calls) == 1:
            err = SolverError("infeasible: no evaluated design meets every limit")
            err.evaluations = 7
            raise err
        return real(problem, case, spec, refs, start, **kw)

    monkeypatch.setattr(blackbox, "blackbox_optimize", first_fails)
    bound = 1.1 * case.reference_duration_s
    res = optimize_move(problem, objective="jerk", max_time_s=bound, method="blackbox",
                        model="reduced", max_evaluations=12)
    assert calls[0] > bound and calls[1] == pytest.approx(bound)
    assert res.success and res.evaluations > 7 and "start at the time bound" in res.status
    calls.clear()
    with pytest.raises(SolverError):  # unbounded: nothing to retry from
        optimize_move(problem, objective="jerk", method="blackbox", model="reduced",
                      max_evaluations=12)
    assert len(calls) == 1
