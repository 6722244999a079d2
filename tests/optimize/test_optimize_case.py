"""The optimiser on the case study's hoisting move (small budgets; real sizes in benchmarks)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from motionopt.cli import main
from motionopt.errors import ParameterError, SolverError
from motionopt.optimize.api import optimize_move
from motionopt.optimize.evaluate import evaluate_design
from motionopt.optimize.family import FamilyParams, family_peaks

CASE_STUDY = Path(__file__).resolve().parents[2] / "problems" / "vpr_gripper_arm.toml"


def _random_feasible(problem, case, n, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    k = problem.plant.load_per_motor_rad
    while len(out) < n:
        r = rng.uniform(0.02, 0.25)
        p = FamilyParams(case.reference_duration_s * rng.uniform(0.85, 1.6), r,
                         rng.uniform(0.02, 0.5 - r), rng.uniform(), rng.uniform(0.0, 0.4))
        if family_peaks(case.displacement_m, p).velocity_m_s / k > \
                problem.optimize.max_motor_speed_rad_s:
            continue
        ev = evaluate_design(problem, case, p, "reduced")
        if ev.success and not {"current_A", "voltage_limit_ratio", "torque_limit_ratio"} & set(
            ev.violations
        ):
            out.append(ev)
    return out


def test_surrogate_ranks_random_profiles_like_exact_damage(problem, case):
    from scipy.stats import spearmanr

    evs = _random_feasible(problem, case, 25)
    exact = np.array([e.damage_miner for e in evs])
    sur = np.array([e.damage_surrogate for e in evs])
    assert spearmanr(exact, sur)[0] >= 0.95
    assert np.all(np.abs(sur / exact - 1.0) < 0.10)


def test_time_optimum_is_verified_by_full_simulation(problem, case):
    res = optimize_move(problem, objective="time", model="full", max_evaluations=60)
    v = res.verification
    assert res.success and res.verified and v.model == "full" and v.feasible
    # The optimum meets the end-of-move limits, which the 1.3 T start does not.
    start = evaluate_design(problem, case, FamilyParams(1.3 * case.reference_duration_s,
                                                        0.15, 0.15, 1.0, 0.0))
    assert not start.feasible
    assert abs(v.damage_surrogate - v.damage_miner) <= 0.10 * v.damage_miner
    assert v.peak_motor_speed_rad_s <= problem.optimize.max_motor_speed_rad_s
    # Faster than any point violating nothing is not testable here; it must be shorter
    # than the slow start.
    assert res.params.duration_s < 1.3 * case.reference_duration_s


def test_same_inputs_same_result(problem):
    a = optimize_move(problem, objective="time", model="reduced", max_evaluations=15)
    b = optimize_move(problem, objective="time", model="reduced", max_evaluations=15)
    assert a.params == b.params
    assert a.verification.damage_miner == b.verification.damage_miner


def test_infeasible_request_names_the_limits(problem):
    with pytest.raises(SolverError, match="infeasible.*violates"):
        optimize_move(problem, objective="jerk", max_time_s=2.5, model="reduced",
                      max_evaluations=10)


def test_infeasible_bound_is_named(problem):
    with pytest.raises(SolverError, match="infeasible.*violates:.*max_damage"):
        optimize_move(problem, objective="time", max_damage=1e-9, model="reduced",
                      max_evaluations=10)
    # Below the shortest move searched: said at once, without a search.
    with pytest.raises(SolverError, match="infeasible.*min_duration_s = 2 s"):
        optimize_move(problem, objective="jerk", max_time_s=1.5, model="reduced")


@pytest.mark.parametrize("kwargs, field", [
    ({"max_evaluations": 5}, "max_evaluations"),
    ({"max_evaluations": 0, "method": "collocation"}, "max_evaluations"),
    ({"weights": (math.nan, 1.0, 1.0)}, "weights"),
])
def test_bad_options_raise_whatever_the_method(problem, kwargs, field):
    with pytest.raises(ParameterError, match=rf"^{field} = "):
        optimize_move(problem, objective="time", model="reduced", **kwargs)


@pytest.mark.parametrize("argv", [["--objective", "fast"], ["--model", "tiny"]])
def test_cli_bad_option_exits_2(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["optimize", str(CASE_STUDY), *argv])
    assert exc.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_cli_infeasible_request_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["optimize", str(CASE_STUDY), "--objective", "jerk", "--max-time", "2.5",
                 "--model", "reduced", "--max-evaluations", "10", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "infeasible" in err[0]
    assert not out.exists()


def test_cli_json_prints_only_the_object(tmp_path, capsys):
    import json

    code = main(["optimize", str(CASE_STUDY), "--model", "reduced", "--max-evaluations", "15",
                 "--json", "--out", str(tmp_path)])
    doc = json.loads(capsys.readouterr().out)
    for key in ("success", "status", "cycle_time_s", "jerk_energy_normalized",
                "damage_normalized", "damage_surrogate", "verified", "damage_miner"):
        assert key in doc
    assert code == (0 if doc["verified"] else 1)
    if doc["verified"]:
        assert json.loads((tmp_path / "optimum.json").read_text())["cycle_time_s"] == \
            doc["cycle_time_s"]
    else:  # an unverified optimum is no result to keep
        assert not (tmp_path / "optimum.json").exists()


def test_cli_unverified_optimum_says_why_and_writes_nothing(tmp_path, capsys):
    # The reduced model's black-box optimum breaks the full model's residual velocity.
    code = main(["optimize", str(CASE_STUDY), "--model", "reduced", "--out",
                 str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and "not verified" in err[0]
    assert "residual_velocity_m_s" in err[0]
    assert not (tmp_path / "out").exists()


def test_cli_json_reports_an_infeasible_request(capsys):
    import json

    code = main(["optimize", str(CASE_STUDY), "--objective", "jerk", "--max-time", "2.5",
                 "--model", "reduced", "--max-evaluations", "10", "--json"])
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    assert code == 2 and doc["success"] is False and doc["verified"] is False
    assert "infeasible" in doc["status"] and doc["cycle_time_s"] is None
    assert len(captured.err.strip().splitlines()) == 1


def test_cli_unusable_out_is_refused_before_the_run(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    code = main(["optimize", str(CASE_STUDY), "--out", str(blocker / "sub")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "is a file, not a folder" in err[0]
