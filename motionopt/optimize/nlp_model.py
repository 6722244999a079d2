"""The plant model inside the optimiser's NLP: eight states, composed from the plant.

Why a model of its own
----------------------
The full plant (39 states for two motors: currents, observed fluxes, current PIs, the
coupling's 38 Hz torsional mode) does not converge inside a simultaneous NLP, and the
reduced plant drops the flux loop, whose lag moves the end of the move measurably
(``OPTIMAL_CONTROL.md``). This model keeps what shapes a move on the 0.1-1 s scale and
drops what does not:

- the drivetrain with a *rigid* coupling (one shaft speed; the coupling torque, the
  gearbox input torque that fatigue is counted on, is what keeps the motor side and the
  gear side at the same acceleration), the elastic wire with gravity, guide and drum
  friction: :func:`motionopt.plant.drivetrain.mechanics`, with the NLP's own friction
  widths (:func:`nlp_smoothing`);
- the position P loop (when the problem has one: the encoder position ``x_encoder`` is
  the motor angle referred to the payload, with a rigid coupling the integral of the
  shaft speed), the speed PI with its load and inertia feedforwards, torque limit,
  anti-windup and the drive's torque enable:
  :func:`motionopt.plant.control.speed_controller`. The inertia feedforward takes the
  reference's acceleration directly: the plant filters it at the current-loop bandwidth
  (~1e3 rad/s) to keep the torque reference continuous where a law's acceleration
  jumps, and the NLP's reference acceleration is continuous (piecewise-linear);
- the DFOC flux loop: eq. (6) flux reference, flux PI and the rotor-flux magnitude
  ``dpsi/dt = RR i_d - alpha psi`` (:func:`~motionopt.plant.control.flux_reference`,
  :func:`~motionopt.plant.control.current_references`,
  :func:`~motionopt.plant.motor.motor_derivatives`);
- an ideal current loop (its bandwidth, ~1.3e3 rad/s in the case study, is far above
  the wire mode) and an exact flux observer: the currents are their references, so the
  torque is :func:`~motionopt.plant.motor.electromagnetic_torque` of those, and the
  voltage is the steady-state voltage of the motor equations at that current.

Identical motors share one torque reference (master-follower), so one motor's flux loop
stands for all of them. States: ``omega_m, wire_e, x, v, z_speed, psi, z_flux,
x_encoder``; the reference ``(x_ref, v_ref, a_ref)``, the brake's engagement and the
drive's torque enable are inputs, as in the plant's own
:class:`~motionopt.plant.model.PlantModel`, which this model is an instance of: the
project's simulator (:func:`motionopt.plant.simulate.integrate_model`) integrates it,
and the tests compare the NLP's transcription against that.

Nothing here re-derives an equation of the plant: when the plant's building blocks
change (a position loop in the speed controller, another brake or gear-loss law), the
NLP follows.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from motionopt.errors import SimulationError
from motionopt.plant import vectors as cv
from motionopt.plant.control import (
    control_gains,
    current_references,
    flux_reference,
    speed_controller,
    voltage_limit,
)
from motionopt.plant.drivetrain import MechState, Smoothing, mechanics
from motionopt.plant.model import PlantModel, build_model
from motionopt.plant.motor import electromagnetic_torque, inverse_gamma_from_t, motor_derivatives

__all__ = ["STATE_NAMES", "OUTPUT_NAMES", "NlpModel", "build_nlp_model", "nlp_smoothing",
           "SMOOTHING_SPEED_FRACTION", "SMOOTHING_TORQUE_FRACTION"]

#: States of the NLP model, in order (the plant's names and units).
STATE_NAMES: tuple[str, ...] = ("omega_m", "wire_e", "x", "v", "z_speed", "psi", "z_flux",
                                 "x_encoder")

#: Outputs of the NLP model (the plant's names where the plant has them).
OUTPUT_NAMES: tuple[str, ...] = (
    "current_A", "voltage_limit_ratio", "torque_limit_ratio", "motor_speed_rad_s",
    "torque_gearbox_input_Nm", "wire_tension_N", "acceleration_m_s2", "torque_em_Nm",
    "position_m", "velocity_m_s", "flux_Wb",
)

#: Default Coulomb-friction speed widths of the NLP, as a share of the motor speed limit
#: (``[optimize] max_motor_speed_rad_s``) and of the payload speed it corresponds to. The
#: plant's own widths (0.01 rad/s, 1 mm/s) put a curvature of 1e4-1e6 where a move starts
#: and stops, which costs IPOPT 130-275 iterations; at 1 % of the speed range it converges
#: in 40-60 and the verification on the plant's own friction absorbs the difference.
SMOOTHING_SPEED_FRACTION = 0.01
#: Default width of the smooth |T_c| of the gear loss, as a share of the gearbox torque
#: limit (only its sign matters, and only where the torque crosses zero).
SMOOTHING_TORQUE_FRACTION = 0.001

#: Newton steps that solve the rigid coupling's torque balance (the gear loss makes it
#: implicit in ``|T_c|``). The balance is affine but for the smooth |.|, whose slope is
#: (1 - eta) of the rest: from 0, one step is within (1 - eta) of the answer, the second
#: within 5e-9 of it relative to the shaft's acceleration (worst of 2000 random states;
#: a third step, 1e-13, costs 17 % more instructions; a test checks the residual).
_COUPLING_NEWTON_STEPS = 2


def nlp_smoothing(problem: Any) -> Smoothing:
    """The friction and gear-loss widths used inside the NLP (only there).

    ``[optimize] nlp_friction_speed_rad_s``, ``nlp_friction_velocity_m_s`` and
    ``nlp_gear_loss_torque_Nm`` where the problem sets them, else
    :data:`SMOOTHING_SPEED_FRACTION` of the motor speed limit (and of the payload speed
    it gives) and :data:`SMOOTHING_TORQUE_FRACTION` of the gearbox torque limit.
    """
    o = problem.optimize
    speed = o.max_motor_speed_rad_s
    defaults = (SMOOTHING_SPEED_FRACTION * speed,
                SMOOTHING_SPEED_FRACTION * speed * problem.plant.load_per_motor_rad,
                SMOOTHING_TORQUE_FRACTION * o.max_gearbox_torque_Nm)
    given = (o.nlp_friction_speed_rad_s, o.nlp_friction_velocity_m_s, o.nlp_gear_loss_torque_Nm)
    values = [d if g is None else float(g) for g, d in zip(given, defaults, strict=True)]
    return Smoothing(*values, gear_stiction=False)


@dataclass(frozen=True)
class NlpModel:
    """The NLP's plant model and what the transcription needs of it.

    Attributes
    ----------
    plant_model : PlantModel
        ``ode(x, ref, brake)`` and ``outputs(x, ref, brake)`` (:data:`OUTPUT_NAMES`),
        kind ``"nlp"``.
    payload_jerk : casadi.Function
        ``payload_jerk(x, ref, brake) -> d(acceleration)/dt`` [m/s^3] along the
        trajectory (the payload acceleration is a function of the mechanical states, so
        its rate is its gradient times ``xdot``).
    smoothing : Smoothing
        The friction widths the model was built with.
    """

    plant_model: PlantModel
    payload_jerk: ca.Function
    smoothing: Smoothing

    @property
    def nx(self) -> int:
        """Number of states."""
        return len(STATE_NAMES)

    def rest_state(self, position_m: float) -> np.ndarray:
        """The rest state holding the load at ``position_m``, brake released.

        Newton on ``xdot = 0`` (position pinned) from the full plant's rest state mapped
        onto these states (same physics, so it starts within a few percent).

        Raises
        ------
        SimulationError
            If Newton does not converge.
        """
        return _rest_state(self, float(position_m)).copy()


def build_nlp_model(problem: Any) -> NlpModel:
    """The NLP model of ``problem``'s plant with the NLP's smoothing (cached)."""
    return _build(problem.plant, nlp_smoothing(problem))


@functools.lru_cache(maxsize=16)
def _build(plant: Any, smoothing: Smoothing) -> NlpModel:
    g = control_gains(plant)
    ig = inverse_gamma_from_t(plant.motor)
    k = plant.load_per_motor_rad
    count = plant.motor_count
    x = ca.SX.sym("x", len(STATE_NAMES))
    ref = ca.SX.sym("ref", 3)
    brake = ca.SX.sym("brake", 1)
    drive = ca.SX.sym("drive", 1)
    omega, wire_e, pos, vel, z_speed, psi, z_flux, x_enc = (x[i]
                                                           for i in range(len(STATE_NAMES)))

    # As in the plant: the position loop works while the brake is open.
    position_error = (1.0 - brake) * (ref[0] - x_enc) / k
    torque_ref, dz_speed, raw, limit = speed_controller(
        g, ig, ref[1] / k, omega, z_speed, ref[2] / k, position_error_rad=position_error,
        torque_enable=drive)
    torque_motor = torque_ref / count
    psi_ref = flux_reference(g, ig, torque_motor)
    # Ideal current loop and observer: the currents are the references computed on the
    # true flux magnitude, in the flux frame (flux on the d axis).
    id_ref, iq_ref, dz_flux = current_references(g, ig, psi_ref, psi, z_flux, torque_motor)
    i_dq, psi_dq = (id_ref, iq_ref), (psi, 0.0)
    torque_em = count * electromagnetic_torque(ig, i_dq, psi_dq)
    wr = ig.pole_pairs * omega
    di_open, dpsi = motor_derivatives(ig, (0.0, 0.0), i_dq, psi_dq, wr)
    # The voltage that holds the current steady in the flux frame, which turns at the
    # slip w2 = RR i_q / psi relative to the rotor: di/dt (rotor coordinates) = j w2 i.
    # motor_derivatives is affine in u with slope 1/Lsig, so u = Lsig (j w2 i - di(u=0)).
    slip = ig.RR * iq_ref / psi
    u_dq = cv.scale(ig.Lsig, cv.sub(cv.times_j(slip, i_dq), di_open))
    _, v_ratio = voltage_limit(g, u_dq)

    # The brake's contact torque is not a state here: the NLP's window ends before the
    # brake closes in every problem whose settle time is shorter than the brake's
    # engagement lag, and where it does close inside the window the engaged brake acts
    # through its contact damping alone (a stiff viscous hold of the turning shaft).
    t_c = _coupling_torque(plant, smoothing, omega, wire_e, pos, vel, torque_em, brake)
    mech = mechanics(plant, _rigid(plant, omega, t_c, wire_e, pos, vel), torque_em, brake,
                     smoothing)
    d = mech.derivative
    # dpsi[0] is the rate of the flux magnitude (flux on the d axis); dpsi[1] = RR i_q is
    # the turning of the frame, not a state.
    xdot = ca.vertcat(d.omega_m, d.wire_e, d.x, d.v, dz_speed, dpsi[0], dz_flux, k * omega)
    q = mech.quantities
    outputs = {
        "current_A": ca.sqrt(id_ref**2 + iq_ref**2),
        "voltage_limit_ratio": v_ratio,
        "torque_limit_ratio": raw / limit,
        "motor_speed_rad_s": omega,
        "torque_gearbox_input_Nm": t_c,
        "wire_tension_N": q["wire_tension_N"],
        "acceleration_m_s2": q["acceleration_m_s2"],
        "torque_em_Nm": torque_em,
        "position_m": pos,
        "velocity_m_s": vel,
        "flux_Wb": psi,
    }
    y = ca.vertcat(*outputs.values())
    ode_drive = ca.Function("ode_drive", [x, ref, brake, drive], [xdot],
                            ["x", "ref", "brake", "drive"], ["xdot"])
    out_drive = ca.Function("outputs_drive", [x, ref, brake, drive], [y],
                            ["x", "ref", "brake", "drive"], ["y"])
    # In the move and its settle window the drive is on (enable 1).
    xdot_on, y_on = ca.substitute([xdot, y], [drive], [ca.SX(1.0)])
    ode = ca.Function("ode", [x, ref, brake], [xdot_on], ["x", "ref", "brake"], ["xdot"])
    out_fun = ca.Function("outputs", [x, ref, brake], [y_on], ["x", "ref", "brake"], ["y"])
    payload_jerk = ca.Function(
        "payload_jerk", [x, ref, brake],
        [ca.jtimes(ca.substitute(outputs["acceleration_m_s2"], drive, ca.SX(1.0)), x, xdot_on)],
        ["x", "ref", "brake"], ["jerk"])
    pm = PlantModel(kind="nlp", state_names=STATE_NAMES, output_names=tuple(outputs),
                    ode=ode, outputs=out_fun, ode_drive=ode_drive, outputs_drive=out_drive,
                    plant=plant, gains=g)
    return NlpModel(plant_model=pm, payload_jerk=payload_jerk, smoothing=smoothing)


def _rigid(plant: Any, omega: Any, t_c: Any, wire_e: Any, pos: Any, vel: Any) -> MechState:
    """The drivetrain state of a rigid coupling carrying ``t_c``: both sides at one speed,
    the twist that makes the coupling's spring carry the torque."""
    return MechState(omega_m=omega, twist=t_c / plant.coupling.stiffness_Nm_per_rad,
                     omega_g=omega, wire_e=wire_e, x=pos, v=vel)


def _coupling_torque(plant: Any, smoothing: Smoothing, omega: Any, wire_e: Any, pos: Any,
                     vel: Any, torque_em: Any, brake: Any) -> Any:
    """The coupling torque of a rigid coupling: the one that gives the motor side and the
    gear side the same acceleration in :func:`mechanics` (Newton, unrolled)."""
    tc, w, e, p, v, tq, b = (ca.SX.sym(n) for n in ("tc", "w", "e", "p", "v", "tq", "b"))
    d = mechanics(plant, _rigid(plant, w, tc, e, p, v), tq, b, smoothing).derivative
    mismatch = d.omega_m - d.omega_g
    step = ca.Function("coupling_newton", [tc, w, e, p, v, tq, b],
                       [tc - mismatch / ca.jacobian(mismatch, tc)])
    value: Any = 0.0
    for _ in range(_COUPLING_NEWTON_STEPS):
        value = step(value, omega, wire_e, pos, vel, torque_em, brake)
    return value


#: Rest states by (model, position).
_REST: dict[tuple[int, float], tuple[NlpModel, np.ndarray]] = {}


def _rest_state(model: NlpModel, position_m: float) -> np.ndarray:
    key = (id(model), position_m)
    hit = _REST.get(key)
    if hit is not None and hit[0] is model:
        return hit[1]
    pm = model.plant_model
    full = build_model(pm.plant, "full")
    xf = full.initial_state(position_m)
    names = full.state_names
    guess = np.array([
        xf[names.index("omega_m")], xf[names.index("wire_e")], position_m,
        xf[names.index("v")], xf[names.index("z_speed")],
        math.hypot(xf[names.index("psi_a_1")], xf[names.index("psi_b_1")]),
        xf[names.index("z_flux_1")], position_m,
    ])
    from motionopt.plant.tolerance import state_scales

    scale = state_scales(pm)
    z = ca.SX.sym("z", pm.nx)
    xs = z * ca.DM(scale)
    res = pm.ode(xs, ca.vertcat(position_m, 0.0, 0.0), 0.0)
    rows = [res[i] for i in range(pm.nx)]
    # Every position is an equilibrium at rest (dx/dt = v repeats the other rows): pin it,
    # and the encoder on it (it reads the payload's position at rest).
    for name in ("x", "x_encoder"):
        rows[STATE_NAMES.index(name)] = xs[STATE_NAMES.index(name)] - position_m
    fun = ca.Function("rest", [z], [ca.vertcat(*rows)])
    jac = np.asarray(ca.Function("rest_jac", [z], [ca.jacobian(fun(z), z)])(guess / scale))
    row_scale = 1.0 / np.maximum(np.abs(jac).max(axis=1), 1e-300)
    scaled = ca.Function("rest_scaled", [z], [ca.DM(row_scale) * fun(z)])
    solver = ca.rootfinder("nlp_rest", "newton", scaled,
                           {"abstol": 1e-13, "max_iter": 50, "error_on_fail": False})
    sol = np.asarray(solver(guess / scale)).ravel()
    resid = float(np.max(np.abs(np.asarray(scaled(sol)).ravel())))
    if not (np.all(np.isfinite(sol)) and resid < 1e-9):
        raise SimulationError(f"NLP model: no rest state at {position_m} m "
                              f"(scaled residual {resid:.3g})")
    x_rest = sol * scale
    _REST[key] = (model, x_rest)
    return x_rest
