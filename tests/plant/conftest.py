"""Shared fixtures of the plant tests: the case study, a second machine, variants of them.

The second machine (``tests/machines/small_hoist.toml``: one 2.2 kW motor, a 30:1
gear, a single fall, 250 kg) is nothing like the case study; tests of physics that
must hold for any machine run on both (the ``machine`` fixture), so that nothing is
tuned to the case study's numbers.
"""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

from motionopt.plant.model import PlantModel
from motionopt.plant.schedule import brake_release_windows, brake_sequence, move_windows_of
from motionopt.plant.simulate import integrate_model
from motionopt.problem import Problem, problem_from_dict, read_problem_data
from motionopt.profiles.duty import DutyCycle, Dwell, Move

ROOT = Path(__file__).resolve().parents[2]
PROBLEM_FILE = ROOT / "problems" / "vpr_gripper_arm.toml"
HOIST_FILE = ROOT / "tests" / "machines" / "small_hoist.toml"
MACHINE_FILES = {"vpr_gripper_arm": PROBLEM_FILE, "small_hoist": HOIST_FILE}


@pytest.fixture(scope="session")
def problem_data() -> dict:
    """The case-study problem as nested dicts (copy before modifying)."""
    return read_problem_data(PROBLEM_FILE)


@pytest.fixture(scope="session")
def problem(problem_data) -> Problem:
    """The case-study problem."""
    return problem_from_dict(problem_data, str(PROBLEM_FILE))


def modified_problem(data: dict, changes: dict[str, object]) -> Problem:
    """The problem with dotted-path fields replaced, e.g. ``{"plant.drum.radius_m": 0.5}``
    (a value of ``None`` removes the key)."""
    d = copy.deepcopy(data)
    for path, value in changes.items():
        *head, last = path.split(".")
        node = d
        for key in head:
            node = node[key]
        if value is None:
            node.pop(last, None)
        else:
            node[last] = value
    return problem_from_dict(d, "<modified>")


@pytest.fixture(scope="session")
def make_problem(problem_data):
    """A factory: ``make_problem({"plant.payload.mass_kg": 3000.0})`` -> Problem."""
    return lambda changes: modified_problem(problem_data, changes)


@pytest.fixture(scope="session")
def hoist_data() -> dict:
    """The second machine as nested dicts."""
    return read_problem_data(HOIST_FILE)


@pytest.fixture(scope="session")
def hoist(hoist_data) -> Problem:
    """The second machine, the small site-crane hoist."""
    return problem_from_dict(hoist_data, str(HOIST_FILE))


@pytest.fixture(scope="session")
def make_hoist(hoist_data):
    """A factory of variants of the second machine."""
    return lambda changes: modified_problem(hoist_data, changes)


@pytest.fixture(scope="session", params=sorted(MACHINE_FILES))
def machine(request):
    """Each machine in turn: ``(problem, factory of variants)``."""
    data = read_problem_data(MACHINE_FILES[request.param])
    return (problem_from_dict(data, str(MACHINE_FILES[request.param])),
            lambda changes: modified_problem(data, changes))


def integrate_one_move(problem: Problem, law: str, pm: PlantModel, dwell_after_s: float):
    """The problem's first move by ``law`` between a 0.5 s dwell and one of
    ``dwell_after_s``, on ``pm``, from rest with the brake sequence of the problem:
    ``(cycle, raw integration)``, asserted successful."""
    move = problem.duty_cycle.moves[0]
    cycle = DutyCycle(problem.duty_cycle.start_position_m,
                      [Dwell(0.5), Move(law, move.displacement_m, move.duration_s),
                       Dwell(dwell_after_s)])
    releases = brake_release_windows(move_windows_of(cycle), problem.plant.brake)
    sequence = brake_sequence(releases, problem.plant.brake)
    x0 = pm.initial_state(problem.duty_cycle.start_position_m,
                          float(sequence.drive.value([0.0])[0]))
    raw = integrate_model(pm, cycle, x0, releases, problem.metrics.sample_time_s,
                          sequence=sequence)
    assert raw.success, raw.status
    return cycle, raw
