"""The front: epsilon-constraint points, the laws beside it, files written."""

from __future__ import annotations

import csv

import pytest

from motionopt.errors import ParameterError
from motionopt.optimize.pareto import CSV_COLUMNS, law_dominance, pareto_front, write_pareto_results


def test_small_front_is_ordered_and_verified(problem, tmp_path):
    paths = write_pareto_results(problem, tmp_path, points=3, model="full",
                                 max_evaluations=40)
    names = {p.name for p in paths}
    assert "pareto.csv" in names and sum(n.endswith(".png") for n in names) == 3
    with (tmp_path / "pareto.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == CSV_COLUMNS
    front = [r for r in rows if r["kind"] in ("front", "knee")]
    laws = [r for r in rows if r["kind"] == "law"]
    assert len(laws) == 4 and len(front) >= 2
    times = [float(r["cycle_time_s"]) for r in front]
    assert times == sorted(times)
    # A longer time budget buys less jerk energy + damage (exact metrics, full model).
    first, last = front[0], front[-1]
    assert float(last["jerk_energy_normalized"]) < float(first["jerk_energy_normalized"])
    assert float(last["damage_miner"]) < float(first["damage_miner"])
    assert all(r["feasible"] == "True" for r in front)


@pytest.fixture(scope="module")
def small_front(problem):
    return pareto_front(problem, points=2, model="full", max_evaluations=30)


def test_dominance_is_decided_on_all_three_objectives(small_front):
    front = small_front
    for table, laws in ((front.dominance, front.laws_feasible),
                        (front.dominance_paper, front.laws)):
        for name, d in table.items():
            ev = laws[name]
            p = front.points[d["point"]].verification
            dominated = (p.cycle_time_s <= ev.cycle_time_s
                         and p.jerk_energy_normalized <= ev.jerk_energy_normalized
                         and p.damage_miner <= ev.damage_miner)
            assert d["dominated"] == dominated
    assert law_dominance((), front.laws["modified_trapezoidal"])["dominated"] is False


def test_front_is_non_dominated_and_verified(small_front):
    from motionopt.dominance import dominates

    objs = [(p.verification.cycle_time_s, p.verification.jerk_energy_normalized,
             p.verification.damage_miner) for p in small_front.points]
    assert all(p.verified for p in small_front.points)
    assert not any(dominates(a, b) for a in objs for b in objs)


def test_laws_at_their_shortest_feasible_duration(problem, case, small_front):
    # Feasible there, and (on the 1 % scan refined to 0.1 %) not much shorter.
    from motionopt.optimize.evaluate import evaluate_design
    from motionopt.optimize.family import law_parameters

    ref = problem.reference
    for name, ev in small_front.laws_feasible.items():
        assert ev.feasible and ev.cycle_time_s >= case.reference_duration_s
        shorter = ev.cycle_time_s - 2e-3 * case.reference_duration_s
        if shorter > case.reference_duration_s:
            below = evaluate_design(problem, case, law_parameters(
                name, shorter, ref.blend_fraction, ref.cruise_fraction), "full")
            assert not below.feasible, name
    assert set(small_front.ruckig) == set(small_front.laws)
    for name, ev in small_front.ruckig.items():
        assert ev.success and ev.cycle_time_s <= case.reference_duration_s * (1 + 1e-9), name


def test_too_few_points_is_an_error(problem):
    with pytest.raises(ParameterError):
        pareto_front(problem, points=1)


def test_headline_the_front_dominates_every_law_under_the_same_limits(small_front):
    # Each law at its shortest feasible duration (full model, exact metrics) is beaten by
    # a verified front point: no longer, no more jerk energy, no more damage, and better
    # by at least 1 % in jerk energy or damage (not a tie with the law itself).
    assert set(small_front.dominance) == set(small_front.laws)
    for name, d in small_front.dominance.items():
        assert d["dominated"], (name, d)
        assert min(d["relative_jerk_energy"], d["relative_damage_miner"]) <= -0.01, (name, d)
    # At the paper's duration the laws break the residual-vibration limits, which no
    # front point may: there they are shorter than every feasible design.
    for name, ev in small_front.laws.items():
        assert not ev.feasible, name


def test_unverified_optima_left_out_are_said(problem):
    # On the reduced model the shortest move breaks the full model's residual velocity.
    front = pareto_front(problem, points=2, model="reduced", max_evaluations=30)
    assert all(p.verified for p in front.points)
    assert "unverified optima left out" in front.status
    assert "the shortest move: residual_velocity_m_s" in front.status
