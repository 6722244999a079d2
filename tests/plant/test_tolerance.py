"""Per-state tolerances and the compiled right-hand side: same physics, fewer costs.

The oracle is an independent tight run (rtol 1e-10, one tiny absolute tolerance for
every state, interpreted CasADi graph), not our default output.
"""

from __future__ import annotations

import numpy as np
import pytest

from motionopt.errors import ParameterError
from motionopt.plant import simulate as sim
from motionopt.plant.model import build_model
from motionopt.plant.tolerance import absolute_tolerances, error_scales, state_scales
from motionopt.profiles.duty import DutyCycle, Dwell, Move


@pytest.fixture(scope="module")
def short_cycle():
    return DutyCycle(12.0, [Dwell(0.5), Move("constant_acceleration", 3.0, 2.5), Dwell(1.0)])


@pytest.mark.parametrize("kind", ["full", "reduced"])
def test_scales_are_the_physical_sizes(problem, kind):
    pm = build_model(problem.plant, kind)
    s = dict(zip(pm.state_names, state_scales(pm), strict=True))
    assert all(v > 0 and np.isfinite(v) for v in s.values())
    # Rated motor speed 2 pi f (1 - s_rated) / p; twist at rated torque.
    m = problem.plant.motor
    assert s["omega_m"] == pytest.approx(2 * np.pi * 50.0 * (1 - m.rated_slip) / 2, rel=1e-12)
    assert s["twist"] == pytest.approx(problem.plant.rated_torque_Nm / 60000.0)
    assert s["brake_spring"] == problem.plant.rated_torque_Nm
    if kind == "full":
        assert s["i_a_1"] == problem.plant.drive.current_limit_A
        assert s["psihat_b_1"] == problem.plant.control.rated_flux_Wb


def test_error_scales_bound_what_drives_a_spring(machine):
    """A speed's error scale: at most what moves the spring it drives through the spring's
    own scale within a period of its mode (computed here from the parameters)."""
    problem, _ = machine
    pm = build_model(problem.plant, "full")
    size = dict(zip(pm.state_names, state_scales(pm), strict=True))
    err = dict(zip(pm.state_names, error_scales(pm), strict=True))
    pl = problem.plant
    j_motor = pl.motor_count * pl.motor.rotor_inertia_kgm2 + pl.gearbox.brake_disc_inertia_kgm2
    j_gear = pl.gearbox.input_inertia_kgm2 + pl.drum.inertia_kgm2 / pl.gearbox.ratio**2
    w_t = np.sqrt(pl.coupling.stiffness_Nm_per_rad * (1 / j_motor + 1 / j_gear))
    length = pl.wire.paid_out_length_m(0.0)
    w_wire = pl.wire.falls * np.sqrt(pl.wire.axial_stiffness_N / length / pl.payload.mass_kg)
    assert err["omega_m"] == err["omega_g"] == pytest.approx(
        min(size["omega_m"], w_t * size["twist"]), rel=1e-12)
    assert err["v"] == pytest.approx(min(size["v"], w_wire * size["wire_e"]), rel=1e-12)
    g = pm.gains
    if g.inertia_feedforward_kgm2 > 0:  # its torque moves alpha_c J_ff / k per m/s
        assert err["v_ff"] == pytest.approx(min(err["v"], pl.rated_torque_Nm
                                                * pl.load_per_motor_rad / (
            g.inertia_feedforward_kgm2 * g.current_bandwidth_rad_s)), rel=1e-12)
    else:
        assert err["v_ff"] == err["v"]
    for name in ("twist", "wire_e", "x", "z_speed", "brake_spring", "i_a_1", "psi_b_1"):
        assert err[name] == size[name]
    np.testing.assert_allclose(absolute_tolerances(pm, 1e-7), 1e-7 * error_scales(pm))


def test_bad_tolerances_are_rejected(problem):
    pm = build_model(problem.plant, "reduced")
    with pytest.raises(ParameterError):
        sim._state_scaling(pm, 0.0)
    with pytest.raises(ParameterError):
        sim._state_scaling(pm, -absolute_tolerances(pm))
    scale, top = sim._state_scaling(pm, 1e-8)  # one float: the plain uniform tolerance
    assert np.all(scale == 1.0) and top == 1e-8


def test_default_tolerances_match_a_tight_interpreted_run(problem, short_cycle, monkeypatch):
    fast = sim.simulate(problem, short_cycle, model="full")
    # Oracle: no compiled code, rtol 1e-10 and atol 1e-12 on every state.
    monkeypatch.setattr(sim, "_compiled_step", lambda plant: None)
    tight = sim.simulate(problem, short_cycle, model="full", rtol=1e-10, atol=1e-12)
    assert fast.success and tight.success
    rated = problem.plant.rated_torque_Nm
    for name in ("torque_gearbox_input_Nm", "torque_em_Nm"):
        diff = np.max(np.abs(fast.signals[name] - tight.signals[name]))
        assert diff < 1e-3 * rated, (name, diff / rated)
    assert np.max(np.abs(fast.signals["position_m"] - tight.signals["position_m"])) < 1e-5
