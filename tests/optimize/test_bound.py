"""The rigid-drivetrain lower bound of the time optimum.

Oracles: the closed-form bang-cruise-bang and bang-bang moves of a frictionless,
lossless drivetrain (constant accelerations from the torque limit, the weight and the
inertias), and the verified time optimum, which no bound may exceed."""

from __future__ import annotations

import dataclasses
import math

import pytest

from motionopt.optimize.bound import shortest_rigid_move
from motionopt.optimize.window import move_case
from motionopt.plant.control import control_gains
from motionopt.plant.drivetrain import gear_side_inertia, shaft_inertia


def _frictionless(problem, **optimize):
    pl = problem.plant
    pl = dataclasses.replace(
        pl,
        motor=dataclasses.replace(pl.motor, coulomb_friction_Nm=0.0,
                                  viscous_friction_Nms_per_rad=0.0),
        gearbox=dataclasses.replace(pl.gearbox, efficiency=1.0),
        drum=dataclasses.replace(pl.drum, viscous_friction_Nms_per_rad=0.0),
        payload=dataclasses.replace(pl.payload, guide_coulomb_friction_N=0.0,
                                    guide_viscous_friction_Ns_per_m=0.0))
    return dataclasses.replace(problem, plant=pl,
                               optimize=dataclasses.replace(problem.optimize, **optimize))


def _accelerations(problem):
    """Hand calculation: motor torque T = J a / k + m (g + a) k at the payload
    acceleration a, k the payload metres per motor radian; |T| <= the torque limit."""
    pl = problem.plant
    k = pl.load_per_motor_rad
    m, g = pl.payload.mass_kg, pl.payload.gravity_m_s2
    inertia = (shaft_inertia(pl) + gear_side_inertia(pl)) / k + m * k
    limit = control_gains(pl).torque_limit_Nm
    return (limit - m * g * k) / inertia, (limit + m * g * k) / inertia


def test_cruising_move_matches_the_closed_form(second_machine):
    p = _frictionless(second_machine)
    up, down = _accelerations(p)
    v = p.optimize.max_motor_speed_rad_s * p.plant.load_per_motor_rad
    h = abs(move_case(p).displacement_m)
    expected = h / v + 0.5 * v * (1.0 / up + 1.0 / down)
    bound = shortest_rigid_move(p)
    assert bound.cruise_s > 0.0 and bound.peak_velocity_m_s == pytest.approx(v)
    assert bound.acceleration_m_s2 == pytest.approx(up, rel=1e-9)
    assert bound.deceleration_m_s2 == pytest.approx(down, rel=1e-9)
    assert bound.move_duration_s == pytest.approx(expected, rel=1e-6)


def test_move_short_of_the_speed_limit_is_bang_bang(second_machine):
    p = _frictionless(second_machine, max_motor_speed_rad_s=1e4)
    up, down = _accelerations(p)
    h = abs(move_case(p).displacement_m)
    peak = math.sqrt(2.0 * h / (1.0 / up + 1.0 / down))
    bound = shortest_rigid_move(p)
    assert bound.cruise_s == 0.0
    assert bound.peak_velocity_m_s == pytest.approx(peak, rel=1e-5)
    assert bound.move_duration_s == pytest.approx(peak * (1.0 / up + 1.0 / down), rel=1e-5)

