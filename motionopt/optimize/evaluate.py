"""Exact evaluation of one design: full simulation of the move window, exact metrics.

This is the referee of every optimum: the design's reference is simulated with
:func:`motionopt.plant.simulate.simulate` over :class:`~motionopt.optimize.window.MoveWindow`,
and the metrics are computed on the samples of ``[0, T + settle_time_s]``: jerk energy
of the payload velocity (Holoborodko differentiator of the problem's length, normalised
by ``j_n^2 T_ref``), rainflow + Goodman + Miner damage of the counted torque, the damage
surrogate on the same samples, and the end-of-move residuals.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from motionopt.optimize.family import FamilyParams, FamilyTrajectory
from motionopt.optimize.surrogate import SurrogateSettings, damage_surrogate
from motionopt.optimize.window import MoveCase, MoveWindow, oscillation_energy
from motionopt.problem import REFERENCE_LIMIT_KEYS

__all__ = ["DesignEvaluation", "REFERENCE_LIMITS", "evaluate_design", "evaluate_trajectory",
           "limit_margins", "limit_values", "reference_limits", "surrogate_for"]

#: The drive's limits on the reference: ``(check name, [optimize] key, peak index)``,
#: the peak index into ``(v_max, a_max, j_max)``.
REFERENCE_LIMITS: tuple[tuple[str, str, int], ...] = tuple(
    (name, key, k) for k, (name, key) in enumerate(zip(
        ("reference_velocity_m_s", "reference_acceleration_m_s2", "reference_jerk_m_s3"),
        REFERENCE_LIMIT_KEYS, strict=True)))


def reference_limits(problem: Any) -> list[tuple[str, int, float]]:
    """``(check name, peak index, limit)`` of each drive limit the problem sets."""
    o = problem.optimize
    return [(name, k, getattr(o, key)) for name, key, k in REFERENCE_LIMITS
            if getattr(o, key) is not None]


@dataclass(frozen=True)
class DesignEvaluation:
    """Exact metrics of one simulated move.

    Attributes
    ----------
    success : bool
        The simulation ran and every metric is finite.
    status : str
        "ok" or what failed.
    model : str
        Plant model simulated ("full" or "reduced").
    move_duration_s : float
        Move duration T [s].
    jerk_energy_normalized : float
        Payload jerk energy / (j_n^2 T_ref) [-].
    damage_normalized : float
        The paper's DTN (mean per cycle) [-].
    damage_miner : float
        Miner sum in rated-cycle equivalents [-].
    damage_surrogate : float
        The smooth surrogate on the same samples [-].
    final_position_error_m, final_velocity_m_s, residual_vibration_energy_J : float
        At t = T.
    peak_current_A, peak_voltage_ratio, peak_motor_speed_rad_s, min_wire_tension_N : float
        Extremes over the window.
    peak_torque_limit_ratio, peak_gearbox_torque_Nm : float
        Largest |torque demand / torque limit| of the speed controller [-] and largest
        |gearbox input torque| [N m] over the window.
    feasible : bool
        Within every limit of the problem's [optimize] section and the drive.
    violations : tuple of str
        The limits exceeded.
    v_max_m_s, a_max_m_s2, j_max_m_s3 : float
        The reference's peaks (its drive limits).
    torque_history : tuple of ndarray or None
        ``(t [s], gearbox input torque [N m])`` of the simulation over ``[0, T +
        settle_time_s]`` (None when it failed); not part of :meth:`metrics`.
    """

    success: bool
    status: str
    model: str
    move_duration_s: float
    jerk_energy_normalized: float
    damage_normalized: float
    damage_miner: float
    damage_surrogate: float
    final_position_error_m: float
    final_velocity_m_s: float
    residual_vibration_energy_J: float
    peak_current_A: float
    peak_voltage_ratio: float
    peak_motor_speed_rad_s: float
    min_wire_tension_N: float
    feasible: bool
    violations: tuple[str, ...]
    v_max_m_s: float
    a_max_m_s2: float
    j_max_m_s3: float
    peak_torque_limit_ratio: float = float("nan")
    peak_gearbox_torque_Nm: float = float("nan")
    torque_history: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False,
                                                                   compare=False)

    def metrics(self) -> dict[str, Any]:
        """The scalar fields as a dict (JSON/CSV)."""
        return {k: v for k, v in self.__dict__.items()
                if k not in ("violations", "torque_history")} | {
            "violations": list(self.violations)
        }


def limit_margins(problem: Any, ev: DesignEvaluation) -> dict[str, float]:
    """Normalised margins (>= 0: met) of the limits an evaluation measures a value for.

    Keys are the names of ``ev.violations`` (the drive limits on the reference only where
    the problem sets them). The wire-tension margin is relative to
    ``max(min_wire_tension_N, 1 N)`` (a zero minimum is allowed).
    """
    o, drive = problem.optimize, problem.plant.drive
    peaks = (ev.v_max_m_s, ev.a_max_m_s2, ev.j_max_m_s3)
    drive_limits = {name: 1.0 - peaks[k] / limit for name, k, limit in reference_limits(problem)}
    return drive_limits | {
        "current_A": 1.0 - ev.peak_current_A / drive.current_limit_A,
        "voltage_limit_ratio": 1.0 - ev.peak_voltage_ratio,
        "motor_speed_rad_s": 1.0 - ev.peak_motor_speed_rad_s / o.max_motor_speed_rad_s,
        "torque_limit_ratio": 1.0 - ev.peak_torque_limit_ratio,
        "torque_gearbox_input_Nm": 1.0 - ev.peak_gearbox_torque_Nm / o.max_gearbox_torque_Nm,
        "wire_tension_N": ev.min_wire_tension_N / max(o.min_wire_tension_N, 1.0) - 1.0,
        "final_position_m": 1.0 - abs(ev.final_position_error_m) / o.final_position_tolerance_m,
        "residual_velocity_m_s": 1.0 - abs(ev.final_velocity_m_s) / o.residual_velocity_m_s,
        "residual_vibration_energy_J": (1.0 - ev.residual_vibration_energy_J
                                        / o.residual_vibration_energy_J),
    }


def limit_values(problem: Any, ev: DesignEvaluation) -> dict[str, float]:
    """The value of each limit :func:`limit_margins` measures, as a fraction of the
    limit and larger = worse: ``1 - margin``; for the wire tension (a lower limit) its
    minimum over ``max(min_wire_tension_N, 1 N)``, negated. The NLP states its own
    values in the same terms (``NlpSolution.limit_values``), so that the two subtract."""
    return {name: (-(m + 1.0) if name == "wire_tension_N" else 1.0 - m)
            for name, m in limit_margins(problem, ev).items()}


def surrogate_for(problem: Any, case: MoveCase) -> SurrogateSettings:
    """Surrogate constants of the problem for this move."""
    return SurrogateSettings(
        exponent=problem.fatigue.exponent,
        ultimate_torque_Nm=problem.fatigue.ultimate_torque_Nm,
        rated_torque_Nm=problem.plant.rated_torque_Nm,
        highpass_hz=problem.optimize.surrogate_highpass_hz,
        hoisting=case.displacement_m > 0.0,
    )


def evaluate_design(
    problem: Any, case: MoveCase, params: FamilyParams, model: str = "full"
) -> DesignEvaluation:
    """Simulate a family member and compute its exact metrics."""
    traj = FamilyTrajectory(case.displacement_m, params, x0=case.start_position_m)
    return evaluate_trajectory(problem, case, traj, model)


def evaluate_trajectory(
    problem: Any,
    case: MoveCase,
    move: Any,
    model: str = "full",
) -> DesignEvaluation:
    """Simulate any one-move reference starting at t = 0 and compute its exact metrics.

    The reference's peaks (v_max, a_max, j_max) are its own exact ``peaks()`` where it
    has one (the family and the free-form moves), else the largest of 2001 samples.
    """
    from motionopt.errors import DataError
    from motionopt.metrics import evaluate_fatigue, jerk_energy
    from motionopt.plant.simulate import fatigue_torque_output, simulate

    T = float(move.duration_s)
    if hasattr(move, "peaks"):
        pk = move.peaks()
        peaks = (pk.velocity_m_s, pk.acceleration_m_s2, pk.jerk_m_s3)
    else:
        kin = move.sample(np.linspace(0.0, T, 2001))
        peaks = tuple(float(np.max(np.abs(a))) for a in (kin.velocity, kin.acceleration,
                                                         kin.jerk))
    res = simulate(problem, MoveWindow(move, case), model=model)
    if not res.success:
        return _failed(model, T, res.status, peaks)
    t, s = res.t, res.signals
    w = t >= -1e-9
    dt = problem.metrics.sample_time_s
    torque_key = fatigue_torque_output(problem)
    try:
        fat = evaluate_fatigue(problem, s[torque_key][w])
        je = jerk_energy(
            s["velocity_m_s"][w],
            dt,
            nominal_jerk=problem.metrics.nominal_jerk_m_s3,
            duration_s=case.reference_duration_s,
            kind="velocity",
            length=problem.metrics.differentiator_length,
        )
        sur = damage_surrogate(t[w], s[torque_key][w], surrogate_for(problem, case))
    except DataError as exc:
        return _failed(model, T, f"metrics failed: {exc}", peaks)
    k = int(np.argmin(np.abs(t - T)))
    pos_err = float(s["position_m"][k] - case.target_position_m)
    vel = float(s["velocity_m_s"][k])
    e_osc = float(oscillation_energy(problem.plant, s["position_m"][k], s["state_wire_e"][k],
                                     vel))
    count = problem.plant.motor_count
    current = max(float(np.max(s[f"current_{i}_A"][w])) for i in range(1, count + 1))
    vratio = float(np.max(s["voltage_limit_ratio"][w]))
    speed = float(np.max(np.abs(s["motor_speed_rad_s"][w])))
    tension = float(np.min(s["wire_tension_N"][w]))
    # The gearbox limit is on the gearbox input, whichever torque fatigue is counted on.
    tq_peak = float(np.max(np.abs(s["torque_gearbox_input_Nm"][w])))
    tl_peak = float(np.max(np.abs(s["torque_limit_ratio"][w])))
    o = problem.optimize
    checks = {
        "current_A": current <= problem.plant.drive.current_limit_A,
        "voltage_limit_ratio": vratio <= 1.0,
        "torque_limit_ratio": tl_peak <= 1.0,
        "motor_speed_rad_s": speed <= o.max_motor_speed_rad_s,
        "torque_gearbox_input_Nm": tq_peak <= o.max_gearbox_torque_Nm,
        "wire_tension_N": tension >= o.min_wire_tension_N,
        "final_position_m": abs(pos_err) <= o.final_position_tolerance_m,
        "residual_velocity_m_s": abs(vel) <= o.residual_velocity_m_s,
        "residual_vibration_energy_J": e_osc <= o.residual_vibration_energy_J,
    } | {name: peaks[k] <= limit for name, k, limit in reference_limits(problem)}
    violations = tuple(name for name, ok in checks.items() if not ok)
    return DesignEvaluation(
        success=True,
        status="ok",
        model=model,
        move_duration_s=T,
        jerk_energy_normalized=je.jerk_energy_normalized,
        damage_normalized=fat.damage_normalized,
        damage_miner=fat.damage_miner,
        damage_surrogate=sur.damage,
        final_position_error_m=pos_err,
        final_velocity_m_s=vel,
        residual_vibration_energy_J=e_osc,
        peak_current_A=current,
        peak_voltage_ratio=vratio,
        peak_motor_speed_rad_s=speed,
        min_wire_tension_N=tension,
        feasible=not violations,
        violations=violations,
        v_max_m_s=float(peaks[0]),
        a_max_m_s2=float(peaks[1]),
        j_max_m_s3=float(peaks[2]),
        peak_torque_limit_ratio=tl_peak,
        peak_gearbox_torque_Nm=tq_peak,
        torque_history=(t[w], s["torque_gearbox_input_Nm"][w]),
    )


def _failed(model: str, T: float, status: str, peaks: tuple) -> DesignEvaluation:
    nan = float("nan")
    return DesignEvaluation(
        success=False,
        status=status,
        model=model,
        move_duration_s=T,
        jerk_energy_normalized=nan,
        damage_normalized=nan,
        damage_miner=nan,
        damage_surrogate=nan,
        final_position_error_m=nan,
        final_velocity_m_s=nan,
        residual_vibration_energy_J=nan,
        peak_current_A=nan,
        peak_voltage_ratio=nan,
        peak_motor_speed_rad_s=nan,
        min_wire_tension_N=nan,
        feasible=False,
        violations=(status,),
        v_max_m_s=float(peaks[0]),
        a_max_m_s2=float(peaks[1]),
        j_max_m_s3=float(peaks[2]),
    )
