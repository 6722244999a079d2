"""Per-state sizes and error scales for the integrator's absolute tolerance.

One absolute tolerance for all states (e.g. 1e-8) means nothing physical when the
states range from a 1e-2 rad coupling twist to 380 A of current and 45 m of position.
Each state gets instead a size (:func:`state_scales`), the same fraction of which
matters as much as the same fraction of rated speed, torque, current or flux:

- speeds: rated motor speed; payload velocity: the same through drum and reeving;
- coupling twist: rated torque over the coupling stiffness; wire elongation: the static
  tension over the wire stiffness at full length; payload position: the anchor height;
- currents (and the filtered current): the current limit; fluxes: rated flux;
- PI integrators: the error that moves the PI output as much as a full-scale error of
  its input does through the proportional gain (``scale_input * kp / ki``);
- the reduced model's torque state and the brake's contact torque: rated torque;
- the encoder position: the anchor height, like the payload position; the feedforward
  filter's speed: like the payload velocity.

The error scale of a state (:func:`error_scales`) is its size, except where a state
drives another whose error matters more than its own size says; the integrator's
absolute tolerance is ``fraction * error scale`` (:func:`absolute_tolerances`), the
relative tolerance is unchanged:

- a speed drives a spring: within a period of the spring's mode ``w`` a speed error
  ``e`` becomes an error ``e / w`` of its deflection. The motor and gearbox speeds'
  error scale is at most the torsional mode times the twist's size, the payload
  velocity's at most the wire mode times the elongation's. (With rated speed as the
  speeds' scale their tolerance let the twist, the gearbox torque the fatigue count
  sees, err by ~40 x its own tolerance, and the Miner sums of two exact representations
  of one Ruckig move differed by 0.7 %, the integration's error.)
- the acceleration feedforward's filter speed ``v_ff`` drives the torque reference
  through ``J_ff alpha_c (v_ref - v_ff) / k``: its error scale is at most the error
  that moves that torque by rated torque (``alpha_c`` times smaller than a speed's);
- with a position loop the encoder position drives the speed reference through its
  gain: at most the error that moves it by the motor speeds' error scale.
"""

from __future__ import annotations

import math

import numpy as np

from motionopt.errors import ParameterError
from motionopt.plant.drivetrain import torsional_mode_rad_s, wire_stiffness
from motionopt.plant.model import PlantModel
from motionopt.problem import PlantParams

__all__ = ["DEFAULT_ATOL_FRACTION", "state_scales", "error_scales", "absolute_tolerances"]

#: Absolute tolerance as a fraction of each state's scale (with rtol = 1e-6 this keeps
#: the simulated torques within ~3e-4 of rated torque of a 1e-10 reference run).
DEFAULT_ATOL_FRACTION = 1e-7


def _rated_motor_speed(plant: PlantParams) -> float:
    m = plant.motor
    return 2.0 * math.pi * m.rated_frequency_Hz / m.pole_pairs * (1.0 - m.rated_slip)


def _scale_table(model: PlantModel) -> dict[str, float]:
    plant, g = model.plant, model.gains
    speed = _rated_motor_speed(plant)
    tension = plant.payload.mass_kg * plant.payload.gravity_m_s2 / plant.wire.falls
    length = max(plant.wire.paid_out_length_m(0.0), plant.wire.fixed_length_m)
    current = g.current_limit_A
    flux = plant.control.rated_flux_Wb
    return {
        "omega_m": speed,
        "twist": plant.rated_torque_Nm / plant.coupling.stiffness_Nm_per_rad,
        "omega_g": speed,
        "wire_e": tension * length / plant.wire.axial_stiffness_N,
        "x": plant.wire.anchor_height_m,
        "v": speed * plant.load_per_motor_rad,
        "z_speed": speed * g.speed_kp / g.speed_ki,
        "i": current,
        "if": current,
        "psi": flux,
        "psihat": flux,
        "zi": current * g.current_kp / g.current_ki,
        "z_flux": flux * g.flux_kp / g.flux_ki,
        "torque_em": plant.rated_torque_Nm,
        "brake_spring": plant.rated_torque_Nm,
        "x_encoder": plant.wire.anchor_height_m,
        "v_ff": speed * plant.load_per_motor_rad,
    }


def _base_name(state: str) -> str:
    """``i_a_1`` -> ``i``, ``z_flux_1`` -> ``z_flux``, ``omega_m`` -> ``omega_m``."""
    for prefix in ("psihat_", "psi_", "if_", "i_", "zi_", "z_flux_"):
        if state.startswith(prefix):
            return prefix[:-1]
    return state


def state_scales(model: PlantModel) -> np.ndarray:
    """Size of every state of ``model`` (a :class:`PlantModel`), in its units.

    Raises
    ------
    ParameterError
        If a state has no scale (a model with states this module does not know).
    """
    return _by_state(model, _scale_table(model))


def _error_table(model: PlantModel) -> dict[str, float]:
    """The sizes, bounded where a state drives another (see the module docstring)."""
    plant, g = model.plant, model.gains
    table = _scale_table(model)
    k = plant.load_per_motor_rad
    length = max(plant.wire.paid_out_length_m(0.0), plant.wire.fixed_length_m)
    # The payload's mode on the wire at full length: falls^2 EA / L against the mass.
    wire_mode = plant.wire.falls * math.sqrt(wire_stiffness(plant, length)
                                             / plant.payload.mass_kg)
    speed = min(table["omega_m"], torsional_mode_rad_s(plant) * table["twist"])
    table["omega_m"] = table["omega_g"] = speed
    table["v"] = min(table["v"], wire_mode * table["wire_e"])
    table["v_ff"] = table["v"]
    if g.inertia_feedforward_kgm2 > 0.0:
        table["v_ff"] = min(table["v_ff"], plant.rated_torque_Nm * k
                            / (g.inertia_feedforward_kgm2 * g.current_bandwidth_rad_s))
    if g.position_kp_per_s > 0.0:
        table["x_encoder"] = min(table["x_encoder"], speed * k / g.position_kp_per_s)
    return table


def error_scales(model: PlantModel) -> np.ndarray:
    """Error scale of every state of ``model``: :func:`state_scales` bounded where a
    state drives another (module docstring), in its units.

    Raises
    ------
    ParameterError
        If a state has no scale.
    """
    return _by_state(model, _error_table(model))


def _by_state(model: PlantModel, table: dict[str, float]) -> np.ndarray:
    out = []
    for name in model.state_names:
        value = table.get(_base_name(name))
        if value is None or not (math.isfinite(value) and value > 0.0):
            raise ParameterError(f"state {name!r}: no positive error scale ({value!r})")
        out.append(value)
    return np.asarray(out, dtype=float)


def absolute_tolerances(
    model: PlantModel, fraction: float = DEFAULT_ATOL_FRACTION
) -> np.ndarray:
    """Per-state absolute tolerances ``fraction * error_scales(model)``."""
    return fraction * error_scales(model)
