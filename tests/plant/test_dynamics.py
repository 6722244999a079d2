"""Closed-loop dynamics by physics: observer, energy balance, wire mode."""

from __future__ import annotations

import numpy as np
import pytest

from motionopt.plant.drivetrain import gear_side_inertia
from motionopt.plant.model import build_model
from motionopt.plant.simulate import simulate
from motionopt.profiles.duty import DutyCycle, Dwell, Move


def test_observer_converges_from_a_wrong_flux_at_rate_sigma(problem):
    # Start with the observed flux 30 % low; the error must decay as exp(-sigma t).
    m = build_model(problem.plant, "full")
    x0 = m.initial_state(12.0)
    for c in "ab":  # the motors' (identical) observer, as one motor's states
        x0[m.state_index(f"psihat_{c}_1")] *= 0.7
    res = simulate(problem, DutyCycle(12.0, [Dwell(1.5)]), model="full", initial_state=x0)
    assert res.success, res.status
    err, t = res.signals["observer_error_Wb"], res.t
    assert err[0] > 0.2  # really wrong to begin with
    window = (t > 0.1) & (t < 1.0)
    rate = -np.polyfit(t[window], np.log(err[window]), 1)[0]
    assert rate == pytest.approx(m.gains.observer_rate, rel=0.05)
    assert err[-1] < 0.01 * err[0]
    assert any("observer" in w for w in res.warnings)


def _energy_residual(res) -> tuple[float, dict[str, float]]:
    """Electrical input less losses and stored energy, over the run, as a fraction of
    the electrical energy that flowed either way; and the losses [J]."""
    s, t = res.signals, res.t
    e_in = np.trapezoid(s["power_electrical_W"], t)
    loss_keys = [k for k in s if k.startswith("power_loss_") and k != "power_loss_W"]
    losses = {k: float(np.trapezoid(s[k], t)) for k in loss_keys}
    spooling = np.trapezoid(s["power_wire_spooling_W"], t)
    stored = s["energy_stored_J"][-1] - s["energy_stored_J"][0]
    scale = np.trapezoid(np.abs(s["power_electrical_W"]), t)
    assert e_in == pytest.approx(res.energy_J, rel=1e-12)
    # Every loss is a loss (>= 0, to 1e-6 of the electrical power; the brake's can dip
    # by milliwatts while it opens with a residual contact torque above its shrinking
    # capacity) but the spooling term, which may go either way.
    floor = 1e-6 * np.max(np.abs(s["power_electrical_W"]))
    for k in loss_keys:
        assert np.min(s[k]) > -floor, k
    return float((e_in - sum(losses.values()) - spooling - stored) / scale), losses


@pytest.mark.parametrize("kind", ["full", "reduced"])
def test_energy_balance_over_hoisting_and_lowering(machine, kind):
    # Electrical input = losses (each integrated from its power output) + stored energy,
    # to 0.1 %, over a hoisting and a lowering move (the gearbox back-driven) with the
    # brake sequence: the drive proves its torque, the brake opens, closes and takes
    # the load over while the drive ramps down.
    problem, make = machine
    q = make({"plant.brake.torque_off_in_dwells": True})
    x0 = 0.4 * q.plant.wire.anchor_height_m
    h = 0.1 * q.travel.nominal_travel_m
    cycle = DutyCycle(x0, [Dwell(1.0), Move("modified_sinusoidal", h, 3.0), Dwell(3.0),
                           Move("constant_acceleration", -h, 3.0), Dwell(3.0)])
    res = simulate(q, cycle, model=kind)
    assert res.success, res.status
    residual, losses = _energy_residual(res)
    assert abs(residual) < 1e-3
    assert losses["power_loss_gear_W"] > 0.0 and losses["power_loss_copper_W"] > 0.0


def test_energy_balance_with_a_slipping_brake(make_hoist):
    # A brake holding 60 % of the load slips once the drive has ramped down: it turns
    # the payload's potential energy into heat, and the balance still closes.
    q = make_hoist({"plant.payload.mass_kg": 250.0})
    load = q.plant.payload.mass_kg * q.plant.payload.gravity_m_s2 * q.plant.load_per_motor_rad
    q = make_hoist({"plant.brake.torque_off_in_dwells": True,
                    "plant.brake.holding_torque_Nm": 0.6 * load})
    cycle = DutyCycle(6.0, [Move("modified_sinusoidal", 0.5, 3.0), Dwell(3.0)])
    res = simulate(q, cycle, model="reduced")
    assert res.success, res.status
    residual, losses = _energy_residual(res)
    assert abs(residual) < 1e-3
    assert losses["power_loss_brake_W"] > 0.1 * abs(res.energy_J)


def test_wire_payload_mode_rings_at_the_predicted_frequency(make_problem):
    # Undamped drivetrain, brake holding the shaft: the payload on the wire (falls^2 EA/L)
    # behind the coupling (k_c referred to the payload) and the gearbox-side inertia.
    q = make_problem({
        "plant.gearbox.efficiency": 1.0,
        "plant.payload.guide_coulomb_friction_N": 0.0,
        "plant.payload.guide_viscous_friction_Ns_per_m": 0.0,
        "plant.wire.damping_ratio": 0.0,
        "plant.drum.viscous_friction_Nms_per_rad": 0.0,
        "plant.coupling.damping_Nms_per_rad": 0.0,
    })
    pl = q.plant
    m = build_model(pl, "reduced")
    x0 = m.initial_state(12.0)
    x0[m.state_index("v")] += 0.05  # kick the payload
    res = simulate(q, DutyCycle(12.0, [Dwell(4.0)]), model="reduced", initial_state=x0,
                   sample_time_s=5e-4)
    assert res.success, res.status
    v, t = res.signals["velocity_m_s"], res.t
    k = np.where((v[:-1] > 0) & (v[1:] <= 0))[0]
    crossings = t[k] + (t[k + 1] - t[k]) * v[k] / (v[k] - v[k + 1])
    f_sim = (crossings.size - 1) / (crossings[-1] - crossings[0])
    # By hand: 2-DOF, referred to the payload (x = r theta_g / (falls n)).
    to_payload = (pl.wire.falls * pl.gearbox.ratio / pl.drum.radius_m) ** 2
    k_wire = pl.wire.falls**2 * pl.wire.axial_stiffness_N / pl.wire.paid_out_length_m(12.0)
    k_c = pl.coupling.stiffness_Nm_per_rad * to_payload
    m_g = gear_side_inertia(pl) * to_payload
    stiffness = np.array([[k_c + k_wire, -k_wire], [-k_wire, k_wire]])
    mass = np.diag([m_g, pl.payload.mass_kg])
    w = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(mass, stiffness)).real))
    assert crossings.size > 8
    assert f_sim == pytest.approx(w[0] / (2 * np.pi), rel=0.005)
    # The series-spring estimate agrees within 2 % too.
    series = np.sqrt(k_wire * k_c / (k_wire + k_c) / pl.payload.mass_kg) / (2 * np.pi)
    assert f_sim == pytest.approx(series, rel=0.02)
