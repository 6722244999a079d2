"""The plant model, frozen once into CasADi Functions (SX).

:func:`build_model` returns a :class:`PlantModel` whose ``ode`` and ``outputs``
Functions are shared by the simulator (:mod:`motionopt.plant.simulate`) and the
collocation optimiser:

    ode(x[nx], ref[3] = (x_ref, v_ref, a_ref), brake[1]) -> xdot[nx]
    outputs(x, ref, brake) -> y[ny]            (in ``output_names`` order)
    ode_drive(x, ref, brake, drive[1]) -> xdot  outputs_drive(x, ref, brake, drive) -> y

``ode_drive``/``outputs_drive`` are the plant the simulator integrates: they take the
drive's torque enable in [0, 1] as a fourth input (the brake sequence's torque proving
and ramp-down, :mod:`.schedule`). ``ode``/``outputs`` are its smooth copy for
gradient-based users (the collocation): the drive in operation (torque enable 1, what a
move sees) and the friction widths of
:data:`~motionopt.plant.drivetrain.SMOOTH_COPY_SMOOTHING` (10 x the plant's; a Newton
solver pays for curvature where a move starts and stops); a result found on it is
verified by simulating the plant.

Two kinds from the same parameters and the same drivetrain and speed-loop expressions:

- ``"full"``: the inverse-Gamma motor in rotor coordinates, the flux observer, flux
  and current PIs and the inverter (11 states). The motors are identical (one motor
  record, ``motor_count`` of it), turn with the one shaft, and their drives get the
  same torque reference (the total split evenly) and start from the same rest state;
  so their electrical states are equal at every instant, and the model integrates one
  motor's and counts its torque, power, losses and stored energy ``motor_count``
  times. That is exact, not an approximation: the case study's two motors were the
  same 11-state trajectory integrated twice (32 states instead of 21, ~20 % of the
  simulator's time; tested against one motor of half the impedance,
  ``tests/plant/test_model.py``). Motors that differ would need their own states;
- ``"reduced"``: the motors as one torque source behind the closed current loop, a
  first-order lag ``1/alpha_c`` from the torque reference to the torque, flux at its
  reference (electrical outputs from the steady-state equations).

The mechanical states come first in both, in the same order
(:data:`MECH_STATE_NAMES`), then the brake's contact torque and the drive's encoder
position (:data:`DRIVE_STATE_NAMES`), then the kind's own states; a caller indexes
them by name (:meth:`PlantModel.state_index`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from motionopt.errors import ParameterError, SimulationError
from motionopt.plant import vectors as cv
from motionopt.plant.control import (
    ControlGains,
    control_gains,
    current_controller,
    current_references,
    flux_reference,
    flux_torque_width,
    observer_derivatives,
    speed_controller,
    voltage_limit,
    windup_excess,
)
from motionopt.plant.drivetrain import (
    PLANT_SMOOTHING,
    SMOOTH_COPY_SMOOTHING,
    MechState,
    Smoothing,
    mechanics,
)
from motionopt.plant.motor import (
    InverseGamma,
    copper_loss,
    electrical_power,
    electromagnetic_torque,
    inverse_gamma_from_t,
    magnetic_energy,
    motor_derivatives,
)
from motionopt.problem import PlantParams

__all__ = ["MODEL_KINDS", "MECH_STATE_NAMES", "DRIVE_STATE_NAMES", "PlantModel", "build_model"]

MODEL_KINDS: tuple[str, ...] = ("full", "reduced")

#: Mechanical and speed-loop states, first in every model.
MECH_STATE_NAMES: tuple[str, ...] = (
    "omega_m",  # motor shaft speed [rad/s]
    "twist",  # coupling twist [rad]
    "omega_g",  # gearbox input speed [rad/s]
    "wire_e",  # wire elongation [m]
    "x",  # payload position [m]
    "v",  # payload velocity [m/s]
    "z_speed",  # speed-PI integrator: integral of the speed error [rad]
)
#: The brake's contact, the drive's encoder and the feedforward filter, after the
#: mechanical states in every model.
DRIVE_STATE_NAMES: tuple[str, ...] = (
    "brake_spring",  # contact torque of the brake (Dahl state, 0 when released) [N m]
    "x_encoder",  # payload position as the motor encoder reports it [m]
    "v_ff",  # the speed reference through the acceleration feedforward's filter [m/s]
)
_BASE = len(MECH_STATE_NAMES) + len(DRIVE_STATE_NAMES)
_MOTOR_STATE_NAMES: tuple[str, ...] = (
    "i_a", "i_b",  # stator current, rotor coordinates [A]
    "psi_a", "psi_b",  # rotor flux [Wb]
    "psihat_a", "psihat_b",  # observed rotor flux [Wb]
    "if_a", "if_b",  # filtered current of the derivative filter [A]
    "zi_d", "zi_q",  # current-PI integrators, observed-flux frame [A s]
    "z_flux",  # flux-PI integrator [Wb s]
)  # fmt: skip
#: The full model's electrical states: one motor's, for all of them (module docstring).
_FULL_MOTOR_NAMES: tuple[str, ...] = tuple(f"{n}_1" for n in _MOTOR_STATE_NAMES)


@dataclass(frozen=True)
class PlantModel:
    """A plant model as CasADi Functions.

    Attributes
    ----------
    kind : str
        ``"full"`` or ``"reduced"``.
    state_names : tuple of str
        State order of ``x``.
    output_names : tuple of str
        Order of the outputs ``y``.
    ode : casadi.Function
        ``ode(x, ref, brake) -> xdot``: the smooth copy (drive torque enable 1, wider
        friction widths; see the module docstring).
    outputs : casadi.Function
        ``outputs(x, ref, brake) -> y`` of the smooth copy.
    ode_drive : casadi.Function
        ``ode_drive(x, ref, brake, drive) -> xdot``.
    outputs_drive : casadi.Function
        ``outputs_drive(x, ref, brake, drive) -> y``.
    plant : PlantParams
        The parameters the model was built from.
    gains : ControlGains
        The controller tuning derived from them.
    """

    kind: str
    state_names: tuple[str, ...]
    output_names: tuple[str, ...]
    ode: ca.Function
    outputs: ca.Function
    ode_drive: ca.Function
    outputs_drive: ca.Function
    plant: PlantParams = field(repr=False)
    gains: ControlGains = field(repr=False)

    @property
    def nx(self) -> int:
        """Number of states."""
        return len(self.state_names)

    def state_index(self, name: str) -> int:
        """Position of state ``name`` in ``x``."""
        return self.state_names.index(name)

    def output_index(self, name: str) -> int:
        """Position of output ``name`` in ``y``."""
        return self.output_names.index(name)

    def initial_state(self, position_m: float, drive: float = 1.0) -> np.ndarray:
        """Rest state at ``position_m`` [m]: brake engaged, load held, flux established.

        With the drive on (``drive = 1``) the drive holds the load and the brake carries
        nothing (``brake_spring = 0``); with ``drive < 1`` (a torque ramp, 0 = drive
        torque-free) the speed integrator keeps the drive-on value (the torque memory),
        the drive gives ``drive`` times its torque and the stuck brake the rest.

        For the reduced model this solves ``xdot = 0``. In the full model the electrical
        vectors of a loaded motor at standstill turn at the slip frequency in rotor
        coordinates, so there is no ``xdot = 0``: it solves the rotating steady state
        ``d(vec)/dt = j w2 vec`` for every space vector (mechanics and integrators at
        rest, ``w2`` unknown, the rotor flux on the a axis at t = 0).

        At standstill the engaged brake sticks at any torque below its holding torque, so
        the rest state is statically indeterminate; the drive-on state is pinned by
        ``brake_spring = 0`` in place of the speed integrator's rate. That rate is the
        anti-windup's cut, which the smooth torque clamp makes non-zero (negligible far
        below the current limit, so this is a quasi-static state: near the limit the
        integrator slowly hands part of the load to the stuck brake, the payload still).
        The stuck gear friction is indeterminate in the same way; it is pinned to carry
        nothing (the gearbox input torque balances the drum's).

        The guess is the hand-solved static load (wire elongation ``T/k``, coupling twist,
        flux of eq. 6, currents from the torque); Newton runs on rows equilibrated by the
        Jacobian there, with a continuation from the guess as fallback.

        Raises
        ------
        SimulationError
            If the solve does not converge (e.g. a load beyond the drive's torque
            limit), or the brake would have to carry more than its holding torque.
        """
        if not 0.0 <= drive <= 1.0:
            raise SimulationError(f"drive = {drive!r}: expected a torque enable in [0, 1]")
        key = (id(self.ode), float(position_m), float(drive))
        hit = _REST_STATES.get(key)
        if hit is None or hit[0] is not self.ode:
            if drive == 1.0:
                guess = _initial_guess(self, float(position_m))
                x_rest = _solve_initial_state(self, float(position_m), guess, 1.0)
            else:
                on = self.initial_state(position_m, 1.0)
                x_rest = _solve_initial_state(self, float(position_m), (on, np.zeros(0)),
                                              float(drive))
            _check_brake_holds(self.plant, x_rest, float(position_m))
            # The entry keeps ``ode`` alive, so its id cannot be reused while cached.
            hit = (self.ode, x_rest)
            if len(_REST_STATES) >= _REST_STATE_CACHE_SIZE:
                _REST_STATES.pop(next(iter(_REST_STATES)))
            _REST_STATES[key] = hit
        return hit[1].copy()


#: Solved rest states by (id of the model's ``ode``, position): the Newton solve costs
#: ~5 ms, a few % of a 100 s full-model simulation.
_REST_STATES: dict[tuple[int, float, float], tuple[ca.Function, np.ndarray]] = {}
_REST_STATE_CACHE_SIZE = 256

# --------------------------------------------------------------------------- building


@functools.lru_cache(maxsize=32)
def build_model(plant: PlantParams, kind: str = "full",
                smoothing: Smoothing = PLANT_SMOOTHING) -> PlantModel:
    """Build (once per parameter set) the plant model of ``kind``.

    Parameters
    ----------
    plant : PlantParams
        Frozen, validated parameters (hashable: the cache key).
    kind : str
        ``"full"`` or ``"reduced"``.
    smoothing : Smoothing
        Widths of the friction regularisation (the plant's own by default; the
        friction-sensitivity test and an optimiser's copy may pass others).

    Raises
    ------
    ParameterError
        Unknown kind, or parameters the controller cannot be tuned for.
    """
    if kind not in MODEL_KINDS:
        raise ParameterError(f"model kind = {kind!r}: expected one of {', '.join(MODEL_KINDS)}")
    g = control_gains(plant)
    ig = inverse_gamma_from_t(plant.motor)
    names = MECH_STATE_NAMES + DRIVE_STATE_NAMES + (
        _FULL_MOTOR_NAMES if kind == "full" else ("torque_em",)
    )
    x = ca.SX.sym("x", len(names))
    ref = ca.SX.sym("ref", 3)
    brake = ca.SX.sym("brake", 1)
    drive = ca.SX.sym("drive", 1)
    assemble = _assemble_full if kind == "full" else _assemble_reduced
    xdot, out = assemble(plant, g, ig, x, ref, brake, drive, smoothing)
    # The smooth copy: the wider widths of SMOOTH_COPY_SMOOTHING (unless the caller
    # asked for other widths).
    copy_widths = SMOOTH_COPY_SMOOTHING if smoothing is PLANT_SMOOTHING else smoothing
    smooth_xdot, smooth_out = assemble(plant, g, ig, x, ref, brake, drive, copy_widths)
    out_names = tuple(out)
    y = ca.vertcat(*out.values())
    smooth_y = ca.vertcat(*smooth_out.values())
    on = ca.SX(1.0)
    args, names_in = [x, ref, brake], ["x", "ref", "brake"]
    return PlantModel(
        kind=kind,
        state_names=names,
        output_names=out_names,
        ode=ca.Function("ode", args, [ca.substitute(smooth_xdot, drive, on)], names_in,
                        ["xdot"]),
        outputs=ca.Function("outputs", args, [ca.substitute(smooth_y, drive, on)], names_in,
                            ["y"]),
        ode_drive=ca.Function("ode_drive", [*args, drive], [xdot], [*names_in, "drive"],
                              ["xdot"]),
        outputs_drive=ca.Function("outputs_drive", [*args, drive], [y], [*names_in, "drive"],
                                  ["y"]),
        plant=plant,
        gains=g,
    )


def _mech_state(x: Any) -> MechState:
    return MechState(omega_m=x[0], twist=x[1], omega_g=x[2], wire_e=x[3], x=x[4], v=x[5],
                     brake_spring=x[len(MECH_STATE_NAMES)])


def _mech_vector(d: MechState) -> list[Any]:
    return [d.omega_m, d.twist, d.omega_g, d.wire_e, d.x, d.v]


def _speed_loop(
    plant: PlantParams, g: ControlGains, ig: InverseGamma, x: Any, ref: Any, brake: Any,
    drive: Any,
) -> tuple[Any, Any, Any, Any]:
    """Position and speed loop: (torque reference, d z_speed/dt, demand ratio, the
    rates of the encoder position and of the feedforward filter).

    The encoder position is the motor angle times the payload travel per motor radian
    (zeroed at the payload's start position): what the drive believes the payload
    does, blind to the wire's stretch. The position loop works while the brake is open
    (closed, the shaft cannot follow it and the speed PI would wind up against the
    brake).
    """
    k = plant.load_per_motor_rad
    omega_ref = ref[1] / k
    # The acceleration fed forward is the speed reference's derivative through a
    # first-order filter at the current-loop bandwidth (the torque it asks for passes
    # that loop anyway): it equals a_ref after 1/alpha_c, and it keeps the torque
    # reference continuous where a_ref jumps (the constant-acceleration law).
    v_ff = x[len(MECH_STATE_NAMES) + 2]
    d_v_ff = g.current_bandwidth_rad_s * (ref[1] - v_ff)
    alpha_ref = d_v_ff / k
    x_enc = x[len(MECH_STATE_NAMES) + 1]
    position_error = (1.0 - brake) * (ref[0] - x_enc) / k
    torque_ref, dz, raw, limit = speed_controller(
        g, ig, omega_ref, x[0], x[6], alpha_ref,
        position_error_rad=position_error, torque_enable=drive,
    )
    return torque_ref, dz, raw / limit, (k * x[0], d_v_ff)


def _drive_rates(mech: Any, dz_speed: Any, d_drive: tuple[Any, Any]) -> list[Any]:
    """Rates of the mechanical, speed-loop, brake, encoder and feedforward-filter
    states, in state order."""
    d = mech.derivative
    return [*_mech_vector(d), dz_speed, d.brake_spring, d_drive[0], d_drive[1]]


def _common_outputs(
    plant: PlantParams, x: Any, ref: Any, mech: Any, torque_ref: Any, demand_ratio: Any
) -> dict[str, Any]:
    q = mech.quantities
    return {
        "x_ref": ref[0],
        "v_ref": ref[1],
        "a_ref": ref[2],
        "position_m": x[4],
        "velocity_m_s": x[5],
        "acceleration_m_s2": q["acceleration_m_s2"],
        "tracking_error_m": ref[0] - x[4],
        "motor_speed_rad_s": x[0],
        "motor_speed_ref_rad_s": ref[1] / plant.load_per_motor_rad,
        "gearbox_speed_rad_s": x[2],
        "torque_ref_Nm": torque_ref,
        "torque_limit_ratio": demand_ratio,
        "torque_gearbox_input_Nm": q["torque_gearbox_input_Nm"],
        "wire_tension_N": q["wire_tension_N"],
        "wire_length_m": q["wire_length_m"],
        "brake_torque_Nm": q["brake_torque_Nm"],
        "brake_spring_Nm": x[len(MECH_STATE_NAMES)],
        "position_encoder_m": x[len(MECH_STATE_NAMES) + 1],
    }


def _loss_outputs(mech: Any, copper: Any) -> dict[str, Any]:
    q = mech.quantities
    losses = {
        "power_loss_copper_W": copper,
        "power_loss_friction_W": q["power_loss_friction_W"],
        "power_loss_gear_W": q["power_loss_gear_W"],
        "power_loss_damping_W": q["power_loss_damping_W"],
        "power_loss_brake_W": q["power_loss_brake_W"],
        "power_wire_spooling_W": q["power_wire_spooling_W"],
    }
    losses["power_loss_W"] = sum(losses.values())
    return losses


def _assemble_full(
    plant: PlantParams, g: ControlGains, ig: InverseGamma, x: Any, ref: Any, brake: Any,
    drive: Any, smoothing: Smoothing,
) -> tuple[Any, dict[str, Any]]:
    """Full model: mechanics + speed loop + per motor DFOC, observer and motor."""
    torque_ref, dz_speed, demand_ratio, d_encoder = _speed_loop(plant, g, ig, x, ref, brake,
                                                                drive)
    count = plant.motor_count
    torque_motor = torque_ref / count
    psi_ref = flux_reference(g, ig, torque_motor)
    wr = ig.pole_pairs * x[0]
    # One motor's electrical states stand for all (module docstring: identical motors).
    s = x[_BASE : _BASE + len(_MOTOR_STATE_NAMES)]
    i, psi, psi_hat, i_f = (s[0], s[1]), (s[2], s[3]), (s[4], s[5]), (s[6], s[7])
    z_i, z_flux = (s[8], s[9]), s[10]
    psi_hat_abs = cv.smooth_abs(psi_hat, ca)
    unit = cv.scale(1.0 / psi_hat_abs, psi_hat)
    i_dq = cv.to_frame(i, unit)
    id_ref, iq_ref, dz_flux = current_references(
        g, ig, psi_ref, psi_hat_abs, z_flux, torque_motor
    )
    u_cmd = current_controller(g, ig, (id_ref, iq_ref), i_dq, z_i, psi_hat_abs, wr)
    u_dq, v_ratio = voltage_limit(g, u_cmd)
    err = cv.sub((id_ref, iq_ref), i_dq)
    cut = cv.sub(u_dq, u_cmd)
    width = 0.01 * g.voltage_limit_V
    excess = (windup_excess(cut[0], width), windup_excess(cut[1], width))
    dz_i = cv.add(err, cv.scale(1.0 / g.current_kp, excess))
    u = cv.from_frame(u_dq, unit)
    di, dpsi = motor_derivatives(ig, u, i, psi, wr)
    dpsi_hat, di_f = observer_derivatives(g, ig, u, i, i_f, psi_hat, wr)
    motor_rates = [*di, *dpsi, *dpsi_hat, *di_f, *dz_i, dz_flux]
    motor = {
        "torque": electromagnetic_torque(ig, i, psi),
        "current": ca.sqrt(cv.abs2(i)),
        "voltage": ca.sqrt(cv.abs2(u)),
        "flux": ca.sqrt(cv.abs2(psi)),
        "flux_observed": ca.sqrt(cv.abs2(psi_hat)),
        "observer_error": ca.sqrt(cv.abs2(cv.sub(psi, psi_hat))),
        "power": electrical_power(u, i),
        "copper": copper_loss(ig, i, psi),
        "magnetic": magnetic_energy(ig, i, psi),
        "v_ratio": v_ratio,
        "i_ratio": ca.sqrt(id_ref**2 + iq_ref**2) / g.current_limit_A,
    }
    torque_em = count * motor["torque"]
    mech = mechanics(plant, _mech_state(x), torque_em, brake, smoothing)
    xdot = ca.vertcat(*_drive_rates(mech, dz_speed, d_encoder), *motor_rates)

    out = _common_outputs(plant, x, ref, mech, torque_ref, demand_ratio)
    out["drive_torque_enable"] = drive
    out["torque_em_Nm"] = torque_em
    for k in range(1, count + 1):
        out[f"torque_em_{k}_Nm"] = motor["torque"]
    out["current_A"] = motor["current"]
    out["voltage_V"] = motor["voltage"]
    out["flux_Wb"] = motor["flux"]
    out["flux_observed_Wb"] = motor["flux_observed"]
    out["flux_ref_Wb"] = psi_ref
    for k in range(1, count + 1):
        out[f"current_{k}_A"] = motor["current"]
        out[f"voltage_{k}_V"] = motor["voltage"]
    out["observer_error_Wb"] = motor["observer_error"]
    out["voltage_limit_ratio"] = motor["v_ratio"]
    out["current_limit_ratio"] = motor["i_ratio"]
    out["power_electrical_W"] = count * motor["power"]
    out.update(_loss_outputs(mech, count * motor["copper"]))
    out["energy_stored_J"] = (mech.quantities["energy_mechanical_J"]
                              + count * motor["magnetic"])
    return xdot, out


def _assemble_reduced(
    plant: PlantParams, g: ControlGains, ig: InverseGamma, x: Any, ref: Any, brake: Any,
    drive: Any, smoothing: Smoothing,
) -> tuple[Any, dict[str, Any]]:
    """Reduced model: torque source behind the closed current loop, same mechanics."""
    torque_ref, dz_speed, demand_ratio, d_encoder = _speed_loop(plant, g, ig, x, ref, brake,
                                                                drive)
    torque_em = x[_BASE]
    count = plant.motor_count
    mech = mechanics(plant, _mech_state(x), torque_em, brake, smoothing)
    d_torque = g.current_bandwidth_rad_s * (torque_ref - torque_em)
    xdot = ca.vertcat(*_drive_rates(mech, dz_speed, d_encoder), d_torque)

    # Electrical quantities of one motor in steady state in the flux frame.
    torque_motor = torque_em / count
    psi = flux_reference(g, ig, torque_ref / count)
    i_dq = (psi / ig.LM, torque_motor / (1.5 * ig.pole_pairs * psi))
    wr = ig.pole_pairs * x[0]
    w_s = wr + ig.RR * i_dq[1] / psi
    u_dq = cv.add(
        cv.sub(cv.scale(ig.Rs + ig.RR, i_dq), cv.mul((ig.alpha, -wr), (psi, 0.0))),
        cv.times_j(w_s * ig.Lsig, i_dq),
    )
    u_abs = ca.sqrt(cv.abs2(u_dq))
    i_abs = ca.sqrt(cv.abs2(i_dq))

    out = _common_outputs(plant, x, ref, mech, torque_ref, demand_ratio)
    out["drive_torque_enable"] = drive
    out["torque_em_Nm"] = torque_em
    for k in range(1, count + 1):
        out[f"torque_em_{k}_Nm"] = torque_motor
    out["current_A"] = i_abs
    out["voltage_V"] = u_abs
    out["flux_Wb"] = psi
    out["flux_observed_Wb"] = psi
    out["flux_ref_Wb"] = psi
    for k in range(1, count + 1):
        out[f"current_{k}_A"] = i_abs
        out[f"voltage_{k}_V"] = u_abs
    out["observer_error_Wb"] = ca.SX(0.0)
    out["voltage_limit_ratio"] = u_abs / g.voltage_limit_V
    out["current_limit_ratio"] = i_abs / g.current_limit_A
    out["power_electrical_W"] = count * electrical_power(u_dq, i_dq)
    out.update(_loss_outputs(mech, count * copper_loss(ig, i_dq, (psi, 0.0))))
    out["energy_stored_J"] = mech.quantities["energy_mechanical_J"]
    return xdot, out


# --------------------------------------------------------------------------- steady state


def _initial_guess(
    model: PlantModel, position_m: float, drive: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """Hand-solved rest state: load hanging on the wire, the drive holding ``drive`` of it
    with its torque memory (speed integrator) at the full load, the brake the rest."""
    plant, g = model.plant, model.gains
    ig = inverse_gamma_from_t(plant.motor)
    n, r, falls = plant.gearbox.ratio, plant.drum.radius_m, plant.wire.falls
    tension = plant.payload.mass_kg * plant.payload.gravity_m_s2 / falls
    length = plant.wire.paid_out_length_m(position_m)
    t_c = tension * r / n
    t_drive = drive * t_c
    x = np.zeros(model.nx)
    x[1] = t_c / plant.coupling.stiffness_Nm_per_rad
    x[3] = tension * length / plant.wire.axial_stiffness_N
    x[4] = position_m
    x[6] = (t_c - g.torque_feedforward_Nm) / g.speed_ki
    x[model.state_index("brake_spring")] = t_drive - t_c
    x[model.state_index("x_encoder")] = position_m
    if model.kind == "reduced":
        x[_BASE] = t_drive
        return x, np.zeros(0)
    torque_motor = t_drive / plant.motor_count
    psi2 = 2.0 * ig.RR * math.sqrt(torque_motor**2 + flux_torque_width(g) ** 2) / (
        3.0 * ig.pole_pairs * g.slip_frequency_rad_s)
    psi = float(np.sqrt(np.clip(psi2, g.flux_min_Wb**2, g.flux_max_Wb**2)))
    i_d, i_q = psi / ig.LM, torque_motor / (1.5 * ig.pole_pairs * psi)
    w2 = ig.RR * i_q / psi
    b = _BASE
    x[b : b + 6] = [i_d, i_q, psi, 0.0, psi, 0.0]
    # Filter lag of a vector turning at w2: i_f = i (1 - j w2 tau_f) to first order.
    tau = g.filter_time_s
    x[b + 6 : b + 8] = [i_d + w2 * tau * i_q, i_q - w2 * tau * i_d]
    return x, np.array([w2])


def _solve_initial_state(
    model: PlantModel, position_m: float, guess: tuple[np.ndarray, np.ndarray], drive: float
) -> np.ndarray:
    """Newton on the rest conditions (see :meth:`PlantModel.initial_state`).

    At standstill four rows are degenerate and are replaced by pins: the position's
    (``dx/dt = v`` repeats what the wire's row implies) by ``x = position``, the
    encoder's by ``x_encoder = position``, the speed integrator's (its anti-windup
    cut) by ``brake_spring = 0`` with the drive on or, with ``drive < 1``, by the speed
    integrator at the drive-on value of ``guess`` (the torque memory), and the gearbox
    speed's (a stuck gear friction balances any torque below its capacity) by a gear
    friction that carries nothing.
    """
    x0, slip0 = guess
    if drive < 1.0:
        on = x0
        x0, slip0 = _initial_guess(model, position_m, drive)
        x0[MECH_STATE_NAMES.index("z_speed")] = on[MECH_STATE_NAMES.index("z_speed")]
    full = model.kind == "full"
    x = ca.SX.sym("x", model.nx)
    w2 = ca.SX.sym("w2", 1 if full else 0)  # the slip of the motors (one motor's states)
    ref = ca.DM([position_m, 0.0, 0.0])
    res = model.ode_drive(x, ref, 1.0, drive)
    res_list = [res[i] for i in range(model.nx)]
    ix, iz = MECH_STATE_NAMES.index("x"), MECH_STATE_NAMES.index("z_speed")
    ib, ie = model.state_index("brake_spring"), model.state_index("x_encoder")
    res_list[ix] = x[ix] - position_m
    res_list[ie] = x[ie] - position_m
    res_list[iz] = x[ib] if drive == 1.0 else x[iz] - x0[iz]
    # The stuck gear friction balances any net torque up to its capacity: pin it to
    # carry none, T_c = T_drum (the drum's friction is 0 at rest).
    y = model.outputs_drive(x, ref, 1.0, drive)
    pl = model.plant
    res_list[MECH_STATE_NAMES.index("omega_g")] = (
        y[model.output_index("torque_gearbox_input_Nm")]
        - y[model.output_index("wire_tension_N")] * pl.drum.radius_m / pl.gearbox.ratio)
    eqs = [ca.vertcat(*res_list)]
    if full:
        b = _BASE
        for j in range(0, 8, 2):  # i, psi, psi_hat, i_f turn at w2: d/dt v = j w2 v
            res_list[b + j] = res[b + j] + w2[0] * x[b + j + 1]
            res_list[b + j + 1] = res[b + j + 1] - w2[0] * x[b + j]
        eqs = [ca.vertcat(*res_list), x[b + 3]]  # psi_b = 0: the rotor flux on the a axis
    unknown = ca.vertcat(x, w2)
    w_guess = np.concatenate([x0, slip0])
    # Columns scaled by the guess, rows equilibrated by the Jacobian there: a residual
    # then reads as a relative state change, so one tolerance holds for amperes per
    # second and newtons alike and stays above the rounding floor of the big terms
    # (an absolute 1e-10 on 1256 rad/s x 500 N m is below it, and Newton then fails
    # on a solved state for some masses and not others).
    scale_x = np.maximum(np.abs(w_guess), 1e-3)
    z = ca.SX.sym("z", unknown.shape[0])
    res_fun = ca.Function("res", [unknown], [ca.vertcat(*eqs)])
    col_scaled = res_fun(z * scale_x)
    jac = ca.Function("steady_jacobian", [z], [ca.jacobian(col_scaled, z)])
    row_norm = np.abs(np.asarray(jac(w_guess / scale_x))).max(axis=1)
    row_scale = 1.0 / np.maximum(row_norm, 1e-300)
    scaled = ca.Function("scaled", [z], [row_scale * col_scaled])
    z_sol, ok = _newton(scaled, w_guess / scale_x)
    if not ok:
        # Near the current limit the torque clamp is flat and Newton from the guess can
        # overshoot: continuation from the guess follows the path to the solution.
        z_sol, ok = _newton(scaled, _continue_from_guess(scaled, w_guess / scale_x))
    if not ok:
        pl = model.plant
        load = pl.payload.mass_kg * pl.payload.gravity_m_s2 * pl.load_per_motor_rad
        raise SimulationError(
            f"no rest state at {position_m} m (scaled residual "
            f"{_residual_norm(scaled, z_sol):.3g}): the static load {load:.0f} N m at the "
            f"motor shaft against a drive torque limit of {model.gains.torque_limit_Nm:.0f} N m"
        )
    return (z_sol * scale_x)[: model.nx]


def _check_brake_holds(plant: PlantParams, x_rest: np.ndarray, position_m: float) -> None:
    """Reject a rest state in which the engaged brake would carry more than it holds."""
    b = plant.brake
    spring = float(x_rest[len(MECH_STATE_NAMES)])
    if not abs(spring) < b.holding_torque_Nm:
        raise SimulationError(
            f"the brake slips at {position_m} m: it would have to carry {abs(spring):.0f} N m "
            f"of the load, above its holding torque {b.holding_torque_Nm:g} N m"
        )


#: Largest scaled residual (a relative state change) accepted as a steady state.
_STEADY_TOLERANCE = 1e-9


def _residual_norm(fun: ca.Function, z: np.ndarray) -> float:
    return float(np.max(np.abs(np.asarray(fun(z)).ravel())))


def _newton(fun: ca.Function, z0: np.ndarray) -> tuple[np.ndarray, bool]:
    """Newton from ``z0``; converged when the scaled residual is below tolerance."""
    solver = ca.rootfinder(
        "steady", "newton", fun, {"abstol": 1e-13, "max_iter": 50, "error_on_fail": False}
    )
    z = np.asarray(solver(z0)).ravel()
    finite = bool(np.all(np.isfinite(z)))
    return z, finite and _residual_norm(fun, z) < _STEADY_TOLERANCE


def _continue_from_guess(fun: ca.Function, z0: np.ndarray) -> np.ndarray:
    """Newton homotopy ``F(z) = (1 - lam) F(z0)``, ``lam`` from 0 to 1, the fallback.

    ``z0`` solves it at ``lam = 0``; each step starts Newton from the previous point, the
    step doubling on success and halving on failure, so Newton never has to jump
    further than its basin.
    """
    r0 = np.asarray(fun(z0)).ravel()
    z = ca.SX.sym("z", z0.size)
    lam = ca.SX.sym("lam")
    path = ca.Function("steady_path", [z, lam], [fun(z) - (1.0 - lam) * r0])
    solver = ca.rootfinder(
        "steady_homotopy", "newton", path,
        {"abstol": 1e-13, "max_iter": 30, "error_on_fail": False},
    )  # fmt: skip
    done, step, z_at = 0.0, 0.05, z0
    while done < 1.0 and step > 1e-6:
        target = min(1.0, done + step)
        z_try = np.asarray(solver(z_at, target)).ravel()
        ok = np.all(np.isfinite(z_try)) and float(
            np.max(np.abs(np.asarray(path(z_try, target)).ravel()))) < _STEADY_TOLERANCE
        if ok:
            done, z_at, step = target, z_try, 2.0 * step
        else:
            step *= 0.5
    return z_at
