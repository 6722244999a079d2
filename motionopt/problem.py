"""Problem files: load a TOML problem definition, validate it once, freeze it.

A problem file holds the duty cycle, the limits, the plant parameters, and the fatigue
and metric settings of one machine. :func:`load_problem` reads it with the standard
library's :mod:`tomllib`, rejects unknown keys, missing keys, wrong types and
non-physical values with a :class:`~motionopt.errors.ProblemFileError` that names the
file, the field, the value and what was expected, and returns a frozen
:class:`Problem`. Nothing downstream re-validates or mutates it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from motionopt.errors import MotionOptError, ProblemFileError, SchemaError
from motionopt.profiles.duty import Dwell, Move
from motionopt.profiles.laws import BLEND_FRACTION_RANGE, LAW_NAMES

__all__ = [
    "Problem",
    "Travel",
    "ReferenceSpec",
    "DutyCycleSpec",
    "MotorParams",
    "DriveParams",
    "ControlParams",
    "BrakeParams",
    "CouplingParams",
    "GearboxParams",
    "DrumParams",
    "WireParams",
    "PayloadParams",
    "PlantParams",
    "FatigueParams",
    "MetricsParams",
    "OptimizeParams",
    "TableReader",
    "load_problem",
    "problem_from_dict",
    "read_problem_data",
]


_FOLDER_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9._-]{0,99}")


class TableReader:
    """Read typed, validated fields from one TOML table, then reject what is left.

    Parameters
    ----------
    table : mapping
        The parsed TOML table.
    file : str
        The file it came from, for error messages.
    path : str
        Dotted path of the table in the file (``""`` for the top level).
    ranges : mapping, optional
        Plausible ranges by field path (:data:`motionopt.ranges.PROBLEM_RANGES` for a
        problem file): every number and integer read is checked against its range, and
        a field without one is a :class:`~motionopt.errors.SchemaError`. None (sweep
        files): no plausibility check. Sub-tables inherit it.
    """

    def __init__(self, table: Any, file: str, path: str,
                 ranges: Mapping[str, Any] | None = None) -> None:
        if not isinstance(table, Mapping):
            raise ProblemFileError(file, path or "<top level>", table, "a table")
        self._table = dict(table)
        self._file = file
        self._path = path
        self._used: set[str] = set()
        self.ranges = ranges

    def item(self, table: Any, name: str) -> TableReader:
        """A reader of ``table`` at path ``name`` (an array item), with these ranges."""
        return TableReader(table, self._file, name, self.ranges)

    def _plausible(self, key: str, value: float) -> None:
        """Refuse a value outside the field's plausible range (see :mod:`motionopt.ranges`)."""
        if self.ranges is None:
            return
        from motionopt.ranges import field_key

        name = self._name(key)
        rng = self.ranges.get(field_key(name))
        if rng is None:
            raise SchemaError(
                f"{name}: a numeric field without a plausible range (a bug of motionopt:"
                " add it to motionopt/ranges.py)"
            )
        if value not in rng:
            raise self.error(key, value, f"a plausible value, {rng.text}")

    def _name(self, key: str) -> str:
        return f"{self._path}.{key}" if self._path else key

    def error(self, key: str, value: object, expected: str) -> ProblemFileError:
        """Build the one-line error for ``key`` of this table."""
        return ProblemFileError(self._file, self._name(key), value, expected)

    def has(self, key: str) -> bool:
        """Whether the table holds ``key``."""
        return key in self._table

    def raw(self, key: str, default: Any = ...) -> Any:
        """The raw value of ``key``; missing is an error unless a default is given."""
        self._used.add(key)
        if key not in self._table:
            if default is ...:
                raise self.error(key, "<missing>", "a value (the key is required)")
            return default
        return self._table[key]

    def number(
        self,
        key: str,
        *,
        low: float | None = None,
        high: float | None = None,
        low_open: bool = False,
        high_open: bool = False,
        default: float | None = None,
    ) -> float:
        """A finite real number within ``[low, high]`` (open ends as flagged)."""
        value = self.raw(key, ... if default is None else default)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(key, value, "a number")
        try:
            value = float(value)
        except OverflowError:  # a TOML integer beyond the float range
            raise self.error(key, value, "a finite number") from None
        if not math.isfinite(value):
            raise self.error(key, value, "a finite number")
        lo_txt = "" if low is None else f"{'>' if low_open else '>='} {low:g}"
        hi_txt = "" if high is None else f"{'<' if high_open else '<='} {high:g}"
        expected = "a number " + " and ".join(t for t in (lo_txt, hi_txt) if t)
        if low is not None and (value < low or (low_open and value == low)):
            raise self.error(key, value, expected)
        if high is not None and (value > high or (high_open and value == high)):
            raise self.error(key, value, expected)
        self._plausible(key, value)
        return value

    def positive(self, key: str, default: float | None = None) -> float:
        """A finite number > 0."""
        return self.number(key, low=0.0, low_open=True, default=default)

    def nonnegative(self, key: str, default: float | None = None) -> float:
        """A finite number >= 0."""
        return self.number(key, low=0.0, default=default)

    def integer(self, key: str, *, low: int | None = None, high: int | None = None) -> int:
        """An integer within ``[low, high]``."""
        value = self.raw(key)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, value, "an integer")
        if (low is not None and value < low) or (high is not None and value > high):
            rng = f"{'' if low is None else low}..{'' if high is None else high}"
            raise self.error(key, value, f"an integer in {rng}")
        self._plausible(key, value)
        return value

    def boolean(self, key: str) -> bool:
        """``true`` or ``false``."""
        value = self.raw(key)
        if not isinstance(value, bool):
            raise self.error(key, value, "true or false")
        return value

    def string(self, key: str, choices: tuple[str, ...] | None = None, default: Any = ...) -> str:
        """A string, one of ``choices`` when given."""
        value = self.raw(key, default)
        if not isinstance(value, str):
            raise self.error(key, value, "a string")
        if choices is not None and value not in choices:
            raise self.error(key, value, "one of " + ", ".join(repr(c) for c in choices))
        return value

    def folder_name(self, key: str) -> str:
        """A string usable as one folder name (a problem or sweep name names its result
        folder): up to 100 letters, digits, '.', '_' and '-', not starting with '.' or
        '-', so that no name reaches outside ``results/``."""
        value = self.string(key)
        if not _FOLDER_NAME.fullmatch(value):
            raise self.error(key, value, "a name usable as a folder: up to 100 letters, digits,"
                             " '.', '_' and '-', not starting with '.' or '-'")
        return value

    def table(self, key: str) -> TableReader:
        """A sub-table as a reader of its own."""
        return TableReader(self.raw(key), self._file, self._name(key), self.ranges)

    def finish(self) -> None:
        """Reject every key that no reader asked for."""
        unknown = sorted(set(self._table) - self._used)
        if unknown:
            key = unknown[0]
            raise self.error(key, self._table[key], "a known key (unknown keys are rejected)")


# --------------------------------------------------------------------------- sections


@dataclass(frozen=True)
class Travel:
    """Travel and the acceleration limit of the comparison rule.

    Attributes
    ----------
    nominal_travel_m : float
        Nominal vertical travel d_n [m].
    max_acceleration_fraction_per_s2 : float
        a_max as a fraction of d_n per s^2 (the paper: 0.05).
    """

    nominal_travel_m: float
    max_acceleration_fraction_per_s2: float

    @property
    def max_acceleration_m_s2(self) -> float:
        """a_max [m/s^2]."""
        return self.max_acceleration_fraction_per_s2 * self.nominal_travel_m


@dataclass(frozen=True)
class ReferenceSpec:
    """The motion law the machine runs, with its blend and cruise fractions."""

    law: str
    blend_fraction: float
    cruise_fraction: float


@dataclass(frozen=True)
class DutyCycleSpec:
    """Start position [m] and the ordered moves and dwells of one duty cycle."""

    start_position_m: float
    segments: tuple[Move | Dwell, ...]

    @property
    def duration_s(self) -> float:
        """Total duration of the cycle [s]."""
        return float(sum(s.duration_s for s in self.segments))

    @property
    def moves(self) -> tuple[Move, ...]:
        """The moves alone, in order."""
        return tuple(s for s in self.segments if isinstance(s, Move))


@dataclass(frozen=True)
class MotorParams:
    """One induction motor: T-equivalent per-phase values, rating and friction.

    The inverse-Gamma values used by the model are derived in
    :mod:`motionopt.plant.motor`. A ``[plant.motor]`` table takes one of two forms:

    - the circuit form: the T-equivalent values as published (``stator_resistance_ohm``
      ... ``rotor_inductance_H``) and the rating; ``rated_slip`` is optional and, when
      absent, is the slip at which the circuit delivers the rated power at rated
      voltage and frequency (:func:`motionopt.plant.equivalent_circuit.rated_operating_point`);
    - the nameplate form: ``rated_speed_rpm``, ``rated_current_A``, ``power_factor``,
      ``efficiency`` and ``breakdown_torque_Nm`` and/or ``starting_current_A`` instead of
      the circuit, which is estimated from them
      (:func:`motionopt.plant.equivalent_circuit.estimate_from_nameplate`) and stored
      here as the equivalent T circuit with all leakage on the stator side
      (``rotor_inductance_H = magnetizing_inductance_H``, which the inverse-Gamma
      conversion maps onto itself); the rated slip is the nameplate's.

    Attributes
    ----------
    form : str
        ``"circuit"`` or ``"nameplate"``: which form the file used.
    rated_slip_source : str
        ``"given"``, ``"equivalent circuit"`` or ``"nameplate"``: where the rated slip
        comes from.
    """

    stator_resistance_ohm: float
    rotor_resistance_ohm: float
    magnetizing_inductance_H: float
    stator_inductance_H: float
    rotor_inductance_H: float
    rotor_inertia_kgm2: float
    pole_pairs: int
    rated_power_W: float
    rated_voltage_V: float
    rated_frequency_Hz: float
    rated_slip: float
    coulomb_friction_Nm: float
    viscous_friction_Nms_per_rad: float
    form: str = "circuit"
    rated_slip_source: str = "given"

    @property
    def rated_speed_rad_s(self) -> float:
        """Rated mechanical speed [rad/s]."""
        return 2.0 * math.pi * self.rated_frequency_Hz * (1.0 - self.rated_slip) / self.pole_pairs

    @property
    def rated_torque_Nm(self) -> float:
        """Rated shaft torque [N m] = rated power / rated speed."""
        return self.rated_power_W / self.rated_speed_rad_s


@dataclass(frozen=True)
class DriveParams:
    """Variable-frequency drive (average-value inverter) of one motor."""

    dc_link_voltage_V: float
    current_limit_A: float

    @property
    def max_voltage_V(self) -> float:
        """Largest stator-voltage space-vector amplitude, U_dc/sqrt(3) [V]."""
        return self.dc_link_voltage_V / math.sqrt(3.0)


@dataclass(frozen=True)
class ControlParams:
    """Direct field-oriented control: speed PI, flux reference, current PI, observer."""

    speed_bandwidth_rad_s: float
    speed_damping_ratio: float
    load_torque_feedforward: bool
    current_bandwidth_rad_s: float
    flux_bandwidth_rad_s: float
    flux_slip: str
    min_flux_fraction: float
    #: Rated rotor flux (space-vector amplitude) [Wb]; optional key: when absent, the
    #: rotor flux of the motor's equivalent circuit at its rated point.
    rated_flux_Wb: float
    observer_rate_factor: float
    current_derivative_filter_s: float
    #: Gain in [0, 1] of the inertia (acceleration) torque feedforward
    #: ``gain * J_total * a_ref / k_load`` added to the speed PI's output (optional key,
    #: default 0: off, the speed loop alone, as a drive ships).
    acceleration_feedforward_gain: float
    #: Gain of the outer P position loop on the motor encoder [1/s] (optional key,
    #: default 0: no position loop, the drive follows the speed reference). At most half
    #: the speed bandwidth (cascade separation); w0/4 is the usual choice.
    position_gain_per_s: float


@dataclass(frozen=True)
class BrakeParams:
    """Spring-applied holding brake on the motor shaft, and the drive's brake sequence.

    Attributes
    ----------
    holding_torque_Nm : float
        Torque it holds at standstill (and slips at) [N m].
    stiffness_Nm_per_rad : float
        Torsional stiffness of the engaged brake's contact (pads, caliper, mounting) at
        the motor shaft [N m/rad].
    damping_ratio : float
        Damping ratio of the motor shaft's inertia on that stiffness (the contact's
        damping ``2 zeta sqrt(k J_shaft)``); >= 0.7 keeps the stiff mode well damped.
    release_lead_s, engage_lag_s : float
        The brake is commanded open this long before a move and closed this long after
        it [s].
    actuation_time_s : float
        Time the brake takes to open or close [s]: its holding torque ramps over it (at
        most ``release_lead_s``, so that it is open when the move starts).
    torque_off_in_dwells : bool
        Optional (default false: the drive holds the load in every dwell, brake closed
        as a backup). True: after the brake closes the drive ramps its torque to zero
        over ``torque_ramp_s`` and stays torque-free in the dwell (the usual hoist
        practice); before the brake opens it proves its torque, ramping it up against
        the closed brake over ``torque_ramp_s``.
    torque_ramp_s : float
        Optional (default 0.5 s): the drive's torque ramp of that sequence [s].
    """

    holding_torque_Nm: float
    stiffness_Nm_per_rad: float
    damping_ratio: float
    release_lead_s: float
    engage_lag_s: float
    actuation_time_s: float
    torque_off_in_dwells: bool
    torque_ramp_s: float


@dataclass(frozen=True)
class CouplingParams:
    """Torsional coupling between the motors and the gearbox input."""

    stiffness_Nm_per_rad: float
    damping_Nms_per_rad: float


@dataclass(frozen=True)
class GearboxParams:
    """Planetary gearbox: ratio (motor speed / drum speed), efficiency, inertias."""

    ratio: float
    efficiency: float
    input_inertia_kgm2: float
    brake_disc_inertia_kgm2: float


@dataclass(frozen=True)
class DrumParams:
    """Winch drum."""

    radius_m: float
    inertia_kgm2: float
    viscous_friction_Nms_per_rad: float


@dataclass(frozen=True)
class WireParams:
    """Hoisting wire over the sheave on the dolly (reeving ``falls``)."""

    axial_stiffness_N: float
    falls: int
    anchor_height_m: float
    fixed_length_m: float
    damping_ratio: float

    def paid_out_length_m(self, position_m: Any) -> Any:
        """Elastic wire length [m] with the dolly at ``position_m`` (numpy or CasADi)."""
        return self.fixed_length_m + self.falls * (self.anchor_height_m - position_m)


@dataclass(frozen=True)
class PayloadParams:
    """Gripper arm, dolly and drill pipe."""

    mass_kg: float
    guide_coulomb_friction_N: float
    guide_viscous_friction_Ns_per_m: float
    gravity_m_s2: float


@dataclass(frozen=True)
class PlantParams:
    """The whole drivetrain."""

    motor_count: int
    motor: MotorParams
    drive: DriveParams
    control: ControlParams
    brake: BrakeParams
    coupling: CouplingParams
    gearbox: GearboxParams
    drum: DrumParams
    wire: WireParams
    payload: PayloadParams

    @property
    def load_per_motor_rad(self) -> float:
        """Payload travel per radian of the motor shaft [m/rad]."""
        return self.drum.radius_m / (self.wire.falls * self.gearbox.ratio)

    @property
    def rated_torque_Nm(self) -> float:
        """Rated torque of all motors together at the gearbox input [N m]."""
        return self.motor_count * self.motor.rated_torque_Nm


@dataclass(frozen=True)
class FatigueParams:
    """S-N exponent b, ultimate load Su, which torque history is counted and its gate.

    ``hysteresis_fraction_of_rated``: hysteresis gate of the rainflow counting as a
    fraction of ``plant.rated_torque_Nm`` (reversals moving less than the gate are not
    counted; see :func:`motionopt.metrics.rainflow.filter_hysteresis`), in [0, 0.2].
    """

    exponent: float
    ultimate_torque_Nm: float
    torque_signal: str
    hysteresis_fraction_of_rated: float


@dataclass(frozen=True)
class MetricsParams:
    """Jerk-energy settings: which response, which differentiator, which grid."""

    jerk_signal: str
    differentiator_length: int
    sample_time_s: float
    nominal_jerk_m_s3: float


#: Default of ``[optimize] intervals``: 60 jerk values resolve the wire-payload mode
#: (2.6 Hz in the case study) with ~5 intervals a period over a 5 s move, and keep the
#: NLP at ~3000 variables (sub-second solves).
DEFAULT_INTERVALS = 60

@dataclass(frozen=True)
class OptimizeParams:
    """Limits and numerical settings of the trajectory optimiser (optional section).

    Attributes
    ----------
    max_motor_speed_rad_s : float
        Motor shaft speed limit [rad/s].
    max_gearbox_torque_Nm : float
        Gearbox input torque limit [N m].
    min_wire_tension_N : float
        Tension margin above slack [N].
    final_position_tolerance_m, residual_velocity_m_s : float
        End-of-move position error [m] and payload speed [m/s] allowed.
    residual_vibration_energy_J : float
        Wire-payload oscillation energy allowed at the end of the move [J].
    settle_time_s : float
        Time after the move counted in the metrics [s].
    min_duration_s, max_duration_s : float
        Bounds of the move duration [s].
    collocation_degree : int
        Radau collocation degree (3 to 9).
    surrogate_highpass_hz : float
        Corner of the high-pass that isolates vibration cycles in the damage surrogate [Hz].
    max_velocity_m_s, max_acceleration_m_s2, max_jerk_m_s3 : float or None
        The motion controller's limits on the reference's peak speed [m/s],
        acceleration [m/s^2] and jerk [m/s^3]; optional keys, None where the file sets
        none (the optimiser then leaves that peak free).
    intervals : int
        Intervals of the move in the collocation, each with one free reference jerk;
        optional, default :data:`DEFAULT_INTERVALS` (4 to 400).
    nlp_friction_speed_rad_s, nlp_friction_velocity_m_s, nlp_gear_loss_torque_Nm : float or None
        Widths of the smooth Coulomb friction (shafts [rad/s], guides [m/s]) and of the
        gear loss's |T| [N m] *inside the optimiser's NLP only* (the simulation that
        verifies every optimum keeps the plant's own); optional, None where the file
        sets none: then 1 % of the motor speed limit (and the payload speed it gives)
        and 0.1 % of the gearbox torque limit (see
        :func:`motionopt.optimize.nlp_model.nlp_smoothing` for why).
    end_refinement_pieces, end_refinement_split : int
        Local refinement of the collocation mesh where a move starts and stops: the
        first and the last ``end_refinement_pieces`` reference pieces are each
        collocated on ``end_refinement_split`` equal sub-intervals (the reference keeps
        one jerk a piece, on the uniform grid). Optional, default 0 and 1 (a uniform
        mesh). It lets narrow NLP friction widths resolve the stick and slip of the
        guides and shafts at the start and the stop, which decide the payload's jerk
        there (README, "Optimiser"); 0 to ``intervals // 2`` pieces, split 1 to 32.
    """

    max_motor_speed_rad_s: float
    max_gearbox_torque_Nm: float
    min_wire_tension_N: float
    final_position_tolerance_m: float
    residual_velocity_m_s: float
    residual_vibration_energy_J: float
    settle_time_s: float
    min_duration_s: float
    max_duration_s: float
    collocation_degree: int
    surrogate_highpass_hz: float
    max_velocity_m_s: float | None
    max_acceleration_m_s2: float | None
    max_jerk_m_s3: float | None
    intervals: int = DEFAULT_INTERVALS
    nlp_friction_speed_rad_s: float | None = None
    nlp_friction_velocity_m_s: float | None = None
    nlp_gear_loss_torque_Nm: float | None = None
    end_refinement_pieces: int = 0
    end_refinement_split: int = 1


#: Optional [optimize] keys: drive limits on the reference's peaks.
REFERENCE_LIMIT_KEYS: tuple[str, ...] = ("max_velocity_m_s", "max_acceleration_m_s2",
                                         "max_jerk_m_s3")

#: Optional [optimize] keys: the NLP's own smoothing widths.
NLP_SMOOTHING_KEYS: tuple[str, ...] = ("nlp_friction_speed_rad_s", "nlp_friction_velocity_m_s",
                                       "nlp_gear_loss_torque_Nm")


@dataclass(frozen=True)
class Problem:
    """A validated, frozen problem definition.

    Attributes
    ----------
    name : str
        Short name (used for result folders).
    description : str
        One line of prose.
    source : str
        The file it was loaded from ("<dict>" when built in memory).
    travel, reference, duty_cycle, plant, fatigue, metrics
        The sections of the file.
    """

    name: str
    description: str
    source: str
    travel: Travel
    reference: ReferenceSpec
    duty_cycle: DutyCycleSpec
    plant: PlantParams
    fatigue: FatigueParams
    metrics: MetricsParams
    optimize: OptimizeParams | None = None


# --------------------------------------------------------------------------- parsing

def _read_fields(cls: type, r: TableReader, rules: Mapping[str, Callable[[str], Any]]) -> Any:
    values = {name: rule(name) for name, rule in rules.items()}
    r.finish()
    return cls(**values)


def _parse_travel(r: TableReader) -> Travel:
    return _read_fields(
        Travel,
        r,
        {
            "nominal_travel_m": r.positive,
            "max_acceleration_fraction_per_s2": r.positive,
        },
    )


def _parse_reference(r: TableReader) -> ReferenceSpec:
    lo, hi = BLEND_FRACTION_RANGE
    return _read_fields(
        ReferenceSpec,
        r,
        {
            "law": lambda k: r.string(k, LAW_NAMES),
            "blend_fraction": lambda k: r.number(k, low=lo, high=hi, low_open=True),
            "cruise_fraction": lambda k: r.number(k, low=0.0, high=1.0, high_open=True),
        },
    )


def _parse_duty_cycle(r: TableReader, travel: Travel, reference: ReferenceSpec) -> DutyCycleSpec:
    from motionopt.profiles.sizing import comparison_duration

    start = r.number("start_position_m")
    raw = r.raw("segments")
    if not isinstance(raw, list) or not raw:
        raise r.error("segments", raw, "a non-empty array of tables")
    segments: list[Move | Dwell] = []
    for i, item in enumerate(raw):
        s = r.item(item, f"{r._name('segments')}[{i}]")
        kind = s.string("kind", ("move", "dwell"))
        if kind == "dwell":
            segments.append(Dwell(duration_s=s.positive("duration_s")))
        else:
            h = s.number("displacement_m")
            if h == 0.0:
                raise s.error("displacement_m", h, "a non-zero displacement")
            if s.has("duration_s"):
                duration = s.positive("duration_s")
            else:
                duration = comparison_duration(h, travel.max_acceleration_m_s2)
            segments.append(
                Move(
                    law=s.string("law", LAW_NAMES, default=reference.law),
                    displacement_m=h,
                    duration_s=duration,
                    blend_fraction=reference.blend_fraction,
                    cruise_fraction=reference.cruise_fraction,
                )
            )
        s.finish()
    r.finish()
    return DutyCycleSpec(start_position_m=start, segments=tuple(segments))


def _parse_plant(r: TableReader) -> PlantParams:
    motor_count = r.integer("motor_count", low=1, high=8)

    motor = _parse_motor(r.table("motor"))

    d = r.table("drive")
    drive = _read_fields(
        DriveParams, d, {"dc_link_voltage_V": d.positive, "current_limit_A": d.positive}
    )

    c = r.table("control")
    control = _read_fields(
        ControlParams,
        c,
        {
            "speed_bandwidth_rad_s": c.positive,
            "speed_damping_ratio": lambda k: c.number(k, low=0.3, high=5.0),
            "load_torque_feedforward": c.boolean,
            "current_bandwidth_rad_s": c.positive,
            "flux_bandwidth_rad_s": c.positive,
            "flux_slip": lambda k: c.string(k, ("rated", "critical")),
            "min_flux_fraction": lambda k: c.number(k, low=0.05, high=1.0),
            "rated_flux_Wb": lambda k: c.positive(k) if c.has(k) else _rated_flux(motor),
            "observer_rate_factor": lambda k: c.number(k, low=0.0, high=50.0, low_open=True),
            "current_derivative_filter_s": c.positive,
            "acceleration_feedforward_gain": lambda k: c.number(k, low=0.0, high=1.0,
                                                                default=0.0),
            "position_gain_per_s": lambda k: c.nonnegative(k, default=0.0),
        },
    )
    if control.position_gain_per_s > 0.5 * control.speed_bandwidth_rad_s:
        raise c.error(
            "position_gain_per_s",
            control.position_gain_per_s,
            f"<= speed_bandwidth_rad_s / 2 = {0.5 * control.speed_bandwidth_rad_s:g} 1/s "
            "(cascade: the position loop must be slower than the speed loop)",
        )
    # Loop separation: each inner loop must be faster than the loop around it, or the
    # cascade tuning rules do not hold and the closed loop can go unstable.
    if control.current_bandwidth_rad_s <= 5.0 * control.flux_bandwidth_rad_s:
        raise c.error(
            "current_bandwidth_rad_s",
            control.current_bandwidth_rad_s,
            f"> 5 x flux_bandwidth_rad_s = {5.0 * control.flux_bandwidth_rad_s:g} (cascade)",
        )
    if control.current_bandwidth_rad_s <= 10.0 * control.speed_bandwidth_rad_s:
        raise c.error(
            "current_bandwidth_rad_s",
            control.current_bandwidth_rad_s,
            f"> 10 x speed_bandwidth_rad_s = {10.0 * control.speed_bandwidth_rad_s:g} (cascade)",
        )
    if control.current_derivative_filter_s * control.current_bandwidth_rad_s >= 1.0:
        raise c.error(
            "current_derivative_filter_s",
            control.current_derivative_filter_s,
            f"< 1/current_bandwidth_rad_s = {1.0 / control.current_bandwidth_rad_s:g} s",
        )

    b = r.table("brake")
    brake = _read_fields(
        BrakeParams,
        b,
        {
            "holding_torque_Nm": b.positive,
            "stiffness_Nm_per_rad": b.positive,
            "damping_ratio": lambda k: b.number(k, low=0.1, high=10.0),
            "release_lead_s": b.nonnegative,
            "engage_lag_s": b.nonnegative,
            "actuation_time_s": b.positive,
            "torque_off_in_dwells": lambda k: b.boolean(k) if b.has(k) else False,
            "torque_ramp_s": lambda k: b.positive(k, default=0.5),
        },
    )
    if brake.actuation_time_s > brake.release_lead_s:
        raise b.error("actuation_time_s", brake.actuation_time_s,
                      f"<= release_lead_s = {brake.release_lead_s:g} s (the brake must be "
                      "open when the move starts)")
    cp = r.table("coupling")
    coupling = _read_fields(
        CouplingParams,
        cp,
        {"stiffness_Nm_per_rad": cp.positive, "damping_Nms_per_rad": cp.nonnegative},
    )
    g = r.table("gearbox")
    gearbox = _read_fields(
        GearboxParams,
        g,
        {
            "ratio": g.positive,
            "efficiency": lambda k: g.number(k, low=0.0, high=1.0, low_open=True),
            "input_inertia_kgm2": g.positive,
            "brake_disc_inertia_kgm2": g.nonnegative,
        },
    )
    dr = r.table("drum")
    drum = _read_fields(
        DrumParams,
        dr,
        {
            "radius_m": dr.positive,
            "inertia_kgm2": dr.positive,
            "viscous_friction_Nms_per_rad": dr.nonnegative,
        },
    )
    w = r.table("wire")
    wire = _read_fields(
        WireParams,
        w,
        {
            "axial_stiffness_N": w.positive,
            "falls": lambda k: w.integer(k, low=1, high=16),
            "anchor_height_m": w.positive,
            "fixed_length_m": w.nonnegative,
            "damping_ratio": lambda k: w.number(k, low=0.0, high=1.0),
        },
    )
    p = r.table("payload")
    payload = _read_fields(
        PayloadParams,
        p,
        {
            "mass_kg": p.positive,
            "guide_coulomb_friction_N": p.nonnegative,
            "guide_viscous_friction_Ns_per_m": p.nonnegative,
            "gravity_m_s2": p.positive,
        },
    )
    r.finish()
    plant = PlantParams(
        motor_count=motor_count,
        motor=motor,
        drive=drive,
        control=control,
        brake=brake,
        coupling=coupling,
        gearbox=gearbox,
        drum=drum,
        wire=wire,
        payload=payload,
    )
    _check_drive_capability(plant, d, c)
    return plant


#: Keys of the nameplate form of [plant.motor] (see MotorParams).
NAMEPLATE_KEYS: tuple[str, ...] = ("rated_speed_rpm", "rated_current_A", "power_factor",
                                   "efficiency", "breakdown_torque_Nm", "starting_current_A")


def _parse_motor(m: TableReader) -> MotorParams:
    """[plant.motor] in its circuit or its nameplate form (see :class:`MotorParams`)."""
    from motionopt.plant import equivalent_circuit as ec

    common = {
        "rotor_inertia_kgm2": m.positive("rotor_inertia_kgm2"),
        "rated_power_W": m.positive("rated_power_W"),
        "rated_voltage_V": m.positive("rated_voltage_V"),
        "rated_frequency_Hz": m.positive("rated_frequency_Hz"),
        "coulomb_friction_Nm": m.nonnegative("coulomb_friction_Nm"),
        "viscous_friction_Nms_per_rad": m.nonnegative("viscous_friction_Nms_per_rad"),
    }
    if m.has("rated_current_A"):
        return _parse_nameplate_motor(m, common)
    circuit = {
        "stator_resistance_ohm": m.positive("stator_resistance_ohm"),
        "rotor_resistance_ohm": m.positive("rotor_resistance_ohm"),
        "magnetizing_inductance_H": m.positive("magnetizing_inductance_H"),
        "stator_inductance_H": m.positive("stator_inductance_H"),
        "rotor_inductance_H": m.positive("rotor_inductance_H"),
        "pole_pairs": m.integer("pole_pairs", low=1, high=32),
    }
    # Leakage must be positive: Ls > Lm (else the inverse-Gamma L_sigma <= 0) and
    # Lr >= Lm (Lr = Lm: an inverse-Gamma circuit given as a T circuit).
    lm = circuit["magnetizing_inductance_H"]
    if circuit["stator_inductance_H"] <= lm:
        raise m.error("stator_inductance_H", circuit["stator_inductance_H"],
                      f"an inductance > magnetizing_inductance_H = {lm} (positive leakage)")
    if circuit["rotor_inductance_H"] < lm:
        raise m.error("rotor_inductance_H", circuit["rotor_inductance_H"],
                      f"an inductance >= magnetizing_inductance_H = {lm} (no negative leakage)")
    source = "given"
    if m.has("rated_slip"):
        slip = m.number("rated_slip", low=0.0, high=0.2, low_open=True)
    else:
        source = "equivalent circuit"
        c = _circuit_of(circuit, common)
        try:
            slip = ec.rated_operating_point(c, common["rated_power_W"], common["rated_voltage_V"],
                                            common["rated_frequency_Hz"]).slip
        except MotionOptError as exc:
            raise m.error("rated_power_W", common["rated_power_W"], str(exc)) from None
    m.finish()
    return MotorParams(**circuit, **common, rated_slip=slip, form="circuit",
                       rated_slip_source=source)


def _parse_nameplate_motor(m: TableReader, common: dict[str, Any]) -> MotorParams:
    """The nameplate form: estimate the circuit, store it as a T circuit (see MotorParams)."""
    from motionopt.plant import equivalent_circuit as ec

    f = common["rated_frequency_Hz"]
    speed = m.positive("rated_speed_rpm")
    if m.has("pole_pairs"):
        pole_pairs = m.integer("pole_pairs", low=1, high=32)
    else:
        pole_pairs = max(1, round(60.0 * f / speed))
    sync = 60.0 * f / pole_pairs
    if not 0.0 < (sync - speed) / sync <= 0.2:
        raise m.error("rated_speed_rpm", speed,
                      f"a speed within 20 % below the synchronous {sync:g} 1/min "
                      f"({pole_pairs} pole pairs at {f:g} Hz)")
    plate = ec.Nameplate(
        power_W=common["rated_power_W"],
        voltage_V=common["rated_voltage_V"],
        frequency_Hz=f,
        speed_rpm=speed,
        current_A=m.positive("rated_current_A"),
        power_factor=m.number("power_factor", low=0.0, high=1.0, low_open=True, high_open=True),
        efficiency=m.number("efficiency", low=0.0, high=1.0, low_open=True, high_open=True),
        pole_pairs=pole_pairs,
        breakdown_torque_Nm=m.positive("breakdown_torque_Nm")
        if m.has("breakdown_torque_Nm") else None,
        starting_current_A=m.positive("starting_current_A")
        if m.has("starting_current_A") else None,
    )
    m.finish()
    if plate.breakdown_torque_Nm is None and plate.starting_current_A is None:
        raise m.error("breakdown_torque_Nm", "<missing>",
                      "breakdown_torque_Nm or starting_current_A (the nameplate alone leaves "
                      "the leakage inductance undetermined)")
    try:
        c = ec.estimate_from_nameplate(plate, common["coulomb_friction_Nm"],
                                       common["viscous_friction_Nms_per_rad"])
    except MotionOptError as exc:
        raise m.error("rated_current_A", plate.current_A, f"consistent nameplate data: {exc}") \
            from None
    return MotorParams(
        stator_resistance_ohm=c.Rs, rotor_resistance_ohm=c.RR,
        magnetizing_inductance_H=c.LM, stator_inductance_H=c.LM + c.Lsig,
        rotor_inductance_H=c.LM, pole_pairs=pole_pairs, rated_slip=plate.slip,
        form="nameplate", rated_slip_source="nameplate", **common,
    )


def _circuit_of(circuit: Mapping[str, Any], common: Mapping[str, Any]) -> Any:
    """The inverse-Gamma CircuitParams of the circuit form's values."""
    from motionopt.plant import equivalent_circuit as ec

    rs, rr, lm, lsig = ec.inverse_gamma_from_t_values(
        circuit["stator_resistance_ohm"], circuit["rotor_resistance_ohm"],
        circuit["magnetizing_inductance_H"], circuit["stator_inductance_H"],
        circuit["rotor_inductance_H"])
    return ec.CircuitParams(rs, rr, lm, lsig, circuit["pole_pairs"],
                            common["coulomb_friction_Nm"], common["viscous_friction_Nms_per_rad"])


def motor_circuit(motor: MotorParams) -> Any:
    """The motor's inverse-Gamma :class:`~motionopt.plant.equivalent_circuit.CircuitParams`."""
    return _circuit_of(vars(motor), vars(motor))


def _rated_flux(motor: MotorParams) -> float:
    """Rotor-flux amplitude of the circuit at its rated point (rated power, voltage,
    frequency and slip) [Wb]: the default of ``plant.control.rated_flux_Wb``."""
    from motionopt.plant import equivalent_circuit as ec

    op = ec.operating_point(motor_circuit(motor), motor.rated_voltage_V,
                            motor.rated_frequency_Hz, motor.rated_slip)
    return op.flux_Wb


def _check_drive_capability(plant: PlantParams, d: TableReader, c: TableReader) -> None:
    """Cross-table plant checks: the drive can magnetise, spin and control the motor."""
    m, ctl = plant.motor, plant.control
    lm_inv_gamma = m.magnetizing_inductance_H**2 / m.rotor_inductance_H
    # Magnetising current at rated flux; the DFOC gives i_d priority up to 90 % of the
    # limit and needs the rest of the current circle for torque.
    i_mag = ctl.rated_flux_Wb / lm_inv_gamma
    if i_mag >= 0.9 * plant.drive.current_limit_A:
        raise d.error(
            "current_limit_A",
            plant.drive.current_limit_A,
            f"> magnetising current at rated flux / 0.9 = {i_mag / 0.9:.4g} A",
        )
    # Back-EMF at rated flux and rated supply frequency must fit under U_dc/sqrt(3).
    emf = 2.0 * math.pi * m.rated_frequency_Hz * ctl.rated_flux_Wb
    if emf >= plant.drive.max_voltage_V:
        raise d.error(
            "dc_link_voltage_V",
            plant.drive.dc_link_voltage_V,
            f"> sqrt(3) x rated back-EMF = {math.sqrt(3.0) * emf:.4g} V",
        )
    # A speed loop faster than a quarter of the shaft's torsional mode destabilises the
    # two-mass system (the bandwidth tuning assumes a rigid shaft).
    from motionopt.plant.drivetrain import torsional_mode_rad_s

    w_torsion = torsional_mode_rad_s(plant)
    if ctl.speed_bandwidth_rad_s >= 0.25 * w_torsion:
        raise c.error(
            "speed_bandwidth_rad_s",
            ctl.speed_bandwidth_rad_s,
            f"< torsional mode / 4 = {0.25 * w_torsion:.4g} rad/s (two-mass stability)",
        )


def _parse_fatigue(r: TableReader) -> FatigueParams:
    return _read_fields(
        FatigueParams,
        r,
        {
            "exponent": lambda k: r.number(k, low=1.0, high=30.0),
            "ultimate_torque_Nm": r.positive,
            "torque_signal": lambda k: r.string(k, ("gearbox_input", "motor")),
            "hysteresis_fraction_of_rated": lambda k: r.number(k, low=0.0, high=0.2),
        },
    )


def _parse_metrics(r: TableReader) -> MetricsParams:
    def length(k: str) -> int:
        n = r.integer(k, low=5, high=11)
        if n % 2 == 0:
            raise r.error(k, n, "an odd integer in 5..11")
        return n

    return _read_fields(
        MetricsParams,
        r,
        {
            "jerk_signal": lambda k: r.string(k, ("payload", "motor")),
            "differentiator_length": length,
            "sample_time_s": lambda k: r.number(k, low=1e-5, high=0.1),
            "nominal_jerk_m_s3": r.positive,
        },
    )


def _parse_optimize(r: TableReader) -> OptimizeParams:
    params = _read_fields(
        OptimizeParams,
        r,
        {
            "max_motor_speed_rad_s": r.positive,
            "max_gearbox_torque_Nm": r.positive,
            "min_wire_tension_N": r.nonnegative,
            "final_position_tolerance_m": r.positive,
            "residual_velocity_m_s": r.positive,
            "residual_vibration_energy_J": r.positive,
            "settle_time_s": r.positive,
            "min_duration_s": r.positive,
            "max_duration_s": r.positive,
            "collocation_degree": lambda k: r.integer(k, low=3, high=9),
            "surrogate_highpass_hz": r.positive,
            **{key: (lambda k: r.positive(k) if r.has(k) else None)
               for key in (*REFERENCE_LIMIT_KEYS, *NLP_SMOOTHING_KEYS)},
            "intervals": lambda k: (r.integer(k, low=4, high=400) if r.has(k)
                                    else DEFAULT_INTERVALS),
            "end_refinement_pieces": lambda k: (r.integer(k, low=0, high=200) if r.has(k)
                                                else 0),
            "end_refinement_split": lambda k: (r.integer(k, low=1, high=32) if r.has(k)
                                               else 1),
        },
    )
    if params.max_duration_s <= params.min_duration_s:
        raise r.error("max_duration_s", params.max_duration_s, "a duration > min_duration_s")
    if params.end_refinement_pieces > params.intervals // 2:
        raise r.error("end_refinement_pieces", params.end_refinement_pieces,
                      f"at most intervals // 2 = {params.intervals // 2} pieces")
    return params


def _check_geometry(problem: Problem, file: str) -> None:
    """Cross-section checks: the travel must stay below the anchor and above ground."""
    x = problem.duty_cycle.start_position_m
    top = problem.plant.wire.anchor_height_m
    for i, seg in enumerate(problem.duty_cycle.segments):
        if isinstance(seg, Move):
            x += seg.displacement_m
            if not 0.0 <= x < top:
                raise ProblemFileError(
                    file,
                    f"duty_cycle.segments[{i}].displacement_m",
                    seg.displacement_m,
                    f"a move that keeps the dolly in [0, {top:g}) m (it would reach {x:g} m)",
                )


def problem_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Problem:
    """Validate a parsed problem (as from :func:`tomllib.load`) and freeze it.

    Parameters
    ----------
    data : mapping
        The TOML document as nested dicts.
    source : str
        Name of the file for error messages.

    Returns
    -------
    Problem

    Raises
    ------
    ProblemFileError
        On the first invalid field.
    """
    from motionopt.ranges import PROBLEM_RANGES

    top = TableReader(data, source, "", PROBLEM_RANGES)
    head = top.table("problem")
    name = head.folder_name("name")
    description = head.string("description", default="")
    head.finish()
    travel = _parse_travel(top.table("travel"))
    reference = _parse_reference(top.table("reference"))
    duty = _parse_duty_cycle(top.table("duty_cycle"), travel, reference)
    plant = _parse_plant(top.table("plant"))
    fatigue = _parse_fatigue(top.table("fatigue"))
    metrics = _parse_metrics(top.table("metrics"))
    optimize = _parse_optimize(top.table("optimize")) if top.has("optimize") else None
    top.finish()
    problem = Problem(
        name=name,
        description=description,
        source=source,
        travel=travel,
        reference=reference,
        duty_cycle=duty,
        plant=plant,
        fatigue=fatigue,
        metrics=metrics,
        optimize=optimize,
    )
    _check_geometry(problem, source)
    from motionopt.budget import check_problem_size

    check_problem_size(problem)
    return problem


def read_problem_data(path: str | Path) -> dict[str, Any]:
    """Parse a TOML problem file into nested dicts, without validating it.

    Sweeps patch this data and hand it to :func:`problem_from_dict`, so that every
    varied problem is validated exactly like a file. The file comes in through
    :func:`motionopt.fileio.read_toml_input` (a regular file, size-capped, UTF-8,
    nesting bounded).

    Raises
    ------
    ProblemFileError
        If the file is missing, not a regular file, too large, not UTF-8, not valid
        TOML or nested too deep.
    """
    from motionopt.fileio import read_toml_input

    return read_toml_input(path, what="problem file")


def load_problem(path: str | Path) -> Problem:
    """Load and validate a TOML problem file.

    Parameters
    ----------
    path : str or Path
        The problem file.

    Returns
    -------
    Problem

    Raises
    ------
    ProblemFileError
        If the file is missing, is not valid TOML, or holds an invalid field.
    """
    return problem_from_dict(read_problem_data(path), str(path))
