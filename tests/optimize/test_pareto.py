"""The front: warm-started epsilon sweeps, the laws beside it, the files written.

Oracles: the full-model verification of every kept point, Pareto dominance recomputed
here, the laws' feasibility re-simulated just below their shortest feasible duration,
and the files read back against the result object.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from motionopt.dominance import dominates
from motionopt.errors import ParameterError
from motionopt.optimize.evaluate import evaluate_design
from motionopt.optimize.family import law_parameters
from motionopt.optimize.pareto import (
    CSV_COLUMNS,
    MIN_POINTS,
    front_rows,
    law_dominance,
    pareto_front,
    write_pareto_results,
)


@pytest.fixture(scope="module")
def small_front(problem):
    # The smallest front: the shortest move, one time budget (min JE and min D), one
    # damage budget at the paper's duration; the law-targeted points and the family's
    # optimum are the benchmark's (they add a minute), and the laws' scans take 5 % steps
    # (then bisection) instead of 1 %.
    return pareto_front(problem, points=MIN_POINTS, aim_at_laws=False, family=False,
                        scan_step=0.05)


def _objs(p):
    v = p.verification
    return (v.move_duration_s, v.jerk_energy_normalized, v.damage_miner)


def test_front_is_verified_non_dominated_and_ordered(small_front, problem, case):
    pts = small_front.points
    assert small_front.success and len(pts) >= 2
    assert all(p.verified and p.verification.feasible for p in pts)
    assert not any(dominates(_objs(a), _objs(b)) for a in pts for b in pts)
    # By duration (to the millisecond), at one time budget by JE.
    keys = [(round(p.verification.move_duration_s, 3), p.verification.jerk_energy_normalized)
            for p in pts]
    assert keys == sorted(keys)
    # The shortest point is the time optimum; the paper's duration carries the sweep
    # over damage, so more than one point sits at it.
    assert pts[0].spec_text == "min time"
    at_paper = [p for p in pts if np.isclose(p.verification.move_duration_s,
                                             case.reference_duration_s, rtol=1e-4)]
    assert len(at_paper) >= 2


def test_laws_at_their_shortest_feasible_duration(problem, case, small_front):
    ref = problem.reference
    for name, ev in small_front.laws_feasible.items():
        assert ev.feasible and ev.move_duration_s >= case.reference_duration_s
        shorter = ev.move_duration_s - 2e-3 * case.reference_duration_s
        if shorter > case.reference_duration_s:
            below = evaluate_design(problem, case, law_parameters(
                name, shorter, ref.blend_fraction, ref.cruise_fraction), "full")
            assert not below.feasible, name
    # A law feasible at the paper's duration is its own shortest feasible move there.
    for name, ev in small_front.laws.items():
        if ev.feasible:
            assert small_front.laws_feasible[name].move_duration_s == pytest.approx(
                case.reference_duration_s, rel=1e-9)
    assert set(small_front.ruckig) == set(small_front.laws)


def test_dominance_is_decided_on_all_three_objectives(small_front):
    for table, laws in ((small_front.dominance, small_front.laws_feasible),
                        (small_front.dominance_paper, small_front.laws)):
        for name, d in table.items():
            p = small_front.points[d["point"]]
            assert d["dominated"] == all(a <= b for a, b in zip(
                _objs(p), (laws[name].move_duration_s, laws[name].jerk_energy_normalized,
                           laws[name].damage_miner), strict=True))
    assert law_dominance((), small_front.laws["modified_trapezoidal"])["dominated"] is False


def test_paper_duration_comparison_is_what_the_points_say(small_front, case):
    pd = small_front.paper_duration
    within = [p for p in small_front.points
              if p.verification.move_duration_s <= case.reference_duration_s * (1 + 1e-9)]
    best_je = min(p.verification.jerk_energy_normalized for p in within)
    best_d = min(p.verification.damage_miner for p in within)
    assert pd["best_jerk_energy"]["jerk_energy_normalized"] <= best_je
    assert pd["best_damage"]["damage_miner"] <= best_d
    je_law = min(ev.jerk_energy_normalized for ev in small_front.laws.values())
    d_law = min(ev.damage_miner for ev in small_front.laws.values())
    both = any(p.verification.jerk_energy_normalized <= je_law
               and p.verification.damage_miner <= d_law for p in within)
    assert pd["one_move_beats_the_best_law_on_both"] == both or not both


def test_files_say_what_the_front_holds(problem, case, small_front, tmp_path):
    paths, rows = write_pareto_results(problem, tmp_path, small_front)
    assert {p.name for p in paths} == {"pareto.csv", "pareto.json", "pareto_points.json",
                                       "README.md"}
    with (tmp_path / "pareto.csv").open() as fh:
        table = list(csv.DictReader(fh))
    assert tuple(table[0]) == CSV_COLUMNS
    front = [r for r in table if r["kind"] in ("front", "knee")]
    assert len(front) == len(small_front.points)
    assert [float(r["move_duration_s"]) for r in front] == \
        [p.verification.move_duration_s for p in small_front.points]
    assert sum(r["kind"] == "law" for r in table) == 4
    doc = json.loads((tmp_path / "pareto_points.json").read_text())
    points = doc["points"]
    assert len(points) == len(rows)
    # The explorer reads the records as they are (its own parser, its own kinds).
    from motionopt.explorer import points_from_json

    shown, _ = points_from_json(doc, "pareto_points.json")
    assert [p.label for p in shown] == [r.label for r in rows]
    assert [p.knee for p in shown] == [r.kind == "knee" for r in rows]
    assert all(p.kind == "front" for p in shown if p.knee)
    for rec, row in zip(points, rows, strict=True):
        assert rec["table_kind"] == row.kind
        if row.kind in ("front", "knee"):
            # The exact reference rebuilds from the record: the same move.
            from motionopt.optimize.freeform import FreeformParams, FreeformTrajectory

            prof = rec["profile"]
            traj = FreeformTrajectory(case.displacement_m, FreeformParams(
                prof["duration_s"], tuple(prof["jerk_m_s3"])), x0=case.start_position_m)
            assert traj.peaks() == row.trajectory.peaks()
        ref = rec["reference"]
        assert len(ref["t_s"]) == len(ref["jerk_m_s3"]) >= 2
        assert ref["t_s"][-1] == pytest.approx(row.evaluation.move_duration_s, rel=1e-4)
        assert ("torque" in rec) == rec["verified"]
        if rec["verified"]:
            assert max(abs(t) for t in rec["torque"]["torque_Nm"]) <= \
                problem.optimize.max_gearbox_torque_Nm
    readme = (tmp_path / "README.md").read_text()
    assert f"{small_front.points[0].verification.move_duration_s:.3f}" in readme
    assert "At the paper's duration" in readme
    summary = json.loads((tmp_path / "pareto.json").read_text())
    assert summary["paper_duration"]["points"] == small_front.paper_duration["points"]


def test_rows_carry_the_references_they_describe(problem, case, small_front):
    for r in front_rows(problem, small_front):
        pk = r.trajectory.peaks() if hasattr(r.trajectory, "peaks") else None
        if pk is not None:
            assert pk.velocity_m_s == pytest.approx(r.evaluation.v_max_m_s, rel=1e-9)
        assert r.trajectory.duration_s == pytest.approx(r.evaluation.move_duration_s)


def test_too_few_points_is_an_error(problem):
    with pytest.raises(ParameterError, match="points"):
        pareto_front(problem, points=MIN_POINTS - 1)
