"""The shortest move the drive could make at all: a lower bound of every time optimum.

A rigid drivetrain (coupling and wire rigid), the reference followed exactly, the
drive's torque limit and the motor speed limit, and nothing else: no jerk limit, no
current or voltage limit, no end-of-move vibration limits. The time-optimal move of
that system is bang-cruise-bang: the largest acceleration the torque limit leaves at
each speed (:func:`motionopt.plant.rating.rigid_motor_torque`: payload weight, guide,
drum and motor friction, gear losses by the direction of the power), the speed limit
if the move reaches it, the largest deceleration. Every move the optimiser verifies
obeys those two limits and more, so none can be shorter, but for what the elastic
wire lets the payload lag behind the drum at the end (the end-of-move tolerances) and
the gear losses' direction changing with the wire's ringing: second-order effects.

It is what a time optimum and a target for it are measured against: how much of the
move's duration the profile can still win.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy.integrate import cumulative_trapezoid

from motionopt.optimize.window import move_case

__all__ = ["RigidTimeBound", "shortest_rigid_move"]

#: Speed samples of the bang-bang integration (its error is below 1e-5 of T at 4000).
_SPEED_SAMPLES = 4000
#: Bisection steps of the largest acceleration at each speed (2^-60 of the bracket).
_BISECTIONS = 60


@dataclass(frozen=True)
class RigidTimeBound:
    """The shortest move of the rigid drivetrain at the drive's torque and speed limits.

    Attributes
    ----------
    move_duration_s : float
        The bound [s].
    peak_velocity_m_s : float
        Its peak payload speed [m/s] (the speed limit where the move cruises).
    acceleration_m_s2, deceleration_m_s2 : float
        Its largest acceleration and deceleration from standstill [m/s^2].
    cruise_s : float
        Time at the speed limit [s] (0 when the move does not reach it).
    """

    move_duration_s: float
    peak_velocity_m_s: float
    acceleration_m_s2: float
    deceleration_m_s2: float
    cruise_s: float

    def to_dict(self) -> dict[str, float]:
        """The figures as a plain dict."""
        return asdict(self)


def _largest_acceleration(problem: Any, v: np.ndarray, direction: float, sign: float,
                          torque_limit_Nm: float) -> np.ndarray:
    """The largest ``|a|`` with ``|T(v, a)| <= torque_limit_Nm`` at payload speeds
    ``direction * v``, speeding up (``sign`` +1) or slowing down (-1), by bisection.

    ``T`` rises monotonically with the acceleration (inertia; the gear loss only scales
    it), so the feasible accelerations form an interval and bisection finds its end."""
    from motionopt.plant.rating import rigid_motor_torque

    lo, hi = np.zeros_like(v), np.ones_like(v)
    # Bracket: grow the upper end until the torque limit is exceeded everywhere.
    for _ in range(64):
        over = np.abs(rigid_motor_torque(problem, direction * v, direction * sign * hi)) \
            > torque_limit_Nm
        if np.all(over):
            break
        hi = np.where(over, hi, 2.0 * hi)
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        ok = np.abs(rigid_motor_torque(problem, direction * v, direction * sign * mid)) \
            <= torque_limit_Nm
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    return lo


def shortest_rigid_move(problem: Any, move_index: int = 0) -> RigidTimeBound:
    """The rigid-drivetrain lower bound of the time optimum of one move.

    Parameters
    ----------
    problem : Problem
        With an ``[optimize]`` section (its ``max_motor_speed_rad_s``).
    move_index : int
        Which move of the duty cycle (0-based).

    Returns
    -------
    RigidTimeBound
    """
    from motionopt.plant.control import control_gains

    case = move_case(problem, move_index)
    pl = problem.plant
    torque_limit = control_gains(pl).torque_limit_Nm
    v_limit = problem.optimize.max_motor_speed_rad_s * pl.load_per_motor_rad
    distance = abs(case.displacement_m)
    direction = float(np.sign(case.displacement_m))
    # Speeds strictly inside (0, v_limit]: at standstill the friction's sign is 0.
    v = np.linspace(v_limit / _SPEED_SAMPLES, v_limit, _SPEED_SAMPLES)
    acc = _largest_acceleration(problem, v, direction, 1.0, torque_limit)
    dec = _largest_acceleration(problem, v, direction, -1.0, torque_limit)
    v = np.concatenate([[0.0], v])
    acc, dec = np.concatenate([[acc[0]], acc]), np.concatenate([[dec[0]], dec])
    # Speeding up to v and slowing down from it: distance = int v/a dv, time = int 1/a dv.
    x_up, t_up = cumulative_trapezoid(v / acc, v, initial=0.0), \
        cumulative_trapezoid(1.0 / acc, v, initial=0.0)
    x_dn, t_dn = cumulative_trapezoid(v / dec, v, initial=0.0), \
        cumulative_trapezoid(1.0 / dec, v, initial=0.0)
    both = x_up + x_dn
    if both[-1] <= distance:
        cruise = (distance - both[-1]) / v_limit
        return RigidTimeBound(float(t_up[-1] + t_dn[-1] + cruise), float(v_limit),
                              float(acc[0]), float(dec[0]), float(cruise))
    # The peak speed where speeding up and slowing down cover the distance exactly.
    peak = float(np.interp(distance, both, v))
    t = float(np.interp(peak, v, t_up) + np.interp(peak, v, t_dn))
    return RigidTimeBound(t, peak, float(acc[0]), float(dec[0]), 0.0)
