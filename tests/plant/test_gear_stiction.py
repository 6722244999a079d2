"""The gear friction sticks: a stopped, loaded gearbox holds its torque and does not creep.

:func:`motionopt.plant.drivetrain.gear_loss` with ``gear_stiction`` balances the net
torque on the gear side up to its capacity near standstill (Karnopp's stick), and is
the regularised Coulomb friction once the gearbox slips. Checked here as a function (its
three limits and its bound) and in a dwell after a move, where without the stick term
the gearbox turns through the regularisation's damper.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import cumulative_trapezoid

from motionopt.plant.drivetrain import PLANT_SMOOTHING, gear_loss, gear_loss_capacity
from motionopt.plant.model import build_model

from .conftest import integrate_one_move

EPS = PLANT_SMOOTHING.speed_rad_s


def loss(plant, t_c, omega, t_load, stiction=True):
    s = dataclasses.replace(PLANT_SMOOTHING, gear_stiction=stiction)
    return float(gear_loss(plant, t_c, omega, t_load, s))


def capacity(plant, t_c, omega):
    return float(gear_loss_capacity(plant, t_c, omega, PLANT_SMOOTHING))


@given(u_fraction=st.floats(-0.999, 0.999), t_c=st.floats(-2000.0, 2000.0))
def test_a_stopped_gearbox_balances_any_net_torque_below_its_capacity(problem, u_fraction,
                                                                        t_c):
    cap = capacity(problem.plant, t_c, 0.0)
    u = u_fraction * cap
    assert loss(problem.plant, t_c, 0.0, t_c - u) == pytest.approx(u, rel=1e-12, abs=1e-12)
    # Without the stick term the stopped gearbox carries nothing: it creeps.
    assert loss(problem.plant, t_c, 0.0, t_c - u, stiction=False) == 0.0


@given(u_fraction=st.floats(1.0, 50.0), sign=st.sampled_from([-1.0, 1.0]),
       t_c=st.floats(-2000.0, 2000.0))
def test_beyond_its_capacity_a_stopped_gearbox_carries_its_capacity(problem, u_fraction, sign,
                                                                    t_c):
    cap = capacity(problem.plant, t_c, 0.0)
    held = loss(problem.plant, t_c, 0.0, t_c - sign * u_fraction * cap)
    assert held == pytest.approx(sign * cap, rel=1e-12)


@given(speed_eps=st.floats(-1e3, 1e3), u=st.floats(-5e3, 5e3), t_c=st.floats(-2000.0, 2000.0))
def test_the_loss_never_exceeds_its_capacity_and_opposes_a_slipping_gearbox(problem, speed_eps,
                                                                           u, t_c):
    omega = speed_eps * EPS
    cap = capacity(problem.plant, t_c, omega)
    value = loss(problem.plant, t_c, omega, t_c - u)
    assert abs(value) <= cap * (1.0 + 1e-12)
    if abs(speed_eps) >= 20.0:  # slipping: the regularised Coulomb friction
        assert value == pytest.approx(cap * np.sign(omega), rel=1e-12)
        assert value == pytest.approx(loss(problem.plant, t_c, omega, t_c - u, False),
                                      rel=1e-12)


def gear_rotation_in_the_dwell(problem, stiction: bool) -> float:
    """How far the gearbox input turns in the last 1.5 s of a 4 s dwell after the
    problem's first move (reduced model), as the torque it would take the coupling
    through, in units of the gear friction's capacity [-]."""
    smoothing = dataclasses.replace(PLANT_SMOOTHING, gear_stiction=stiction)
    pm = build_model(problem.plant, "reduced", smoothing)
    _, raw = integrate_one_move(problem, "modified_trapezoidal", pm, 4.0)
    t, x = raw.t[raw.keep], raw.x[:, raw.keep]
    angle = cumulative_trapezoid(x[pm.state_index("omega_g")], t, initial=0.0)
    a, b = int(np.searchsorted(t, t[-1] - 1.5)), t.size - 1
    t_c = problem.plant.coupling.stiffness_Nm_per_rad * x[pm.state_index("twist"), b]
    band = capacity(problem.plant, t_c, 0.0)
    return float((angle[b] - angle[a]) * problem.plant.coupling.stiffness_Nm_per_rad / band)


def test_a_stopped_gearbox_does_not_creep_in_a_dwell(machine):
    problem, _ = machine
    assert abs(gear_rotation_in_the_dwell(problem, True)) < 1e-3
    # The regularised Coulomb friction alone lets it turn through a tenth of its band
    # and more (the creep the stick term is there for).
    assert abs(gear_rotation_in_the_dwell(problem, False)) > 0.1
