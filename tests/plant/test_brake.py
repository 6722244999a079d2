"""The holding brake and the drive's brake sequence, by physics.

The brake is spring-applied friction with an elastic contact on the motor shaft: it
sticks at any torque below its holding torque (no drift at standstill), slips at it
beyond, and the drive proves its torque before the brake opens and (with
``torque_off_in_dwells``) hands the load to the brake after it closes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from motionopt.plant.drivetrain import brake_torque
from motionopt.plant.model import build_model
from motionopt.plant.schedule import brake_release_windows, brake_sequence, move_windows_of
from motionopt.plant.simulate import simulate
from motionopt.profiles.duty import DutyCycle, Dwell, Move


def static_load(plant) -> float:
    """Gravity load at the motor shaft, m g r / (falls n) [N m]."""
    return plant.payload.mass_kg * plant.payload.gravity_m_s2 * plant.load_per_motor_rad


def friction_band(plant) -> float:
    """How much of the load the static friction behind the motor shaft can hold [N m]:
    the gearbox's (1/eta - 1 of the load) and the guide's, at the gearbox input. At
    standstill the gearbox input torque is the load within this band (history decides
    where: static friction is indeterminate)."""
    guide = plant.payload.guide_coulomb_friction_N * plant.load_per_motor_rad
    return (1.0 / plant.gearbox.efficiency - 1.0) * static_load(plant) + guide


def motor_friction_band(plant) -> float:
    """The motors' own Coulomb friction [N m]."""
    return plant.motor_count * plant.motor.coulomb_friction_Nm


def move_then_dwell(problem, dwell_s: float) -> DutyCycle:
    """A short hoisting move from mid-travel, then a long dwell."""
    h = 0.05 * problem.travel.nominal_travel_m
    x0 = 0.4 * problem.plant.wire.anchor_height_m
    return DutyCycle(x0, [Move("modified_sinusoidal", h, 3.0), Dwell(dwell_s)])


def _after_handover(problem, cycle) -> float:
    """Time after which the drive is torque-free and the brake holds [s]."""
    b = problem.plant.brake
    releases = brake_release_windows(move_windows_of(cycle), b)
    return releases[-1][1] + b.actuation_time_s + b.torque_ramp_s


@pytest.fixture(scope="module", params=["vpr_gripper_arm", "small_hoist"])
def torque_off(request, make_problem, make_hoist):
    make = make_problem if request.param == "vpr_gripper_arm" else make_hoist
    return make({"plant.brake.torque_off_in_dwells": True})


def test_brake_holds_with_zero_drive_torque_without_drift(torque_off):
    # After the move the brake closes, the drive ramps its torque to zero and the brake
    # alone holds the load for 20 s: the payload must not move (< 0.1 mm), the motors
    # give no torque, and the gearbox input still carries the load (the brake is on the
    # motor shaft, on the far side of the coupling), up to what static friction holds.
    q = torque_off
    cycle = move_then_dwell(q, 26.0)
    res = simulate(q, cycle, model="reduced")
    assert res.success, res.status
    s, t = res.signals, res.t
    t_off = _after_handover(q, cycle) + 0.5
    held = t >= t_off
    assert t[-1] - t_off > 20.0
    x = s["position_m"][held]
    assert np.max(x) - np.min(x) < 1e-4
    load = static_load(q.plant)
    assert np.max(np.abs(s["torque_em_Nm"][held])) < 1e-3 * load
    assert np.max(np.abs(s["drive_torque_enable"][held])) == 0.0
    t_c = s["torque_gearbox_input_Nm"][held]
    assert np.max(np.abs(t_c - load)) <= friction_band(q.plant)
    assert np.max(np.abs(-s["brake_torque_Nm"][held] - t_c)) <= motor_friction_band(q.plant) \
        + 1e-3 * load


def test_brake_takes_the_load_elastically(torque_off):
    # While the drive's torque ramps down, the stuck brake's contact (a Dahl spring,
    # dT/dtheta = k_b (1 - T/T_hold)) takes the load; loaded monotonically from zero to
    # T it turns by at most theta = -(T_hold/k_b) ln(1 - T/T_hold) motor radians (the
    # Dahl curve; its smooth |w| relaxes a little less at the ramp's creeping speed) and
    # at least T/k_b (the initial stiffness): the motor shaft turns by that, nothing more.
    q = torque_off
    cycle = move_then_dwell(q, 6.0)
    res = simulate(q, cycle, model="reduced")
    assert res.success, res.status
    s, t = res.signals, res.t
    b = q.plant.brake
    t_engage = brake_release_windows(move_windows_of(cycle), b)[-1][1] + b.actuation_time_s
    before = int(np.searchsorted(t, t_engage))
    after = int(np.searchsorted(t, t_engage + b.torque_ramp_s + 3.0))
    t_load = -s["brake_torque_Nm"][after]
    theta = -(b.holding_torque_Nm / b.stiffness_Nm_per_rad) * math.log(
        1.0 - t_load / b.holding_torque_Nm)
    sink = (s["position_encoder_m"][before] - s["position_encoder_m"][after]) \
        / q.plant.load_per_motor_rad
    assert t_load / b.stiffness_Nm_per_rad < sink <= 1.02 * theta


def test_torque_is_proved_before_the_brake_opens(torque_off):
    # Before the release the drive ramps its torque up against the closed brake to the
    # load (its torque memory): when the brake opens the drive carries the load and the
    # brake has nothing left to let go of (beyond what static friction made uncertain).
    q = torque_off
    cycle = DutyCycle(0.4 * q.plant.wire.anchor_height_m,
                      [Dwell(3.0), Move("modified_sinusoidal", 0.5, 3.0), Dwell(3.0)])
    res = simulate(q, cycle, model="reduced")
    assert res.success, res.status
    s, t = res.signals, res.t
    load = static_load(q.plant)
    t_release = brake_release_windows(move_windows_of(cycle), q.plant.brake)[0][0]
    k = int(np.searchsorted(t, t_release, side="right")) - 1  # last with the brake closed
    assert s["brake"][k] == 1.0 and s["brake"][k + 1] < 1.0
    band = friction_band(q.plant) + motor_friction_band(q.plant)
    assert abs(s["torque_em_Nm"][k] - load) <= band
    assert abs(s["brake_torque_Nm"][k]) <= band
    assert s["drive_torque_enable"][k] == 1.0
    # Before the proving the drive was off and the brake held everything.
    k0 = int(np.searchsorted(t, t_release - q.plant.brake.torque_ramp_s - 0.2))
    assert abs(s["torque_em_Nm"][k0]) < 1e-3 * load
    assert abs(-s["brake_torque_Nm"][k0] - load) <= band


def test_brake_closing_gives_no_torque_spike(machine):
    # Closing on a shaft (nearly) at rest, the brake torque starts from zero and only
    # takes the torque the drive hands over: at every sample of the handover the drive
    # and the brake together carry the gearbox input torque (up to the motors' own
    # friction and 1 %), and the brake never more than the load and the friction band.
    problem, make = machine
    q = make({"plant.brake.torque_off_in_dwells": True})
    cycle = move_then_dwell(q, 4.0)
    res = simulate(q, cycle, model="full")
    assert res.success, res.status
    s, t = res.signals, res.t
    t_engage = brake_release_windows(move_windows_of(cycle), q.plant.brake)[-1][1]
    k = int(np.searchsorted(t, t_engage))
    load = static_load(q.plant)
    assert abs(s["brake_torque_Nm"][k + 1]) < 0.01 * load
    assert s["brake"][k - 1] == 0.0 and s["brake"][k + 1] > 0.0
    assert np.max(np.abs(s["brake_torque_Nm"])) < load + friction_band(q.plant)
    handover = (t >= t_engage) & (t <= t_engage + q.plant.brake.torque_ramp_s + 0.5)
    together = s["torque_em_Nm"][handover] - s["brake_torque_Nm"][handover]
    t_c = s["torque_gearbox_input_Nm"][handover]
    assert np.max(np.abs(together - t_c)) < motor_friction_band(q.plant) + 0.01 * load


def test_brake_slips_at_its_holding_torque(make_hoist):
    # A brake that holds only 60 % of the static load: once the drive's torque has
    # ramped away it slips, its torque is the holding torque, and the payload falls.
    q = make_hoist({"plant.brake.torque_off_in_dwells": True})
    load = static_load(q.plant)
    q = make_hoist({"plant.brake.torque_off_in_dwells": True,
                    "plant.brake.holding_torque_Nm": 0.6 * load})
    cycle = move_then_dwell(q, 3.0)
    res = simulate(q, cycle, model="reduced")
    assert res.success, res.status
    s, t = res.signals, res.t
    late = t > _after_handover(q, cycle) + 0.5
    assert -s["brake_torque_Nm"][late] == pytest.approx(0.6 * load, rel=0.02)
    assert np.all(np.diff(s["position_m"][late]) < 0.0)


def test_brake_function_sticks_exactly_at_standstill(hoist):
    # The contact state neither creeps nor relaxes at zero speed, at any torque below
    # the holding torque; released, it carries no torque.
    pl = hoist.plant
    for spring in (0.0, 0.3 * pl.brake.holding_torque_Nm, -0.9 * pl.brake.holding_torque_Nm):
        torque, rate = brake_torque(pl, 0.0, 1.0, spring)
        assert float(rate) == 0.0
        assert float(torque) == spring
        torque, _ = brake_torque(pl, 0.0, 0.0, spring)
        assert float(torque) == 0.0


def test_brake_sequence_ramps_and_merges_short_dwells(hoist):
    # The brake's holding torque ramps over its actuation time; the drive proves its
    # torque before the open command and ramps down once the brake is fully closed; a
    # dwell too short for both ramps keeps the drive on.
    from dataclasses import replace

    b = replace(hoist.plant.brake, torque_off_in_dwells=True, torque_ramp_s=0.5,
                actuation_time_s=0.1)
    s = brake_sequence([(0.0, 2.0), (2.6, 4.0)], b)
    assert s.brake.value([-1.0, 0.05, 1.0, 2.05, 2.3, 3.0, 4.2]).tolist() == pytest.approx(
        [1.0, 0.5, 0.0, 0.5, 1.0, 0.0, 1.0])
    assert s.drive.value([1.0, 2.3, 3.0]).tolist() == [1.0, 1.0, 1.0]
    assert s.drive.value([-0.25, 4.35, 10.0]).tolist() == pytest.approx([0.5, 0.5, 0.0])
    s = brake_sequence([(0.0, 2.0), (5.0, 6.0)], b)
    assert s.drive.value([3.5]).tolist() == [0.0]
    off = brake_sequence([], b)
    assert off.drive.value([0.0, 100.0]).tolist() == [0.0, 0.0]
    assert off.brake.value([0.0, 100.0]).tolist() == [1.0, 1.0]
    on = brake_sequence([(0.0, 2.0)], replace(b, torque_off_in_dwells=False))
    assert on.drive.value([-5.0, 50.0]).tolist() == [1.0, 1.0]
    # Its coefficients give the same signal on every linear piece.
    t = np.linspace(-1.0, 7.0, 401) + 1e-4
    for sig in (s.brake, s.drive):
        c = sig.coefficients(t)
        assert np.allclose(c[0] + c[1] * t, sig.value(t))


def test_rest_state_of_the_drive_off_is_the_brake_holding(hoist):
    m = build_model(hoist.plant, "full")
    x_on = m.initial_state(5.0)
    x_off = m.initial_state(5.0, 0.0)
    load = static_load(hoist.plant)
    assert x_on[m.state_index("brake_spring")] == pytest.approx(0.0, abs=1e-9 * load)
    assert -x_off[m.state_index("brake_spring")] == pytest.approx(load, rel=1e-6)
    # The torque memory is kept: the speed integrator is the drive-on one.
    assert x_off[m.state_index("z_speed")] == x_on[m.state_index("z_speed")]



def test_integrator_input_changes_only_at_the_stop_times(torque_off, monkeypatch):
    # cvodes is stopped wherever its piecewise-constant input changes. The input carries
    # the brake's and the drive's linear pieces: it must be the same numbers all over a
    # piece (rounding that differs from one sample to the next stopped the solver at every
    # sample of the brake's ramps), and its lines must give the sequence over each interval.
    from motionopt.plant import simulate as sim

    seen = {}
    make, run = sim.ca.integrator, sim._run_integrator

    def integrator(name, solver, dae, t0, grid, opts):
        seen["t"] = np.concatenate([[t0], grid])
        return make(name, solver, dae, t0, grid, opts)

    def spy(f, x0, piece, out):
        seen["u"] = np.array(piece)
        run(f, x0, piece, out)

    monkeypatch.setattr(sim.ca, "integrator", integrator)
    monkeypatch.setattr(sim, "_run_integrator", spy)
    cycle = move_then_dwell(torque_off, 6.0)
    assert simulate(torque_off, cycle, model="full").success
    t, u = seen["t"], seen["u"]
    seq = brake_sequence(brake_release_windows(move_windows_of(cycle), torque_off.plant.brake),
                         torque_off.plant.brake)
    # Row 0 is the piece index; any row changes exactly where it does, once per stop.
    changes = np.flatnonzero(np.any(u[:, 1:] != u[:, :-1], axis=0))
    np.testing.assert_array_equal(changes, np.flatnonzero(np.diff(u[0])))
    stops = np.concatenate([cycle.breakpoints(), seq.breakpoints()])
    assert changes.size == np.unique(np.round(stops[(stops > t[0]) & (stops < t[-1])], 12)).size
    ramp = (seq.brake.value(t[1:]) > 0.0) & (seq.brake.value(t[1:]) < 1.0)
    assert np.count_nonzero(ramp) > 10  # samples inside the brake's ramps
    # The lines c0 + c1 t at both ends of every interval: the sequence itself.
    for (c0, c1), sig in ((u[1:3], seq.brake), (u[3:5], seq.drive)):
        for end in (t[:-1], t[1:]):
            np.testing.assert_allclose(c0 + c1 * end, sig.value(end), rtol=0.0, atol=1e-12)
