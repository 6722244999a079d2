"""Winch drivetrain: motor shaft, coupling, gearbox, drum, wire, payload and brake.

The motors and the brake disc sit on one shaft (speed ``wm``); a torsional coupling
(twist ``phi``) drives the gearbox input and, through the ratio ``n``, the drum (gearbox
input speed ``wg``); the drum winds the wire, whose elongation ``e`` carries the dolly
and payload (position ``x`` up, velocity ``v``) on ``falls`` parts of line. The
coupling torque ``T_c`` is the gearbox input torque: fatigue is counted on it.

The holding brake acts on the motor shaft, between the motors and the coupling. In a
dwell the load path is therefore payload, wire, drum, gearbox, coupling, motor shaft and
brake, whether the drive or the brake holds: the gearbox input torque ``T_c`` (the
fatigue signal) carries the static load in every dwell; only the motors' own torque
(``fatigue.torque_signal = "motor"``) drops to zero when the drive hands the load to
the brake (``plant.brake.torque_off_in_dwells``).

The brake is spring-applied friction with an elastic contact (a Dahl model in its
torque): engaged, its torque ``T_b`` (state ``brake_spring``) follows
``dT_b/dt = k_b (wm - |wm| T_b / T_hold)``: a torsional spring ``k_b`` to ground while
it sticks (``|T_b| < T_hold``, zero drift at standstill whatever the load below the
holding torque), saturating at ``T_hold`` when it slips. The contact damping
``c_b = 2 zeta_b sqrt(k_b J_shaft)`` acts on the spring's rate, so it vanishes in
steady slip (the slipping brake dissipates exactly ``T_hold |wm|``). Released, the pads
lift: no torque, and ``T_b`` relaxes to zero. Closing the brake on a shaft at rest
therefore gives no torque step: the brake torque builds only as the shaft turns.

Every expression is written once here and used by both the full and the reduced
plant model (:mod:`motionopt.plant.model`); they work on CasADi SX and on floats.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca

from motionopt.problem import PlantParams

__all__ = [
    "SPEED_EPSILON_RAD_S",
    "VELOCITY_EPSILON_M_S",
    "Smoothing",
    "PLANT_SMOOTHING",
    "SMOOTH_COPY_SMOOTHING",
    "MechState",
    "MechResult",
    "total_inertia_at_motor",
    "shaft_inertia",
    "gear_side_inertia",
    "torsional_mode_rad_s",
    "static_load_torque",
    "wire_stiffness",
    "wire_damping",
    "brake_damping",
    "brake_torque",
    "motor_friction",
    "coupling_torque",
    "gear_loss",
    "gear_loss_capacity",
    "guide_friction",
    "mechanics",
]

#: Speed scale of the smooth Coulomb friction, gear-loss and sign functions [rad/s].
#: A regularised Coulomb friction is a viscous damper of ``F_c / eps`` below ``eps``;
#: the results converge to those of true (sticking) Coulomb friction as ``eps`` -> 0.
#: At this width the case study's residual vibration after a move and its damage change
#: by < 0.3 % when it is halved or doubled (tests/plant/test_friction_regularisation.py;
#: at the earlier 0.01 rad/s, ~1.5 %). The damper it leaves at standstill is stiff but
#: real (overdamped): BDF steps over it. Through that damper alone a stopped, loaded
#: gearbox would creep (time constant ``C / (eps k)``, C the friction's capacity, k the
#: stiffness behind it: 0.65 s in the case study, 2.6 s on the small test hoist, whose
#: damage then moved by 6-9 % with the width); :func:`gear_loss`'s stick term holds it.
#: An elastic-contact (Dahl) gear friction would too, at ~40 % more integrator steps
#: (measured); the stick term adds no state and cost ~11 % (the plant benchmark).
SPEED_EPSILON_RAD_S = 1e-3
#: Velocity scale of the smooth Coulomb guide friction [m/s] (same reasoning).
VELOCITY_EPSILON_M_S = 1e-4
#: Torque scale of the smooth |T_c| in the gear loss [N m]: small against any load (it
#: enlarges the loss capacity by T_eps^2 / (2 |T_c|)); |T_c| passes zero only in slack.
_TORQUE_EPSILON_NM = 0.01
#: Time constant with which a released brake's contact state relaxes to zero [s] (the
#: pads have lifted: the state carries no torque then, only its memory).
BRAKE_RELEASE_TIME_S = 0.05


@dataclass(frozen=True)
class Smoothing:
    """Widths of the smooth sign and |.| functions of the friction and gear-loss terms, and
    whether the gear friction sticks.

    The simulator uses :data:`PLANT_SMOOTHING`; an optimiser may pass wider widths to
    its own copy of the model (curvature ~1/width where a move starts and stops costs a
    Newton-type solver its iterations), and verifies its result on the plant's own.

    Attributes
    ----------
    speed_rad_s : float
        Speed scale of the Coulomb friction and gear-loss sign on the shafts [rad/s].
    velocity_m_s : float
        Velocity scale of the Coulomb guide friction [m/s].
    torque_Nm : float
        Torque scale of the smooth |T_c| of the gear loss [N m].
    gear_stiction : bool
        Whether the gear friction holds a stopped gearbox (:func:`gear_loss`'s stick
        term, on in the simulator). Off in the copies built for gradient-based solvers:
        the term has a kink where the net torque reaches the capacity, and makes a rest
        state statically indeterminate; their moves end in a short settle window, not
        the dwell in which a stopped gearbox would creep.
    """

    speed_rad_s: float
    velocity_m_s: float
    torque_Nm: float
    gear_stiction: bool


#: Wider widths for a smooth copy of the model (the widths before issue 11): what
#: :attr:`motionopt.plant.model.PlantModel.ode` uses for gradient-based solvers.
SMOOTH_COPY_SMOOTHING = Smoothing(1e-2, 1e-3, 1.0, gear_stiction=False)

#: The plant's own smoothing (the simulator's).
PLANT_SMOOTHING = Smoothing(SPEED_EPSILON_RAD_S, VELOCITY_EPSILON_M_S, _TORQUE_EPSILON_NM,
                            gear_stiction=True)


@dataclass(frozen=True)
class MechState:
    """Mechanical state (SX or float): shaft speed [rad/s], coupling twist [rad],
    gearbox input speed [rad/s], wire elongation [m], payload position [m] and
    velocity [m/s]; and the brake's contact torque [N m] (0 by default: a model that
    keeps the brake released throughout need not carry it)."""

    omega_m: Any
    twist: Any
    omega_g: Any
    wire_e: Any
    x: Any
    v: Any
    brake_spring: Any = 0.0


@dataclass(frozen=True)
class MechResult:
    """Time derivatives of :class:`MechState` and the named internal quantities."""

    derivative: MechState
    quantities: dict[str, Any]


def shaft_inertia(plant: PlantParams) -> float:
    """Inertia on the motor shaft: all rotors and the brake disc [kg m^2]."""
    rotors = plant.motor_count * plant.motor.rotor_inertia_kgm2
    return rotors + plant.gearbox.brake_disc_inertia_kgm2


def gear_side_inertia(plant: PlantParams) -> float:
    """Inertia behind the coupling at the gearbox input: input stage + drum/n^2 [kg m^2]."""
    n = plant.gearbox.ratio
    return plant.gearbox.input_inertia_kgm2 + plant.drum.inertia_kgm2 / n**2


def torsional_mode_rad_s(plant: PlantParams) -> float:
    """Natural frequency of the coupling's torsional mode, two masses on it [rad/s].

    ``sqrt(k (J_shaft + J_gear) / (J_shaft J_gear))``: the motor shaft against the gear
    side; the payload hangs on a wire far softer than the coupling and does not take
    part. The highest mechanical mode of the drivetrain (the closed loop shifts it by a
    few %, ``motionopt modes`` computes it exactly).
    """
    j_shaft, j_gear = shaft_inertia(plant), gear_side_inertia(plant)
    return math.sqrt(plant.coupling.stiffness_Nm_per_rad * (j_shaft + j_gear)
                     / (j_shaft * j_gear))


def total_inertia_at_motor(plant: PlantParams) -> float:
    """All inertia referred to the motor shaft, payload included [kg m^2]."""
    k = plant.load_per_motor_rad
    return shaft_inertia(plant) + gear_side_inertia(plant) + plant.payload.mass_kg * k**2


def static_load_torque(plant: PlantParams) -> float:
    """Gravity load at the motor shaft, m g r/(falls n) [N m] (the speed-loop feedforward)."""
    p = plant.payload
    return p.mass_kg * p.gravity_m_s2 * plant.load_per_motor_rad


def wire_stiffness(plant: PlantParams, length_m: Any) -> Any:
    """Line stiffness EA/L [N/m] at paid-out length ``length_m``."""
    return plant.wire.axial_stiffness_N / length_m


def wire_damping(plant: PlantParams, length_m: Any) -> Any:
    """Line damping c_e [N s/m] giving the wire damping ratio to the payload mode.

    The payload sees the stiffness falls^2 EA/L and the damping falls^2 c_e, so
    ``c_e = 2 zeta sqrt(falls^2 EA/L m) / falls^2``.
    """
    f = plant.wire.falls
    k_payload = f * f * wire_stiffness(plant, length_m)
    return 2.0 * plant.wire.damping_ratio * ca.sqrt(k_payload * plant.payload.mass_kg) / (f * f)


def brake_damping(plant: PlantParams) -> float:
    """Contact damping of the engaged brake, ``2 zeta_b sqrt(k_b J_shaft)`` [N m s/rad]."""
    b = plant.brake
    return 2.0 * b.damping_ratio * (b.stiffness_Nm_per_rad * shaft_inertia(plant)) ** 0.5


def brake_torque(plant: PlantParams, omega_m: Any, engaged: Any, spring: Any,
                 smoothing: Smoothing = PLANT_SMOOTHING) -> tuple[Any, Any]:
    """Brake torque on the motor shaft [N m] and the rate of its contact torque [N m/s].

    With the engagement ``b`` in [0, 1] (the fraction of the holding torque the spring
    force provides): ``dT_b/dt = k_b g - (1 - b) T_b / tau``, ``g = b wm - |wm| T_b /
    T_hold``, and the shaft feels ``b T_b + c_b g``. Engaged (``b = 1``) that is Dahl's
    model: a spring ``k_b`` to ground while it sticks, saturating at ``T_hold`` as it
    slips; in between it holds ``b T_hold``. ``|wm|`` is exact (continuous, with a kink
    at 0: a smooth |.| would let a slowly turning contact hold more than its capacity,
    ``T_hold sqrt(w^2 + eps^2)/|w|``); it is 0 at standstill, so a stuck brake neither
    creeps nor relaxes its torque. Released (``b = 0``): no torque, the contact state
    relaxing in :data:`BRAKE_RELEASE_TIME_S`. Its dissipation ``T_brake wm - T_b
    dT_b/dt / k_b`` is >= 0 while ``|T_b| <= b T_hold``.

    Parameters
    ----------
    plant : PlantParams
    omega_m : scalar
        Shaft speed [rad/s].
    engaged : scalar
        Brake engagement, 1 closed, 0 open (continuous while it actuates).
    spring : scalar
        Contact torque state ``T_b`` [N m].
    smoothing : Smoothing
        Unused (the brake model has no width); kept for a uniform signature.
    """
    b = plant.brake
    g = engaged * omega_m - ca.fabs(omega_m) * spring / b.holding_torque_Nm
    d_spring = (b.stiffness_Nm_per_rad * g
                - (1.0 - engaged) * spring / BRAKE_RELEASE_TIME_S)
    torque = engaged * spring + brake_damping(plant) * g
    return torque, d_spring


def motor_friction(plant: PlantParams, omega_m: Any,
                   smoothing: Smoothing = PLANT_SMOOTHING) -> Any:
    """Friction torque of all motors together [N m] (smooth Coulomb + viscous)."""
    m = plant.motor
    per_motor = m.coulomb_friction_Nm * ca.tanh(omega_m / smoothing.speed_rad_s)
    return plant.motor_count * (per_motor + m.viscous_friction_Nms_per_rad * omega_m)


def coupling_torque(plant: PlantParams, twist: Any, omega_m: Any, omega_g: Any) -> Any:
    """Gearbox input torque T_c = k phi + c (wm - wg) [N m]."""
    c = plant.coupling
    return c.stiffness_Nm_per_rad * twist + c.damping_Nms_per_rad * (omega_m - omega_g)


def gear_loss_capacity(plant: PlantParams, t_c: Any, omega_g: Any,
                       smoothing: Smoothing = PLANT_SMOOTHING) -> Any:
    """Magnitude of the load-dependent gear loss torque at the gearbox input [N m].

    Power flowing from the motor to the load (``T_c wg > 0``, hoisting) loses ``1 - eta``
    of the input power: ``(1 - eta) |T_c|``. Power flowing back from the load (lowering,
    braking) loses ``1 - eta`` of the power the load delivers, so the motor side
    receives ``eta`` of it: ``(1/eta - 1) |T_c|`` in terms of the input torque. The two
    are blended by a smooth sign of the power flow, ``tanh(T_c/T_eps) tanh(wg/w_eps)``.
    """
    eta = plant.gearbox.efficiency
    abs_tc = ca.sqrt(t_c * t_c + smoothing.torque_Nm**2)
    flow = ca.tanh(t_c / smoothing.torque_Nm) * ca.tanh(omega_g / smoothing.speed_rad_s)
    factor = 0.5 * (1.0 + 1.0 / eta) + 0.5 * (1.0 - 1.0 / eta) * flow
    return (1.0 - eta) * factor * abs_tc


def gear_loss(plant: PlantParams, t_c: Any, omega_g: Any, t_load: Any,
              smoothing: Smoothing = PLANT_SMOOTHING) -> Any:
    """Gear loss torque at the gearbox input [N m]: regularised Coulomb friction that sticks.

    Slipping (``|wg| >> w_eps``) it is :func:`gear_loss_capacity` ``C`` times
    ``s = tanh(wg / w_eps)``: it opposes the gearbox speed. A regularised Coulomb
    friction alone is a damper ``C / w_eps`` at standstill, through which a stopped,
    loaded gearbox creeps: the torque its static friction should hold relaxes with the
    time constant ``C / (w_eps k)`` (``k`` the stiffness behind it), and a result then
    depends on the width wherever a dwell of that length follows (the small test hoist:
    2.6 s, its damage moved by 6-9 % for half or double the width).

    With ``smoothing.gear_stiction`` a stick term removes the creep, after Karnopp
    (J. Dyn. Sys., Meas., Control 107, 1985): near standstill the friction balances the
    net torque on the gear side, ``u = T_c - T_load``, up to its capacity, so a stuck
    gearbox does not accelerate. With ``q = (1 - s^2) clip(u / C, -1, 1)`` the loss is
    ``C (s + q) / (1 + s q)``, the tanh addition formula ``C tanh(atanh s + atanh q)``:
    it is ``u`` at ``wg = 0`` (``|u| <= C``), tends to ``C sign(wg)`` as the gearbox
    slips, and never exceeds ``C`` (a gearbox breaks away once ``|u| > C``). The stuck
    gearbox's speed decays through the damper in ``J_gear w_eps / C`` (milliseconds).
    Near standstill its power ``loss * wg`` may be slightly negative (the stick term
    balancing a load against the creep); the energy balance counts it as it is.

    Parameters
    ----------
    plant : PlantParams
    t_c : scalar
        Gearbox input (coupling) torque [N m].
    omega_g : scalar
        Gearbox input speed [rad/s].
    t_load : scalar
        The drum's torque at the gearbox input [N m] (wire tension and drum friction).
    smoothing : Smoothing
        Widths, and whether the stick term is on.
    """
    sign_w = ca.tanh(omega_g / smoothing.speed_rad_s)
    cap = gear_loss_capacity(plant, t_c, omega_g, smoothing)
    if not smoothing.gear_stiction:
        return cap * sign_w
    q = ca.fmin(ca.fmax((t_c - t_load) / cap, -1.0), 1.0) * (1.0 - sign_w * sign_w)
    return cap * (sign_w + q) / (1.0 + sign_w * q)


def guide_friction(plant: PlantParams, v: Any, smoothing: Smoothing = PLANT_SMOOTHING) -> Any:
    """Guide friction force on the dolly [N] (smooth Coulomb + viscous)."""
    p = plant.payload
    coulomb = p.guide_coulomb_friction_N * ca.tanh(v / smoothing.velocity_m_s)
    return coulomb + p.guide_viscous_friction_Ns_per_m * v


def mechanics(plant: PlantParams, s: MechState, torque_em: Any, brake: Any,
              smoothing: Smoothing = PLANT_SMOOTHING) -> MechResult:
    """Right-hand side of the drivetrain and its named quantities.

    Parameters
    ----------
    plant : PlantParams
    s : MechState
    torque_em : scalar
        Sum of the motors' electromagnetic torques [N m].
    brake : scalar
        Brake engagement, 1 closed, 0 open (continuous while the brake actuates).
    smoothing : Smoothing
        Widths of the smooth friction terms (the plant's own by default).

    Returns
    -------
    MechResult
        Derivatives (``brake_spring`` included) and quantities: torques [N m], forces
        [N], powers [W], energies [J]. ``power_loss_brake_W`` is the brake's
        dissipation: its power ``T_brake wm`` less the rate of its contact energy
        ``T_b^2 / (2 k_b)`` (stored in ``energy_mechanical_J``).
    """
    n, r = plant.gearbox.ratio, plant.drum.radius_m
    falls = plant.wire.falls
    m, g = plant.payload.mass_kg, plant.payload.gravity_m_s2
    j_shaft, j_gear = shaft_inertia(plant), gear_side_inertia(plant)

    length = plant.wire.paid_out_length_m(s.x)
    k_w, c_w = wire_stiffness(plant, length), wire_damping(plant, length)
    e_dot = (r / n) * s.omega_g - falls * s.v
    tension = k_w * s.wire_e + c_w * e_dot

    t_c = coupling_torque(plant, s.twist, s.omega_m, s.omega_g)
    t_brake, d_spring = brake_torque(plant, s.omega_m, brake, s.brake_spring, smoothing)
    t_fric = motor_friction(plant, s.omega_m, smoothing)
    drum_visc = plant.drum.viscous_friction_Nms_per_rad * s.omega_g / n
    t_drum = (tension * r + drum_visc) / n
    t_loss = gear_loss(plant, t_c, s.omega_g, t_drum, smoothing)
    f_guide = guide_friction(plant, s.v, smoothing)

    d_omega_m = (torque_em - t_c - t_fric - t_brake) / j_shaft
    d_omega_g = (t_c - t_loss - t_drum) / j_gear
    accel = (falls * tension - m * g - f_guide) / m
    deriv = MechState(
        omega_m=d_omega_m,
        twist=s.omega_m - s.omega_g,
        omega_g=d_omega_g,
        wire_e=e_dot,
        x=s.v,
        v=accel,
        brake_spring=d_spring,
    )
    k_c = plant.coupling.stiffness_Nm_per_rad
    rel = s.omega_m - s.omega_g
    q = {
        "acceleration_m_s2": accel,
        "torque_gearbox_input_Nm": t_c,
        "brake_torque_Nm": t_brake,
        "wire_tension_N": tension,
        "wire_length_m": length,
        "power_loss_friction_W": t_fric * s.omega_m + drum_visc * s.omega_g / n + f_guide * s.v,
        "power_loss_brake_W": t_brake * s.omega_m
        - s.brake_spring * d_spring / plant.brake.stiffness_Nm_per_rad,
        "power_loss_gear_W": t_loss * s.omega_g,
        "power_loss_damping_W": plant.coupling.damping_Nms_per_rad * rel * rel + c_w * e_dot**2,
        # EA e^2/(2L) changes with L as wire is paid out: the strain energy carried on or
        # off the drum. Tiny (watts), but needed to close the balance exactly.
        "power_wire_spooling_W": (plant.wire.axial_stiffness_N * s.wire_e**2 / (2.0 * length**2))
        * (-falls * s.v),
        "energy_mechanical_J": 0.5 * j_shaft * s.omega_m**2
        + 0.5 * j_gear * s.omega_g**2
        + 0.5 * k_c * s.twist**2
        + 0.5 * k_w * s.wire_e**2
        + 0.5 * m * s.v**2
        + m * g * s.x
        + 0.5 * s.brake_spring**2 / plant.brake.stiffness_Nm_per_rad,
    }
    return MechResult(derivative=deriv, quantities=q)
