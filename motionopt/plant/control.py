"""Direct field-oriented control, rotor-flux observer and inverter (PAPER.md section 3).

Structure (the paper's Fig. 3, master-follower for several motors on one shaft):

- an optional outer P position loop on the motor encoder (``position_gain_per_s``,
  0 = off): it adds ``K_p (x_ref - x_encoder)`` to the speed reference. The encoder
  measures the motor shaft, so the loop corrects the rope paid out, not the wire's
  stretch (which it cannot see);
- one speed PI on the motor speed (bandwidth tuning ``kp = 2 zeta w0 J``,
  ``ki = w0^2 J`` on the total inertia at the motor shaft) plus the static
  load-torque feedforward and the inertia (acceleration) feedforward; its torque
  reference is clamped smoothly to what the current limit allows, scaled by the drive's
  torque enable (the brake sequence's torque ramps) and split equally: every drive
  follows the master's torque reference;
- per drive: flux reference from the torque reference (eq. 6, consistent form),
  flux PI on the observed flux magnitude giving i_d, i_q from the torque, current PI
  in the observed-flux frame with back-EMF and cross-coupling feedforward (internal
  model tuning: closed current loop ``alpha_c/(s + alpha_c)``), an average-value
  inverter with a smooth radial voltage limit ``|u| <= U_dc/sqrt(3)``;
- a reduced-order rotor-flux observer in rotor coordinates (eqs 7-9) with gain
  ``k = (alpha - sigma)/(alpha - j wr)``: with exact parameters and current derivative
  the estimation error obeys ``de/dt = -sigma e`` (derivation in
  :func:`observer_derivatives`).

All functions are pure and work on CasADi SX (and on floats where CasADi allows).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca

from motionopt.errors import ParameterError
from motionopt.plant import vectors as cv
from motionopt.plant.drivetrain import static_load_torque, total_inertia_at_motor
from motionopt.plant.motor import (
    InverseGamma,
    critical_slip_frequency,
    inverse_gamma_from_t,
    rated_slip_frequency,
)
from motionopt.problem import PlantParams

__all__ = [
    "CURRENT_PRIORITY_FRACTION",
    "ControlGains",
    "control_gains",
    "smooth_clamp",
    "smooth_between",
    "windup_excess",
    "torque_capability",
    "speed_controller",
    "flux_reference",
    "current_references",
    "current_controller",
    "voltage_limit",
    "observer_derivatives",
]

#: Share of the current limit the flux-producing current may take (priority to i_d);
#: the rest of the current circle is left for torque.
CURRENT_PRIORITY_FRACTION = 0.9
#: Sharpness of the smooth clamps: x / (1 + (x/L)^(2k))^(1/(2k)). 2k = 12 keeps the
#: clamp within 0.1 % of the identity below 60 % of the limit.
_CLAMP_HALF_ORDER = 6
#: The voltage limit is sharper (2k = 20): the drive runs near 85 % of it at top speed.
_VOLTAGE_HALF_ORDER = 10


@dataclass(frozen=True)
class ControlGains:
    """Gains and limits of the DFOC, derived once from the plant parameters.

    Attributes
    ----------
    speed_kp, speed_ki : float
        Speed PI [N m s/rad], [N m/rad].
    torque_feedforward_Nm : float
        Static load torque fed forward (0 when disabled) [N m].
    inertia_feedforward_kgm2 : float
        ``gain * J_total``: the acceleration feedforward's torque per motor-shaft angular
        acceleration of the reference [kg m^2] (0 when disabled).
    position_kp_per_s : float
        Gain of the outer P position loop [1/s] (0: no position loop).
    torque_limit_Nm : float
        Largest total torque reference the current limit allows at rated flux [N m].
    flux_kp, flux_ki : float
        Flux PI [A/Wb], [A/(Wb s)].
    current_kp, current_ki : float
        Current PI [V/A], [V/(A s)].
    slip_frequency_rad_s : float
        Slip w2 of the flux reference (eq. 6) [rad/s].
    flux_min_Wb, flux_max_Wb : float
        Clamp of the flux reference [Wb].
    current_limit_A, voltage_limit_V : float
        Drive limits (space-vector amplitudes) [A], [V].
    observer_rate : float
        sigma, decay rate of the observer error [1/s].
    filter_time_s : float
        Time constant of the current-derivative filter [s].
    current_bandwidth_rad_s : float
        alpha_c [rad/s].
    motor_count : int
        Drives sharing the torque reference (master-follower).
    """

    speed_kp: float
    speed_ki: float
    torque_feedforward_Nm: float
    inertia_feedforward_kgm2: float
    position_kp_per_s: float
    torque_limit_Nm: float
    flux_kp: float
    flux_ki: float
    current_kp: float
    current_ki: float
    slip_frequency_rad_s: float
    flux_min_Wb: float
    flux_max_Wb: float
    current_limit_A: float
    voltage_limit_V: float
    observer_rate: float
    filter_time_s: float
    current_bandwidth_rad_s: float
    motor_count: int


def control_gains(plant: PlantParams) -> ControlGains:
    """Tune the DFOC from the plant parameters (rules in the module docstring).

    Raises
    ------
    ParameterError
        If the current limit cannot even magnetise the motor at rated flux.
    """
    c = plant.control
    ig = inverse_gamma_from_t(plant.motor)
    j_total = total_inertia_at_motor(plant)
    w0, zeta = c.speed_bandwidth_rad_s, c.speed_damping_ratio
    i_lim = plant.drive.current_limit_A
    i_mag = c.rated_flux_Wb / ig.LM
    if not i_mag < CURRENT_PRIORITY_FRACTION * i_lim:
        raise ParameterError(
            f"magnetising current {i_mag:.1f} A at rated flux: expected below "
            f"{CURRENT_PRIORITY_FRACTION} x current limit = {CURRENT_PRIORITY_FRACTION * i_lim:g} A"
        )
    torque_limit = (
        plant.motor_count * 1.5 * ig.pole_pairs * c.rated_flux_Wb * math.sqrt(i_lim**2 - i_mag**2)
    )
    if c.flux_slip == "rated":
        slip = rated_slip_frequency(plant.motor)
    else:
        slip = critical_slip_frequency(ig)
    wf, ac = c.flux_bandwidth_rad_s, c.current_bandwidth_rad_s
    return ControlGains(
        speed_kp=2.0 * zeta * w0 * j_total,
        speed_ki=w0 * w0 * j_total,
        torque_feedforward_Nm=static_load_torque(plant) if c.load_torque_feedforward else 0.0,
        inertia_feedforward_kgm2=c.acceleration_feedforward_gain * j_total,
        position_kp_per_s=c.position_gain_per_s,
        torque_limit_Nm=torque_limit,
        flux_kp=wf / ig.RR,
        flux_ki=wf * ig.alpha / ig.RR,
        current_kp=ac * ig.Lsig,
        current_ki=ac * (ig.Rs + ig.RR),
        slip_frequency_rad_s=slip,
        flux_min_Wb=c.min_flux_fraction * c.rated_flux_Wb,
        flux_max_Wb=c.rated_flux_Wb,
        current_limit_A=i_lim,
        voltage_limit_V=plant.drive.max_voltage_V,
        observer_rate=c.observer_rate_factor * ig.alpha,
        filter_time_s=c.current_derivative_filter_s,
        current_bandwidth_rad_s=ac,
        motor_count=plant.motor_count,
    )


def smooth_clamp(x: Any, limit: Any, half_order: int = _CLAMP_HALF_ORDER) -> Any:
    """Smooth symmetric saturation of ``x`` to ``[-limit, limit]``.

    ``x / (1 + (x/limit)^(2k))^(1/(2k))``: the identity for |x| << limit, ``±limit``
    for |x| >> limit, infinitely differentiable (IPOPT and cvodes need smooth models).
    """
    ratio2 = (x / limit) ** 2
    return x / (1.0 + ratio2**half_order) ** (0.5 / half_order)


def windup_excess(deviation: Any, width: Any) -> Any:
    """The part of a limiter's cut ``deviation`` that anti-windup should feed back.

    A smooth clamp cuts a little even far below its limit; feeding that back would
    leave a tiny steady-state error (a creeping load at rest). ``d^3/(d^2 + w^2)`` is
    ~0 for |d| << w and ~d for |d| >> w.
    """
    return deviation**3 / (deviation**2 + width**2)


def smooth_between(x: Any, low: float, high: float, width: float) -> Any:
    """Smooth clamp of ``x`` to ``[low, high]`` by two soft max/min of width ``width``."""
    above = 0.5 * (x + low + ca.sqrt((x - low) ** 2 + width**2))
    return 0.5 * (above + high - ca.sqrt((above - high) ** 2 + width**2))


def torque_capability(g: ControlGains, ig: InverseGamma, psi: Any) -> Any:
    """Largest total torque the current limit allows at rotor flux ``psi`` [N m].

    ``n 3/2 p psi sqrt(I_lim^2 - i_d^2)`` with ``i_d = psi/LM`` (steady state), the
    flux current capped like :func:`current_references` does (priority to i_d).
    """
    i_d = smooth_clamp(psi / ig.LM, CURRENT_PRIORITY_FRACTION * g.current_limit_A)
    i_q = ca.sqrt(g.current_limit_A**2 - i_d**2)
    return g.motor_count * 1.5 * ig.pole_pairs * psi * i_q


def speed_controller(
    g: ControlGains,
    ig: InverseGamma,
    omega_ref: Any,
    omega_m: Any,
    z_speed: Any,
    alpha_ref: Any = 0.0,
    *,
    position_error_rad: Any = 0.0,
    torque_enable: Any = 1.0,
) -> tuple[Any, Any, Any, Any]:
    """Position P loop, speed PI with load and inertia feedforward, torque limit, anti-windup.

    The speed reference is ``w_ref + K_p e_pos`` (``e_pos`` the position error in motor
    radians, as the drive's encoder measures it; ``K_p = 0`` leaves the speed loop
    alone). The torque demand is ``kp (w_ref' - wm) + ki z + T_load + J_ff alpha_ref``:
    the static load torque (hoist "torque memory") and the inertia feedforward
    ``J_ff = gain * J_total`` times the reference's angular acceleration, so that the PI
    only corrects what the feedforward does not predict (without it the loop lags a
    ramp by ``2 zeta / w0`` seconds of the reference's speed).

    The limit is what the current limit allows at the flux the demand calls for (eq. 6
    of the unclamped demand): at rated flux the rated-flux capability, lower when the
    flux reference is lower (e.g. ``flux_slip = "critical"``). The drive's torque enable
    ``e`` (1 in operation, 0 with the drive torque-free while the brake holds, ramping
    in between) scales the limited torque; the integrator runs at the same rate, so it
    holds its value (the torque memory) while the drive is off.

    Parameters
    ----------
    g : ControlGains
    ig : InverseGamma
    omega_ref, omega_m : scalar
        Reference and measured motor speed [rad/s].
    z_speed : scalar
        Integrator state, the integral of the speed error [rad].
    alpha_ref : scalar
        Reference angular acceleration of the motor shaft [rad/s^2].
    position_error_rad : scalar
        Reference minus encoder position, in motor-shaft radians [rad] (keyword; 0: no
        position correction).
    torque_enable : scalar
        The drive's torque enable in [0, 1] (keyword; 1: always on, today's drive).

    Returns
    -------
    tuple
        (total torque reference after the limit and the enable [N m], d z_speed/dt
        [rad/s], unclamped torque demand [N m], the limit [N m]).
    """
    error = omega_ref + g.position_kp_per_s * position_error_rad - omega_m
    raw = (g.speed_kp * error + g.speed_ki * z_speed + g.torque_feedforward_Nm
           + g.inertia_feedforward_kgm2 * alpha_ref)
    limit = torque_capability(g, ig, flux_reference(g, ig, raw / g.motor_count))
    torque = smooth_clamp(raw, limit)
    dz = error + windup_excess(torque - raw, 0.01 * g.torque_limit_Nm) / g.speed_kp
    return torque_enable * torque, torque_enable * dz, raw, limit


#: Width of the smooth ``|T|`` in the flux reference, as a fraction of a motor's torque
#: limit: scale-free, so that one motor of twice the size runs as two (a fixed 1 N m
#: moved a 2.2 kW motor's low-torque flux reference by ~3 %).
FLUX_TORQUE_WIDTH_FRACTION = 1e-3


def flux_torque_width(g: ControlGains) -> float:
    """Width of the smooth ``|T|`` of :func:`flux_reference` for one motor [N m]."""
    return FLUX_TORQUE_WIDTH_FRACTION * g.torque_limit_Nm / g.motor_count


def flux_reference(g: ControlGains, ig: InverseGamma, torque_motor: Any) -> Any:
    """Rotor-flux reference of eq. (6), ``|psi|^2 = 2 RR |T| / (3 p w2)``, clamped [Wb]."""
    abs_t = ca.sqrt(torque_motor**2 + flux_torque_width(g) ** 2)
    psi2 = 2.0 * ig.RR * abs_t / (3.0 * ig.pole_pairs * g.slip_frequency_rad_s)
    width = 0.01 * g.flux_max_Wb**2
    return ca.sqrt(smooth_between(psi2, g.flux_min_Wb**2, g.flux_max_Wb**2, width))


def current_references(
    g: ControlGains,
    ig: InverseGamma,
    psi_ref: Any,
    psi_hat_abs: Any,
    z_flux: Any,
    torque_motor: Any,
) -> tuple[Any, Any, Any]:
    """Flux PI and torque-producing current, limited with priority to i_d.

    Returns
    -------
    tuple
        (i_d reference [A], i_q reference [A], d z_flux/dt [Wb]).
    """
    err = psi_ref - psi_hat_abs
    id_raw = psi_ref / ig.LM + g.flux_kp * err + g.flux_ki * z_flux
    id_ref = smooth_clamp(id_raw, CURRENT_PRIORITY_FRACTION * g.current_limit_A)
    iq_raw = torque_motor / (1.5 * ig.pole_pairs * psi_hat_abs)
    iq_max = ca.sqrt(g.current_limit_A**2 - id_ref**2)
    iq_ref = smooth_clamp(iq_raw, iq_max)
    # Anti-windup: stop integrating the part of the demand the limit cut off.
    dz = err + windup_excess(id_ref - id_raw, 0.01 * g.current_limit_A) / g.flux_kp
    return id_ref, iq_ref, dz


def current_controller(
    g: ControlGains,
    ig: InverseGamma,
    i_ref: cv.Vec,
    i_dq: cv.Vec,
    z_i: cv.Vec,
    psi_hat_abs: Any,
    wr: Any,
) -> cv.Vec:
    """Current PI in the observed-flux frame with model feedforward [V].

    In that frame (flux on the d axis, turning at the slip estimate
    ``w2 = RR i_q/|psi|`` relative to the rotor) the stator equation is
    ``Lsig di/dt = u - (Rs+RR) i + (alpha - j wr) |psi| - j (wr + w2) Lsig i``;
    feeding the last two terms forward leaves ``Lsig di/dt = u' - (Rs+RR) i``, which
    the PI ``alpha_c (Lsig + (Rs+RR)/s)`` turns into ``alpha_c/(s + alpha_c)``.
    """
    e = cv.sub(i_ref, i_dq)
    slip = ig.RR * i_dq[1] / psi_hat_abs
    emf = cv.scale(-1.0, cv.mul((ig.alpha, -wr), (psi_hat_abs, 0.0)))
    cross_term = cv.times_j((wr + slip) * ig.Lsig, i_dq)
    pi = cv.add(cv.scale(g.current_kp, e), cv.scale(g.current_ki, z_i))
    return cv.add(pi, cv.add(emf, cross_term))


def voltage_limit(g: ControlGains, u_cmd: cv.Vec) -> tuple[cv.Vec, Any]:
    """Average-value inverter: smooth radial limit of the voltage vector.

    Returns
    -------
    tuple
        (applied voltage vector [V], |u_cmd| / U_max: > 1 means saturated).
    """
    ratio2 = cv.abs2(u_cmd) / g.voltage_limit_V**2
    factor = 1.0 / (1.0 + ratio2**_VOLTAGE_HALF_ORDER) ** (0.5 / _VOLTAGE_HALF_ORDER)
    return cv.scale(factor, u_cmd), ca.sqrt(ratio2)


def observer_derivatives(
    g: ControlGains,
    ig: InverseGamma,
    u: cv.Vec,
    i: cv.Vec,
    i_filt: cv.Vec,
    psi_hat: cv.Vec,
    wr: Any,
) -> tuple[cv.Vec, cv.Vec]:
    """Reduced-order rotor-flux observer in rotor coordinates (eqs 7-9).

    The filter state ``i_f`` gives the current derivative ``D = (i - i_f)/tau_f``. The
    stator equation with model parameters gives the voltage the estimate implies,
    ``u_hat = (Rs+RR) i + Lsig (D + j wr i) - (alpha - j wr) psi_hat``, and

        dpsi_hat/dt = RR i - alpha psi_hat + k (u - u_hat),  k = (alpha - sigma)/(alpha - j wr).

    Why it converges: with exact D, ``u - u_hat = -(alpha - j wr)(psi - psi_hat)``, so
    the error ``e = psi - psi_hat`` obeys ``de/dt = -alpha e + k (alpha - j wr) e
    = -sigma e`` at any speed (k is bounded: ``|k| <= |alpha - sigma|/alpha``).

    Returns
    -------
    tuple
        (d psi_hat/dt [Wb/s], d i_f/dt [A/s]).
    """
    a = ig.alpha
    d_i = cv.scale(1.0 / g.filter_time_s, cv.sub(i, i_filt))
    u_hat = cv.add(
        cv.scale(ig.Rs + ig.RR, i),
        cv.sub(
            cv.scale(ig.Lsig, cv.add(d_i, cv.times_j(wr, i))),
            cv.mul((a, -wr), psi_hat),
        ),
    )
    gain = cv.div((a - g.observer_rate, 0.0), (a, -wr))
    correction = cv.mul(gain, cv.sub(u, u_hat))
    d_psi_hat = cv.add(cv.sub(cv.scale(ig.RR, i), cv.scale(a, psi_hat)), correction)
    return d_psi_hat, d_i
