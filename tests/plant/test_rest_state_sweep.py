"""The rest state exists and is found for every payload mass the drive holds.

Regression: the Newton solve of :meth:`PlantModel.initial_state` scaled its rows by the
residual of the guess (i.e. not at all: the guess is nearly exact), so its absolute
tolerance sat below the rounding floor of the largest rows (it failed on a solved state
for some masses, e.g. 3440 kg and 4127.25 kg in the reduced model) and its linear solves
on the badly scaled Jacobian stalled near the current limit (full model above ~10 t).
Here the state is checked against the ODE itself, not the solver's convergence flag.

At standstill the engaged brake sticks, so a rest state is statically indeterminate:
with the drive on it is pinned by the brake carrying nothing (the speed integrator's
rate, its anti-windup leak, is then left out: quasi-static), with the drive off by the
integrator keeping the drive-on value (the torque memory) and the brake carrying all.
"""

from __future__ import annotations

import numpy as np
import pytest

from motionopt.errors import SimulationError
from motionopt.plant.model import MECH_STATE_NAMES, build_model
from motionopt.plant.tolerance import state_scales

#: Payload masses [kg] up to 11 t (81 % of the case study's drive torque limit).
MASSES_KG = [*np.linspace(1000.0, 11000.0, 21), 4127.64, 3440.0, 4127.25]
POSITION_M = 12.0
#: Largest residual of a rest state, in state scales per second (the scales are
#: rated speed, rated torque, the current limit, rated flux, ...): 1e-6 of full scale
#: a second, against electrical rates of ~1e3 full scale a second.
RATE_TOLERANCE = 1e-6


def rest_residual(model, x: np.ndarray, drive: float) -> np.ndarray:
    """Scaled residual of the rest conditions at ``x``, the pinned rows left out.

    Reduced model: ``xdot = 0`` except the position and encoder (every position is a
    rest state) and the speed integrator (quasi-static). Full model: the same, every
    space vector turning at the slip ``w2`` read from the rotor flux (on the a axis):
    ``d vec/dt = j w2 vec``.
    """
    xdot = np.asarray(model.ode_drive(x, [POSITION_M, 0.0, 0.0], 1.0, drive)).ravel()
    res = xdot.copy()
    if model.kind == "full":
        # One motor's electrical states stand for the identical motors.
        w2 = xdot[model.state_index("psi_b_1")] / x[model.state_index("psi_a_1")]
        for name in ("i", "psi", "psihat", "if"):
            a, b = model.state_index(f"{name}_a_1"), model.state_index(f"{name}_b_1")
            res[a] = xdot[a] + w2 * x[b]
            res[b] = xdot[b] - w2 * x[a]
    for name in ("x", "x_encoder", "z_speed"):
        res[model.state_index(name)] = 0.0
    return res / state_scales(model)


@pytest.mark.parametrize("kind", ["reduced", "full"])
def test_rest_state_over_a_payload_sweep(make_problem, kind):
    for mass in MASSES_KG:
        q = make_problem({"plant.payload.mass_kg": float(mass)})
        pl = q.plant
        m = build_model(pl, kind)
        load = pl.payload.mass_kg * pl.payload.gravity_m_s2 * pl.load_per_motor_rad
        for drive in (1.0, 0.0):
            x0 = m.initial_state(POSITION_M, drive)
            scaled = rest_residual(m, x0, drive)
            worst = int(np.argmax(np.abs(scaled)))
            assert abs(scaled[worst]) < RATE_TOLERANCE, (mass, drive, m.state_names[worst])
            assert abs(x0[MECH_STATE_NAMES.index("v")]) < 1e-12, mass
            assert x0[m.state_index("x")] == pytest.approx(POSITION_M, abs=1e-9)
            assert x0[m.state_index("x_encoder")] == pytest.approx(POSITION_M, abs=1e-9)
            # The wire carries the payload: statics by hand, m g / falls; the brake the
            # part of the load the drive does not.
            tension = pl.payload.mass_kg * pl.payload.gravity_m_s2 / pl.wire.falls
            y = dict(zip(m.output_names, np.asarray(
                m.outputs_drive(x0, [POSITION_M, 0, 0], 1.0, drive)).ravel(), strict=True))
            assert y["wire_tension_N"] == pytest.approx(tension, rel=1e-6), mass
            assert -y["brake_torque_Nm"] == pytest.approx((1.0 - drive) * load, rel=1e-6,
                                                          abs=1e-6 * load), (mass, drive)
        # The quasi-static part: the drive-on state's integrator leak (the torque the
        # drive sheds onto the stuck brake per second) is negligible up to ~60 % of the
        # torque limit (it grows as the smooth clamp cuts: 0.3 N m/s at 74 %).
        x_on = m.initial_state(POSITION_M)
        leak = abs(float(np.asarray(m.ode(x_on, [POSITION_M, 0, 0], 1.0)).ravel()[
            m.state_index("z_speed")])) * m.gains.speed_ki
        if load < 0.6 * m.gains.torque_limit_Nm:
            assert leak < 1e-3 * load, (mass, leak)


@pytest.mark.parametrize("kind", ["reduced", "full"])
def test_no_rest_state_when_the_drive_cannot_hold_the_load(make_problem, kind):
    # 30 t: m g r/(falls n) ~ 4.9 kN m at the motor shaft, above the drive's ~2.2 kN m
    # torque limit: no state with the drive holding it (and none with the brake alone:
    # that needs the drive's torque memory, which it cannot have).
    q = make_problem({"plant.payload.mass_kg": 30000.0})
    pl = q.plant
    load = pl.payload.mass_kg * pl.payload.gravity_m_s2 * pl.load_per_motor_rad
    model = build_model(pl, kind)
    assert load > model.gains.torque_limit_Nm
    with pytest.raises(SimulationError):
        model.initial_state(POSITION_M)
    with pytest.raises(SimulationError):
        model.initial_state(POSITION_M, 0.0)


def test_no_rest_state_when_the_brake_cannot_hold_the_load(make_problem):
    # A brake below the static load: the drive can hold it, the brake alone cannot.
    q = make_problem({"plant.brake.holding_torque_Nm": 500.0})
    model = build_model(q.plant, "reduced")
    model.initial_state(POSITION_M)
    with pytest.raises(SimulationError, match="slips"):
        model.initial_state(POSITION_M, 0.0)
