"""Problem-file loading: the case study loads; every kind of broken file is rejected."""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path

import pytest

from motionopt.cli import main
from motionopt.errors import MotionOptError, ProblemFileError
from motionopt.problem import load_problem, problem_from_dict, read_problem_data

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "problems" / "vpr_gripper_arm.toml"


@pytest.fixture(scope="module")
def case_data() -> dict:
    return read_problem_data(CASE)


def test_case_study_loads_with_paper_limit():
    p = load_problem(CASE)
    # Paper Sec. VII: a_max = 5 % of the nominal travel per s^2.
    assert p.travel.max_acceleration_m_s2 == pytest.approx(0.05 * p.travel.nominal_travel_m)
    # About 100 s of hoisting and lowering.
    assert 95.0 <= p.duty_cycle.duration_s <= 105.0
    moves = p.duty_cycle.moves
    assert any(m.displacement_m > 0 for m in moves) and any(m.displacement_m < 0 for m in moves)
    # The comparison rule: T of the constant-acceleration law at a_max, 4 h / T^2 = a_max.
    for m in moves:
        assert 4.0 * abs(m.displacement_m) / m.duration_s**2 == pytest.approx(
            p.travel.max_acceleration_m_s2
        )


def test_rated_torque_from_power_and_slip():
    m = load_problem(CASE).plant.motor
    w = 2 * math.pi * m.rated_frequency_Hz * (1 - m.rated_slip) / m.pole_pairs
    assert m.rated_torque_Nm == pytest.approx(m.rated_power_W / w)
    # The case study gives no rated slip: it is the equivalent circuit's, the slip at
    # which the motor delivers its rated power at rated voltage and frequency.
    from motionopt.plant.equivalent_circuit import operating_point
    from motionopt.problem import motor_circuit

    op = operating_point(motor_circuit(m), m.rated_voltage_V, m.rated_frequency_Hz,
                         m.rated_slip)
    assert op.shaft_power_W == pytest.approx(m.rated_power_W, rel=1e-9)


def _set(data: dict, path: str, value) -> dict:
    d = copy.deepcopy(data)
    node = d
    keys = path.split(".")
    for k in keys[:-1]:
        node = node[int(k)] if k.isdigit() else node[k]
    last = keys[-1]
    if value is _DELETE:
        del node[last]
    else:
        node[last] = value
    return d


class _Delete:
    """Marks a field to delete; its fixed repr keeps the test ids the same in every
    process (pytest-xdist's workers must collect the same names)."""

    def __repr__(self) -> str:
        return "<deleted>"


_DELETE = _Delete()

# (field, value, text the message must contain)
BROKEN = [
    ("travel.nominal_travel_m", -20.0, "> 0"),
    ("travel.nominal_travel_m", "20", "a number"),
    ("travel.nominal_travel_m", _DELETE, "required"),
    ("travel.bogus_key", 1.0, "unknown keys"),
    ("reference.law", "linear", "one of"),
    ("reference.blend_fraction", 0.4, "<= 0.25"),
    ("reference.blend_fraction", 0.0, "> 0"),
    ("reference.cruise_fraction", 1.0, "< 1"),
    ("duty_cycle.segments", [], "non-empty"),
    ("duty_cycle.segments.1.kind", "teleport", "one of"),
    ("duty_cycle.segments.1.displacement_m", 0.0, "non-zero"),
    ("duty_cycle.segments.1.displacement_m", 40.0, "keeps the dolly"),
    ("duty_cycle.segments.0.duration_s", -1.0, "> 0"),
    ("duty_cycle.segments.0.speed", 1.0, "unknown keys"),
    ("plant.motor_count", 0, "an integer in 1..8"),
    ("plant.motor_count", 2.5, "an integer"),
    ("plant.motor.rotor_inertia_kgm2", -1.25, "> 0"),
    ("plant.motor.stator_resistance_ohm", 0.0, "> 0"),
    ("plant.motor.stator_inductance_H", 0.01, "positive leakage"),
    ("plant.motor.pole_pairs", 0, "an integer in 1..32"),
    ("plant.motor.rated_slip", 0.5, "<= 0.2"),
    ("plant.control.load_torque_feedforward", 1, "true or false"),
    ("plant.control.flux_slip", "zero", "one of"),
    ("plant.control.current_bandwidth_rad_s", 50.0, "cascade"),
    ("plant.control.speed_bandwidth_rad_s", 200.0, "cascade"),
    ("plant.control.speed_damping_ratio", 0.0, ">= 0.3"),
    ("plant.control.current_derivative_filter_s", 0.01, "< 1/current_bandwidth"),
    ("plant.gearbox.efficiency", 1.2, "<= 1"),
    ("plant.wire.falls", 0, "an integer in 1..16"),
    ("plant.payload.mass_kg", float("inf"), "finite"),
    ("plant.payload.mass_kg", float("nan"), "finite"),
    ("fatigue.exponent", 0.5, ">= 1"),
    ("fatigue.torque_signal", "brake", "one of"),
    ("fatigue.hysteresis_fraction_of_rated", -0.001, ">= 0"),
    ("fatigue.hysteresis_fraction_of_rated", 0.3, "<= 0.2"),
    ("fatigue.hysteresis_fraction_of_rated", _DELETE, "required"),
    ("metrics.differentiator_length", 8, "odd"),
    ("metrics.jerk_signal", "drum", "one of"),
    ("optimize.max_jerk_m_s3", 0.0, "> 0"),
    ("optimize.collocation_degree", 2, "an integer in 3..9"),
    ("optimize.end_refinement_split", 0, "an integer in 1..32"),
    ("optimize.end_refinement_pieces", 1.5, "an integer"),
    ("optimize.end_refinement_pieces", 31, "at most intervals // 2 = 30"),
    ("optimize.max_velocity_m_s", "fast", "a number"),
    ("optimize.max_acceleration_m_s2", float("inf"), "finite"),
    ("unknown_section", {"a": 1}, "unknown keys"),
]


@pytest.mark.parametrize("field,value,expected", BROKEN, ids=[f"{b[0]}={b[1]!r}" for b in BROKEN])
def test_broken_field_is_rejected_with_one_line(case_data, field, value, expected):
    data = _set(case_data, field, value)
    with pytest.raises(ProblemFileError) as info:
        problem_from_dict(data, "broken.toml")
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith("broken.toml: ")
    assert expected in msg
    # The field path is named (list indices in brackets).
    head = field.split(".")[0]
    assert head in msg


def _write_toml(path: Path, data: dict) -> None:
    """A tiny TOML writer for the test (tables, arrays of inline tables, scalars)."""

    def scalar(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v.replace('"', '\\"') + '"'
        if isinstance(v, float):
            return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else "inf")
        if isinstance(v, list):
            return "[" + ", ".join(scalar(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {scalar(x)}" for k, x in v.items()) + " }"
        return str(v)

    lines: list[str] = []

    def table(prefix: str, d: dict) -> None:
        subs = {k: v for k, v in d.items() if isinstance(v, dict)}
        plain = {k: v for k, v in d.items() if not isinstance(v, dict)}
        if prefix:
            lines.append(f"[{prefix}]")
        for k, v in plain.items():
            lines.append(f"{k} = {scalar(v)}")
        for k, v in subs.items():
            table(f"{prefix}.{k}" if prefix else k, v)

    table("", data)
    path.write_text("\n".join(lines) + "\n")


def test_toml_writer_round_trips(case_data, tmp_path):
    f = tmp_path / "copy.toml"
    _write_toml(f, case_data)
    assert tomllib.loads(f.read_text()) == case_data


@pytest.mark.parametrize("field,value,expected", BROKEN[:8] + BROKEN[16:20])
def test_cli_check_exits_2_with_one_line(case_data, tmp_path, capsys, field, value, expected):
    f = tmp_path / "bad.toml"
    _write_toml(f, _set(case_data, field, value))
    rc = main(["check", str(f)])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    assert str(f) in err and expected in err


def test_cli_check_missing_and_malformed_files(tmp_path, capsys):
    assert main(["check", str(tmp_path / "nope.toml")]) == 2
    assert "an existing file" in capsys.readouterr().err
    bad = tmp_path / "syntax.toml"
    bad.write_text("[travel\nnominal_travel_m = 1\n")
    assert main(["check", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "valid TOML" in err and err.count("\n") == 1


def test_cli_check_good_file(capsys):
    assert main(["check", str(CASE)]) == 0
    out = capsys.readouterr().out
    assert "OK" in out and "move 0" in out


def test_errors_subclass_builtins():
    err = ProblemFileError("f.toml", "a.b", 1, "x")
    assert isinstance(err, MotionOptError) and isinstance(err, ValueError)


def test_drive_limits_on_the_reference_are_optional(case_data):
    assert load_problem(CASE).optimize.max_jerk_m_s3 is None
    data = _set(case_data, "optimize.max_jerk_m_s3", 12.5)
    opt = problem_from_dict(data, "limited.toml").optimize
    assert (opt.max_velocity_m_s, opt.max_acceleration_m_s2, opt.max_jerk_m_s3) == (
        None, None, 12.5)
