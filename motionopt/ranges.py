"""Plausible ranges of every numeric problem field: what no machine has is refused.

The problem reader (:class:`motionopt.problem.TableReader`) checks each number and
integer it reads against :data:`PROBLEM_RANGES`, keyed by the field's dotted path in the
problem file (array items as ``[]``: ``duty_cycle.segments[].duration_s``), after the
field's own validity rule (positive, a fraction, ...). A field the reader reads but
this table lacks is a bug of motionopt (:class:`~motionopt.errors.SchemaError`): a new
field must come with its range (``tests/robustness/test_ranges.py`` enumerates the
schema and fails on a missing one).

The ranges are wide on purpose: they span machines from a laboratory hoist to the
largest offshore cranes and deep-water winches, and refuse what is not a machine (a
1e308 kg payload, a 1e9 s dwell, an a_max of 1e-12 of the travel per s^2) before it
reaches a solver as a root-finding failure or a memory error. A value inside its range
can still be refused later by the work budget (:mod:`motionopt.budget`), e.g. a long
duty cycle at a short sample time.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

__all__ = ["Range", "PROBLEM_RANGES", "field_key", "plausible_range"]


@dataclass(frozen=True)
class Range:
    """Closed interval ``[low, high]`` of plausible values (units of the field's name)."""

    low: float
    high: float

    def __contains__(self, value: float) -> bool:
        return self.low <= value <= self.high

    @property
    def text(self) -> str:
        """``"between 0.001 and 1e+08"``."""
        return f"between {self.low:g} and {self.high:g}"


_DAY_S = 86_400.0

_RANGES: dict[str, Range] = {
    # Travel: from a millimetre stage to a 10 km deep-water winch.
    "travel.nominal_travel_m": Range(1e-3, 1e4),
    # a_max = fraction x d_n [1/s^2]: 1e-5 of 10 km is 0.1 m/s^2; 100 of 1 mm is 0.1 m/s^2.
    "travel.max_acceleration_fraction_per_s2": Range(1e-5, 100.0),
    "reference.blend_fraction": Range(0.0, 0.5),
    "reference.cruise_fraction": Range(0.0, 1.0),
    "duty_cycle.start_position_m": Range(-1e4, 1e4),
    # A move or a dwell of at most a day; a millisecond at least (one sample or more).
    "duty_cycle.segments[].duration_s": Range(1e-3, _DAY_S),
    "duty_cycle.segments[].displacement_m": Range(-1e4, 1e4),
    "plant.motor_count": Range(1, 8),
    # Induction motors from ~100 W (tens of ohm, henry) to ~100 MW (micro-ohm, mH).
    "plant.motor.stator_resistance_ohm": Range(1e-6, 1e3),
    "plant.motor.rotor_resistance_ohm": Range(1e-6, 1e3),
    "plant.motor.magnetizing_inductance_H": Range(1e-6, 100.0),
    "plant.motor.stator_inductance_H": Range(1e-6, 100.0),
    "plant.motor.rotor_inductance_H": Range(1e-6, 100.0),
    "plant.motor.rotor_inertia_kgm2": Range(1e-7, 1e5),
    "plant.motor.pole_pairs": Range(1, 32),
    "plant.motor.rated_power_W": Range(1.0, 1e8),
    "plant.motor.rated_voltage_V": Range(1.0, 1e5),
    "plant.motor.rated_frequency_Hz": Range(1.0, 2000.0),
    "plant.motor.rated_slip": Range(0.0, 0.2),
    "plant.motor.coulomb_friction_Nm": Range(0.0, 1e6),
    "plant.motor.viscous_friction_Nms_per_rad": Range(0.0, 1e6),
    # The nameplate form of [plant.motor] (converted to the circuit form when read).
    "plant.motor.rated_speed_rpm": Range(1.0, 1e5),
    "plant.motor.rated_current_A": Range(1e-3, 1e6),
    "plant.motor.power_factor": Range(0.05, 1.0),
    "plant.motor.efficiency": Range(0.05, 1.0),
    "plant.motor.breakdown_torque_Nm": Range(1e-3, 1e8),
    "plant.motor.starting_current_A": Range(1e-3, 1e7),
    "plant.drive.dc_link_voltage_V": Range(1.0, 1e5),
    "plant.drive.current_limit_A": Range(1e-3, 1e6),
    "plant.control.speed_bandwidth_rad_s": Range(1e-2, 1e4),
    "plant.control.speed_damping_ratio": Range(0.3, 5.0),
    "plant.control.current_bandwidth_rad_s": Range(1.0, 1e6),
    "plant.control.flux_bandwidth_rad_s": Range(1e-2, 1e5),
    "plant.control.min_flux_fraction": Range(0.05, 1.0),
    "plant.control.rated_flux_Wb": Range(1e-4, 100.0),
    "plant.control.observer_rate_factor": Range(0.0, 50.0),
    "plant.control.current_derivative_filter_s": Range(1e-8, 1.0),
    "plant.control.acceleration_feedforward_gain": Range(0.0, 1.0),
    # An outer position loop from off to far above any mechanical mode [1/s].
    "plant.control.position_gain_per_s": Range(0.0, 1e4),
    "plant.brake.holding_torque_Nm": Range(1e-3, 1e8),
    # The engaged brake's contact: from a soft lab brake to a rigid disc [N m/rad].
    "plant.brake.stiffness_Nm_per_rad": Range(1.0, 1e12),
    "plant.brake.damping_ratio": Range(0.0, 10.0),
    "plant.brake.actuation_time_s": Range(0.0, 60.0),
    "plant.brake.torque_ramp_s": Range(0.0, 60.0),
    "plant.brake.release_lead_s": Range(0.0, 60.0),
    "plant.brake.engage_lag_s": Range(0.0, 60.0),
    "plant.coupling.stiffness_Nm_per_rad": Range(1.0, 1e10),
    "plant.coupling.damping_Nms_per_rad": Range(0.0, 1e8),
    "plant.gearbox.ratio": Range(1e-2, 1e4),
    "plant.gearbox.efficiency": Range(0.0, 1.0),
    "plant.gearbox.input_inertia_kgm2": Range(1e-7, 1e5),
    "plant.gearbox.brake_disc_inertia_kgm2": Range(0.0, 1e5),
    "plant.drum.radius_m": Range(1e-3, 10.0),
    "plant.drum.inertia_kgm2": Range(1e-7, 1e7),
    "plant.drum.viscous_friction_Nms_per_rad": Range(0.0, 1e8),
    # E*A of a wire: a thin fibre (~1 N) to a bundle of 150 mm steel ropes (~1e11 N).
    "plant.wire.axial_stiffness_N": Range(1.0, 1e12),
    "plant.wire.falls": Range(1, 16),
    "plant.wire.anchor_height_m": Range(1e-2, 1e4),
    "plant.wire.fixed_length_m": Range(0.0, 1e5),
    "plant.wire.damping_ratio": Range(0.0, 1.0),
    # Payload: a gram to the heaviest crane lifts (~2e7 kg), with margin.
    "plant.payload.mass_kg": Range(1e-3, 1e8),
    "plant.payload.guide_coulomb_friction_N": Range(0.0, 1e8),
    "plant.payload.guide_viscous_friction_Ns_per_m": Range(0.0, 1e8),
    # The Moon (1.6) to Jupiter (24.8) and test rigs between.
    "plant.payload.gravity_m_s2": Range(0.1, 30.0),
    "fatigue.exponent": Range(1.0, 30.0),
    "fatigue.ultimate_torque_Nm": Range(1e-3, 1e9),
    "fatigue.hysteresis_fraction_of_rated": Range(0.0, 0.2),
    "metrics.differentiator_length": Range(5, 11),
    "metrics.sample_time_s": Range(1e-5, 0.1),
    "metrics.nominal_jerk_m_s3": Range(1e-6, 1e6),
    "optimize.max_motor_speed_rad_s": Range(1e-2, 1e5),
    "optimize.max_gearbox_torque_Nm": Range(1e-3, 1e9),
    "optimize.min_wire_tension_N": Range(0.0, 1e9),
    "optimize.final_position_tolerance_m": Range(1e-9, 10.0),
    "optimize.residual_velocity_m_s": Range(1e-9, 100.0),
    "optimize.residual_vibration_energy_J": Range(1e-12, 1e9),
    "optimize.settle_time_s": Range(1e-3, 3600.0),
    "optimize.min_duration_s": Range(1e-3, _DAY_S),
    "optimize.max_duration_s": Range(1e-3, _DAY_S),
    "optimize.collocation_degree": Range(3, 9),
    "optimize.intervals": Range(4, 400),
    "optimize.end_refinement_pieces": Range(0, 200),
    "optimize.end_refinement_split": Range(1, 32),
    "optimize.nlp_friction_speed_rad_s": Range(1e-6, 1e4),
    "optimize.nlp_friction_velocity_m_s": Range(1e-8, 100.0),
    "optimize.nlp_gear_loss_torque_Nm": Range(1e-6, 1e8),
    "optimize.surrogate_highpass_hz": Range(1e-3, 1e4),
    "optimize.max_velocity_m_s": Range(1e-6, 1e3),
    "optimize.max_acceleration_m_s2": Range(1e-6, 1e4),
    "optimize.max_jerk_m_s3": Range(1e-6, 1e6),
}

#: Plausible range of every numeric problem field, by dotted path (``[]`` for items).
PROBLEM_RANGES: Mapping[str, Range] = MappingProxyType(_RANGES)

_INDEX = re.compile(r"\[\d+\]")


def field_key(path: str) -> str:
    """The table key of a field path: ``a.b[3].c`` -> ``a.b[].c``."""
    return _INDEX.sub("[]", path)


def plausible_range(path: str, ranges: Mapping[str, Range] = PROBLEM_RANGES) -> Range | None:
    """The range of the field at ``path`` (indices allowed), or None if it has none."""
    return ranges.get(field_key(path))
