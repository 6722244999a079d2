"""The collocation transcription against the cvodes simulation of the same plant."""

from __future__ import annotations

import numpy as np
import pytest

from motionopt.optimize.collocation import MoveCollocation, reference_at
from motionopt.optimize.family import FamilyParams, FamilyTrajectory
from motionopt.optimize.window import MoveWindow
from motionopt.plant.simulate import simulate


@pytest.fixture(scope="module")
def design():
    # No cruise: with a cruise segment the pinned solve does not converge yet (see report).
    return FamilyParams(6.5, 0.2, 0.2, 1.0, 0.0)


@pytest.fixture(scope="module")
def nlp(problem, case, design):
    return MoveCollocation(problem, case, "reduced", design)


def test_piece_aligned_reference_equals_the_family(nlp, case, design):
    times, _ = nlp.point_times(design.as_array())
    refs = nlp.references(design.as_array())
    kin = FamilyTrajectory(case.displacement_m, design, x0=case.start_position_m).sample(times)
    np.testing.assert_allclose([r[0] for r in refs], kin.position, atol=1e-10)
    np.testing.assert_allclose([r[1] for r in refs], kin.velocity, atol=1e-10)
    np.testing.assert_allclose([r[2] for r in refs], kin.acceleration, atol=1e-10)
    jerk = np.concatenate(nlp.reference_jerk(design.as_array()))
    np.testing.assert_allclose(jerk, kin.jerk, rtol=1e-9, atol=1e-9)
    assert np.max(np.abs(jerk)) > 1.0  # the moving pieces, not only the rests
    assert nlp.point_times(design.as_array())[0][nlp.move_end_index()] == pytest.approx(6.5)
    assert reference_at(nlp.segments[-1], 0.5, design.as_array(), 6.0, 12.0)[0] == 18.0


def test_collocated_plant_matches_the_simulation(problem, case, nlp, design):
    sol = nlp.solve_fixed(design)
    assert sol.success
    sim = simulate(problem, MoveWindow(FamilyTrajectory(case.displacement_m, design,
                                                        x0=case.start_position_m), case),
                   model="reduced")
    tq = np.interp(sol.t, sim.t, sim.signals["torque_gearbox_input_Nm"])
    v = np.interp(sol.t, sim.t, sim.signals["velocity_m_s"])
    iv = nlp.model.state_index("v")
    # Radau on a grid set by the mechanics: the slow response agrees, the 38 Hz
    # torsional ripple of the coupling is damped (L-stability), a few N m.
    assert np.max(np.abs(sol.states[iv] - v)) < 0.01 * np.max(np.abs(v))
    assert np.max(np.abs(sol.torque_Nm - tq)) < 0.03 * (tq.max() - tq.min())
