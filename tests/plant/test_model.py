"""The frozen plant model: interface, rest state, caching."""

from __future__ import annotations

import numpy as np
import pytest

from motionopt.errors import ParameterError
from motionopt.plant.model import MECH_STATE_NAMES, build_model

REQUIRED_OUTPUTS = (
    "x_ref", "v_ref", "a_ref", "position_m", "velocity_m_s", "acceleration_m_s2",
    "motor_speed_rad_s", "torque_em_Nm", "torque_em_1_Nm", "torque_em_2_Nm",
    "torque_gearbox_input_Nm", "wire_tension_N", "current_A", "voltage_V", "flux_Wb",
    "flux_observed_Wb", "brake_torque_Nm", "power_electrical_W", "power_loss_W",
    "energy_stored_J",
)  # fmt: skip


@pytest.mark.parametrize("kind", ["full", "reduced"])
def test_interface_and_required_outputs(problem, kind):
    m = build_model(problem.plant, kind)
    assert m.kind == kind
    assert m.state_names[: len(MECH_STATE_NAMES)] == MECH_STATE_NAMES
    assert set(REQUIRED_OUTPUTS) <= set(m.output_names)
    assert m.ode.size1_in(0) == m.nx and m.ode.size1_in(1) == 3 and m.ode.size1_in(2) == 1
    assert m.ode.size1_out(0) == m.nx
    assert m.outputs.size1_out(0) == len(m.output_names)
    assert build_model(problem.plant, kind) is m  # cached on the frozen parameters


def test_unknown_kind_is_rejected(problem):
    with pytest.raises(ParameterError):
        build_model(problem.plant, "rigid-ish")


@pytest.mark.parametrize("kind", ["full", "reduced"])
def test_rest_state_holds_the_load(problem, kind):
    # At rest (no friction at zero speed, no gear loss) the motors carry exactly the
    # gravity load m g r/(falls n) and the wire carries m g / falls.
    pl = problem.plant
    m = build_model(pl, kind)
    x0 = m.initial_state(15.0)
    y = dict(zip(m.output_names, np.asarray(m.outputs(x0, [15.0, 0.0, 0.0], 1.0)).ravel(),
                 strict=True))
    load = pl.payload.mass_kg * pl.payload.gravity_m_s2 * pl.drum.radius_m / (
        pl.wire.falls * pl.gearbox.ratio)
    assert y["position_m"] == pytest.approx(15.0, abs=1e-9)
    assert y["torque_em_Nm"] == pytest.approx(load, rel=1e-4)
    assert y["torque_gearbox_input_Nm"] == pytest.approx(load, rel=1e-6)
    assert y["wire_tension_N"] == pytest.approx(
        pl.payload.mass_kg * pl.payload.gravity_m_s2 / pl.wire.falls, rel=1e-6)
    assert abs(y["brake_torque_Nm"]) < 1e-3
    assert abs(y["acceleration_m_s2"]) < 1e-9
    xdot = np.asarray(m.ode(x0, [15.0, 0.0, 0.0], 1.0)).ravel()
    # Mechanical and speed-loop states are at rest.
    assert np.max(np.abs(xdot[: len(MECH_STATE_NAMES)])) < 1e-6


def test_full_rest_state_rotates_at_slip_frequency(problem):
    # In rotor coordinates the loaded motor's vectors turn at the slip w2 = RR i_q/|psi|.
    from motionopt.plant.motor import inverse_gamma_from_t

    m = build_model(problem.plant, "full")
    ig = inverse_gamma_from_t(problem.plant.motor)
    x0 = m.initial_state(12.0)
    xdot = np.asarray(m.ode(x0, [12.0, 0.0, 0.0], 1.0)).ravel()
    ia, ib = x0[m.state_index("i_a_1")], x0[m.state_index("i_b_1")]
    pa, pb = x0[m.state_index("psi_a_1")], x0[m.state_index("psi_b_1")]
    w2 = ig.RR * ib / pa  # flux on the a axis at t = 0
    assert pb == pytest.approx(0.0, abs=1e-9)
    assert xdot[m.state_index("psi_b_1")] == pytest.approx(w2 * pa, rel=1e-6)
    assert xdot[m.state_index("i_a_1")] == pytest.approx(-w2 * ib, rel=1e-6)
    assert xdot[m.state_index("i_b_1")] == pytest.approx(w2 * ia, rel=1e-6)


def test_two_motors_are_one_motor_of_half_the_impedance(machine):
    """Two identical motors on one shaft, each on its drive with half the torque
    reference, run as one motor of twice the size: the same voltage, every resistance
    and inductance halved, twice the inertia, friction, power and current limit. The
    full model integrates one motor's electrical states for identical motors and counts
    them twice (:mod:`motionopt.plant.model`); the double motor integrates its own."""
    from motionopt.plant.simulate import simulate
    from motionopt.profiles.duty import DutyCycle, Dwell, Move

    problem, variant = machine
    m = problem.plant.motor
    pair = variant({"plant.motor_count": 2})
    double = variant({
        "plant.motor_count": 1,
        "plant.motor.stator_resistance_ohm": m.stator_resistance_ohm / 2,
        "plant.motor.rotor_resistance_ohm": m.rotor_resistance_ohm / 2,
        "plant.motor.magnetizing_inductance_H": m.magnetizing_inductance_H / 2,
        "plant.motor.stator_inductance_H": m.stator_inductance_H / 2,
        "plant.motor.rotor_inductance_H": m.rotor_inductance_H / 2,
        "plant.motor.rotor_inertia_kgm2": 2 * m.rotor_inertia_kgm2,
        "plant.motor.rated_power_W": 2 * m.rated_power_W,
        "plant.motor.coulomb_friction_Nm": 2 * m.coulomb_friction_Nm,
        "plant.motor.viscous_friction_Nms_per_rad": 2 * m.viscous_friction_Nms_per_rad,
        "plant.drive.current_limit_A": 2 * problem.plant.drive.current_limit_A,
    })
    x0 = problem.duty_cycle.start_position_m
    stroke = problem.duty_cycle.moves[0]
    cycle = DutyCycle(x0, [Dwell(0.5), Move("modified_trapezoidal", stroke.displacement_m,
                                            stroke.duration_s), Dwell(1.0)])
    a, b = (simulate(q, cycle, model="full") for q in (pair, double))
    assert a.success and b.success, (a.status, b.status)
    rated = pair.plant.rated_torque_Nm
    assert double.plant.rated_torque_Nm == pytest.approx(rated, rel=1e-9)
    sa, sb = a.signals, b.signals
    for name in ("torque_gearbox_input_Nm", "torque_em_Nm"):
        assert np.max(np.abs(sa[name] - sb[name])) < 2e-3 * rated, name
    np.testing.assert_allclose(sa["torque_em_1_Nm"] + sa["torque_em_2_Nm"], sa["torque_em_Nm"])
    # Each of the pair carries half the double motor's current at the same voltage; the
    # pair draws the double motor's power.
    i_scale = double.plant.drive.current_limit_A
    assert np.max(np.abs(2 * sa["current_A"] - sb["current_A"])) < 2e-3 * i_scale
    v_scale = np.max(sb["voltage_V"])
    assert np.max(np.abs(sa["voltage_V"] - sb["voltage_V"])) < 2e-3 * v_scale
    p_scale = np.max(np.abs(sb["power_electrical_W"]))
    assert np.max(np.abs(sa["power_electrical_W"] - sb["power_electrical_W"])) < 2e-3 * p_scale
