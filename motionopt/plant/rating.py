"""Motor and drive sizing of a problem's duty cycle: torques, power and current against
their ratings.

The classical sizing calculation on the rigid drivetrain along the reference (no
vibration, the loops ideal), sample by sample over the duty cycle:

- payload force ``m (g + a) + F_guide(v)``, through drum, reeving and gearbox (``1/eta``
  of the load-side torque when the power flows to the load, ``eta`` of it when the load
  back-drives), plus the gear side's and the motor shaft's inertia and the motors'
  friction: the motors' torque; in dwells the static load, times the drive's torque
  enable (zero where ``torque_off_in_dwells`` leaves the load to the brake);
- the motors' steady-state currents at that torque and at the flux the controller
  asks for (eq. 6, clamped): ``i_d = psi / LM``, ``i_q = T / (3/2 p psi)``, and the
  electrical power ``T w + 3/2 (Rs |i|^2 + RR i_q^2)``.

Each figure is given against its rating and against its limit: the holding torque
(static load) and the RMS torque over the cycle against the motors' rated torque (the
thermal sizing: rated is their limit); the peak torque against rated and against the
drive's torque limit at rated flux (its overload rating); the peak electrical power
against the motors' rated power and against that power scaled by the drive's torque
overload; the peak current against the motor's rated current and the drive's current
limit. A figure above its limit is a warning; a peak above rated but within the limit
is the overload the drive is rated for.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from motionopt.plant.control import control_gains
from motionopt.plant.drivetrain import gear_side_inertia, shaft_inertia, static_load_torque
from motionopt.plant.motor import inverse_gamma_from_t
from motionopt.plant.schedule import brake_release_windows, brake_sequence, move_windows_of
from motionopt.problem import Problem

__all__ = ["SizingItem", "SizingSummary", "rigid_motor_torque", "sizing_summary"]

#: Sample step of the sizing calculation [s] (the references are smooth: 1 ms is exact
#: to well below the figures' rounding).
_STEP_S = 1e-3


@dataclass(frozen=True)
class SizingItem:
    """One figure of the sizing summary.

    Attributes
    ----------
    name : str
        What it is.
    value : float
        The duty cycle's figure, in ``unit``.
    rated : float
        The rating it is compared with, in ``unit``.
    limit : float
        What it may not exceed, in ``unit`` (the rating itself for the thermal figures,
        the drive's overload rating for the peaks).
    limit_name : str
        What the limit is.
    unit : str
    """

    name: str
    value: float
    rated: float
    limit: float
    limit_name: str
    unit: str

    @property
    def of_rated(self) -> float:
        """``value / rated``."""
        return self.value / self.rated

    @property
    def of_limit(self) -> float:
        """``value / limit``."""
        return self.value / self.limit

    @property
    def warning(self) -> bool:
        """The figure exceeds its limit."""
        return self.of_limit > 1.0


@dataclass(frozen=True)
class SizingSummary:
    """The sizing figures of a problem's duty cycle (per motor where a torque).

    Attributes
    ----------
    items : tuple of SizingItem
        Holding torque, RMS torque, peak torque, peak electrical power, peak current
        (torques per motor, power of all motors).
    rated_slip, rated_flux_Wb, rated_current_A : float
        The motor's rated point (from the problem: given or derived from its circuit);
        rated current as an rms value [A].
    method : str
        How the figures were computed.
    """

    items: tuple[SizingItem, ...]
    rated_slip: float
    rated_flux_Wb: float
    rated_current_A: float
    method: str

    @property
    def warnings(self) -> tuple[str, ...]:
        """One line per figure above its limit."""
        return tuple(
            f"{i.name} is {100 * i.of_limit:.0f} % of {i.limit_name}" for i in self.items
            if i.warning
        )

    def item(self, name: str) -> SizingItem:
        """The item called ``name``."""
        for i in self.items:
            if i.name == name:
                return i
        raise KeyError(name)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (ratios and warnings included)."""
        d = asdict(self)
        for item, raw in zip(self.items, d["items"], strict=True):
            raw["of_rated"] = item.of_rated
            raw["of_limit"] = item.of_limit
            raw["warning"] = item.warning
        d["warnings"] = list(self.warnings)
        return d


def rigid_motor_torque(problem: Problem, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Total motor torque of the rigid drivetrain at payload speed ``v`` and
    acceleration ``a`` [N m] (friction by sign, exactly zero at standstill)."""
    pl = problem.plant
    k = pl.load_per_motor_rad
    n, r, falls = pl.gearbox.ratio, pl.drum.radius_m, pl.wire.falls
    m, g = pl.payload.mass_kg, pl.payload.gravity_m_s2
    omega = v / k
    alpha = a / k
    force = (m * (g + a) + pl.payload.guide_coulomb_friction_N * np.sign(v)
             + pl.payload.guide_viscous_friction_Ns_per_m * v)
    omega_drum = omega / n
    load_side = (force * r / falls + pl.drum.viscous_friction_Nms_per_rad * omega_drum) / n
    load_side = load_side + gear_side_inertia(pl) * alpha
    eta = pl.gearbox.efficiency
    motoring = load_side * omega > 0.0
    t_c = np.where(motoring, load_side / eta, np.where(omega != 0.0, eta * load_side, load_side))
    friction = pl.motor_count * (pl.motor.coulomb_friction_Nm * np.sign(omega)
                                 + pl.motor.viscous_friction_Nms_per_rad * omega)
    return t_c + shaft_inertia(pl) * alpha + friction


def sizing_summary(problem: Problem) -> SizingSummary:
    """The sizing figures of ``problem``'s duty cycle (see the module docstring)."""
    from motionopt.profiles.duty import duty_cycle_from_problem

    pl = problem.plant
    trajectory = duty_cycle_from_problem(problem)
    t0 = float(trajectory.t_start_s)
    t = t0 + np.arange(0.0, float(trajectory.duration_s) + 0.5 * _STEP_S, _STEP_S)
    kin = trajectory.sample(t)
    releases = brake_release_windows(move_windows_of(trajectory), pl.brake)
    enable = brake_sequence(releases, pl.brake).drive.value(t)
    torque = enable * rigid_motor_torque(problem, np.asarray(kin.velocity),
                                         np.asarray(kin.acceleration))
    per_motor = torque / pl.motor_count
    omega = np.asarray(kin.velocity) / pl.load_per_motor_rad

    g = control_gains(pl)
    ig = inverse_gamma_from_t(pl.motor)
    # The flux reference of eq. (6) at each torque, clamped (what the drive asks for).
    psi2 = 2.0 * ig.RR * np.abs(per_motor) / (3.0 * ig.pole_pairs * g.slip_frequency_rad_s)
    psi = np.sqrt(np.clip(psi2, g.flux_min_Wb**2, g.flux_max_Wb**2))
    i_d = psi / ig.LM
    i_q = per_motor / (1.5 * ig.pole_pairs * psi)
    current = np.sqrt(i_d**2 + i_q**2)
    copper = 1.5 * (ig.Rs * current**2 + ig.RR * i_q**2)
    power = pl.motor_count * (per_motor * omega + copper)

    rated = pl.motor.rated_torque_Nm
    weights = np.full(t.size, _STEP_S)
    weights[[0, -1]] *= 0.5  # trapezoidal mean over the cycle
    rms = math.sqrt(float(np.sum(weights * per_motor**2) / np.sum(weights)))
    peak = float(np.max(np.abs(per_motor)))
    from motionopt.plant.equivalent_circuit import operating_point
    from motionopt.problem import motor_circuit

    op = operating_point(motor_circuit(pl.motor), pl.motor.rated_voltage_V,
                         pl.motor.rated_frequency_Hz, pl.motor.rated_slip)
    limit_torque = g.torque_limit_Nm / pl.motor_count
    rated_power = pl.motor_count * pl.motor.rated_power_W
    items = (
        SizingItem("holding torque", static_load_torque(pl) / pl.motor_count, rated, rated,
                   "rated torque", "N m"),
        SizingItem("RMS torque over the duty cycle", rms, rated, rated, "rated torque", "N m"),
        SizingItem("peak torque", peak, rated, limit_torque,
                   "the drive's torque limit at rated flux", "N m"),
        SizingItem("peak electrical power", float(np.max(power)), rated_power,
                   rated_power * limit_torque / rated,
                   "rated power times the drive's torque overload", "W"),
        SizingItem("peak current", float(np.max(current)), op.current_A,
                   pl.drive.current_limit_A, "the drive's current limit", "A"),
    )
    method = ("rigid drivetrain along the duty cycle's reference (1 ms samples): inertia, "
              "gravity, guide and drum friction, gear efficiency both ways, motor friction; "
              "dwells at the static load times the drive's torque enable; steady-state "
              "motor currents at the controller's flux; per motor")
    return SizingSummary(items=items, rated_slip=pl.motor.rated_slip,
                         rated_flux_Wb=pl.control.rated_flux_Wb,
                         rated_current_A=op.current_A / math.sqrt(2.0), method=method)
