"""A free-form reference: any piecewise-constant jerk on ``N`` equal intervals.

This is the optimiser's reference (:mod:`motionopt.optimize.collocation`): the jerk
``j_k`` on interval ``k`` of length ``dt = T / N`` is free, and the kinematics are its
exact integrals, with local time ``u in [0, dt]``,

    a = a_k + j_k u,   v = v_k + a_k u + j_k u^2 / 2,
    x = x_k + v_k u + a_k u^2 / 2 + j_k u^3 / 6,

whose end values start the next interval. The move starts at rest; its end conditions
``a(T) = 0``, ``v(T) = 0``, ``x(T) = h`` are three linear equations in the jerks,

    a(T) = sum_k j_k dt
    v(T) = sum_k j_k dt (T - t_k - dt / 2)
    x(T) = sum_k j_k ((T - t_k)^3 - (T - t_{k+1})^3) / 6,

(:func:`end_condition_matrix`), met exactly by :func:`project_to_end` (the smallest
change of the jerks that meets them) and checked by :class:`FreeformTrajectory`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from motionopt.errors import ParameterError
from motionopt.optimize.family import FamilyPeaks
from motionopt.profiles.trajectory import Backend, Trajectory, select_by_start

__all__ = [
    "MIN_INTERVALS",
    "END_TOLERANCE",
    "FreeformParams",
    "FreeformTrajectory",
    "end_condition_matrix",
    "project_to_end",
    "fit_freeform",
]

#: Fewest intervals: three jerks are fixed by the end conditions, one must stay free.
MIN_INTERVALS = 4

#: Relative tolerance of the end conditions (to ``h``, ``h / T``, ``h / T^2``).
END_TOLERANCE = 1e-9


def _finite(name: str, value: Any) -> float:
    try:
        # Text and booleans convert to floats but are not numbers here.
        v = math.nan if isinstance(value, str | bytes | bool) else float(value)
    except (TypeError, ValueError):
        v = math.nan
    if not math.isfinite(v):
        raise ParameterError(f"{name} = {value!r}: expected a finite number")
    return v


@dataclass(frozen=True)
class FreeformParams:
    """One free-form move: its duration and the jerk on each of its equal intervals.

    Attributes
    ----------
    duration_s : float
        Move duration T [s], > 0.
    jerk_m_s3 : tuple of float
        Jerk [m/s^3] on each of the ``N = len(jerk_m_s3)`` intervals of ``T / N``, at
        least :data:`MIN_INTERVALS`.
    """

    duration_s: float
    jerk_m_s3: tuple[float, ...]

    def __post_init__(self) -> None:
        t = _finite("duration_s", self.duration_s)
        if not t > 0.0:
            raise ParameterError(f"duration_s = {self.duration_s!r}: expected a duration > 0 s")
        jerk = self.jerk_m_s3
        if isinstance(jerk, str) or not isinstance(jerk, Sequence | np.ndarray) \
                or len(jerk) < MIN_INTERVALS:
            raise ParameterError(f"jerk_m_s3 = {jerk!r}: expected a sequence of at least "
                                 f"{MIN_INTERVALS} jerks [m/s^3]")
        values = tuple(_finite(f"jerk_m_s3[{k}]", v) for k, v in enumerate(jerk))
        # Plain floats in a tuple: equal moves compare and hash equal.
        object.__setattr__(self, "duration_s", t)
        object.__setattr__(self, "jerk_m_s3", values)

    @property
    def intervals(self) -> int:
        """Number of intervals N."""
        return len(self.jerk_m_s3)

    def as_dict(self) -> dict[str, Any]:
        """Field names to values (JSON)."""
        return {"duration_s": self.duration_s, "jerk_m_s3": list(self.jerk_m_s3)}


def end_condition_matrix(duration_s: float, intervals: int) -> np.ndarray:
    """``M`` (3, N) with ``M @ jerk = (a(T), v(T), x(T) - x0)`` of a move from rest."""
    n = int(intervals)
    dt = float(duration_s) / n
    t = dt * np.arange(n + 1)
    rest = float(duration_s) - t
    return np.vstack([np.full(n, dt), dt * (rest[:-1] - dt / 2.0),
                      (rest[:-1] ** 3 - rest[1:] ** 3) / 6.0])


def project_to_end(h: float, duration_s: float, jerk: Any) -> FreeformParams:
    """The jerks nearest ``jerk`` (least squares) that end the move at ``h``, at rest.

    Raises
    ------
    ParameterError
        Bad ``h``, duration or jerks.
    """
    fh = _finite("h", h)
    if fh == 0.0:
        raise ParameterError("h = 0.0: expected a non-zero displacement [m]")
    j = np.asarray(jerk, dtype=float).ravel()
    params = FreeformParams(duration_s, tuple(j))  # validates
    m = end_condition_matrix(params.duration_s, params.intervals)
    resid = m @ j - np.array([0.0, 0.0, fh])
    j = j - m.T @ np.linalg.solve(m @ m.T, resid)
    return FreeformParams(params.duration_s, tuple(j))


def _coefficients(jerk: np.ndarray, dt: float) -> np.ndarray:
    """Per interval ``(t_k, x_k, v_k, a_k, j_k)``, shape (N, 5), x relative to x0."""
    n = jerk.size
    out = np.zeros((n, 5))
    x = v = a = 0.0
    for k in range(n):
        j = jerk[k]
        out[k] = (k * dt, x, v, a, j)
        x, v, a = (x + dt * (v + dt * (a / 2.0 + dt * j / 6.0)),
                   v + dt * (a + dt * j / 2.0), a + dt * j)
    return out


class FreeformTrajectory(Trajectory):
    """A free-form move as a reference trajectory (simulate it like a law).

    Parameters
    ----------
    h : float
        Signed displacement [m].
    params : FreeformParams
    x0 : float
        Start position [m].
    t0 : float
        Start time [s].

    Raises
    ------
    ParameterError
        If ``h`` is zero or not finite, or if the jerks do not end the move at ``x0 + h``
        at rest within :data:`END_TOLERANCE` (build them with :func:`project_to_end`).
    """

    def __init__(self, h: float, params: FreeformParams, x0: float = 0.0,
                 t0: float = 0.0) -> None:
        self.h = _finite("h", h)
        if self.h == 0.0:
            raise ParameterError("h = 0.0: expected a non-zero displacement [m]")
        if not isinstance(params, FreeformParams):
            raise ParameterError(f"params = {params!r}: expected a FreeformParams")
        self.params = params
        self.duration_s = params.duration_s
        self.x0 = float(x0)
        self.t_start_s = float(t0)
        T = self.duration_s
        jerk = np.asarray(params.jerk_m_s3)
        a_end, v_end, x_end = end_condition_matrix(T, params.intervals) @ jerk
        errors = {"a(T)": abs(a_end) * T**2, "v(T)": abs(v_end) * T,
                  "x(T) - h": abs(x_end - self.h)}
        bad = {k: v / abs(self.h) for k, v in errors.items()
               if not v <= END_TOLERANCE * abs(self.h)}
        if bad:
            which = ", ".join(f"{k} off by {v:.3g}" for k, v in bad.items())
            raise ParameterError(
                f"jerk_m_s3: expected jerks that end the move at x0 + h = "
                f"{self.x0 + self.h:g} m at rest within {END_TOLERANCE:g} relative ({which}; "
                "build them with project_to_end)")
        self._dt = T / params.intervals
        self._c = _coefficients(jerk, self._dt)

    def __repr__(self) -> str:
        return (f"FreeformTrajectory(h={self.h}, T={self.duration_s}, "
                f"N={self.params.intervals}, x0={self.x0})")

    def evaluate(self, t: Any, xp: Backend) -> tuple[Any, Any, Any, Any]:
        """x [m], v [m/s], a [m/s^2], j [m/s^3] at ``t`` [s] with backend ``xp``.

        The move rests at ``x0`` before ``t0`` and at ``x0 + h`` after ``t0 + T``.
        """
        T, c = self.duration_s, self._c
        tau = t - self.t_start_s
        if xp.name == "casadi":
            uc = xp.clip(tau, 0.0, T)
            # One flat if_else chain of the five coefficients (constants only, one
            # comparison a piece): the polynomial below appears once in the expression
            # graph. (A chain per coefficient built the same expression 5x slower: ~20 ms
            # of SWIG calls for 60 pieces, in every start and every verification.)
            starts = [float(s) for s in c[:, 0]]
            coef = select_by_start(uc, starts, [ca.DM(row) for row in c[:, :5]], xp)
            tk, xk, vk, ak, jk = (coef[i] for i in range(5))
        else:
            uc = np.clip(tau, 0.0, T)
            k = np.clip(np.floor(uc / self._dt), 0, c.shape[0] - 1).astype(int)
            tk, xk, vk, ak, jk = (c[k, i] for i in range(5))
        u = uc - tk
        a = ak + jk * u
        v = vk + u * (ak + u * (jk / 2.0))
        x = xk + u * (vk + u * (ak / 2.0 + u * (jk / 6.0)))
        before, after = tau < 0.0, tau > T
        zero = xp.zeros_like(u)
        x = xp.where(before, self.x0 + zero, xp.where(after, self.x0 + self.h + zero,
                                                      self.x0 + x))
        v, a, j = (xp.where(before, zero, xp.where(after, zero, q)) for q in (v, a, jk + zero))
        return x, v, a, j

    def peaks(self) -> FamilyPeaks:
        """Peak |v| [m/s], |a| [m/s^2], |j| [m/s^3] (exact).

        The acceleration is piecewise linear (its peaks are at the interval ends); the
        velocity peaks at an interval end or where the acceleration crosses zero.
        """
        c, dt = self._c, self._dt
        _, _, vk, ak, jk = c.T
        a_end = ak + jk * dt
        v_cand = [np.abs(vk), [0.0]]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.where(jk != 0.0, -ak / jk, -1.0)
        inside = (u > 0.0) & (u < dt)
        v_cand.append(np.abs(vk[inside] + ak[inside] * u[inside]
                             + jk[inside] * u[inside] ** 2 / 2.0))
        return FamilyPeaks(
            velocity_m_s=float(np.max(np.concatenate(v_cand))),
            acceleration_m_s2=float(max(np.max(np.abs(ak)), np.max(np.abs(a_end)))),
            jerk_m_s3=float(np.max(np.abs(jk))),
        )

    def breakpoints(self) -> np.ndarray:
        """Absolute times [s] of the interval ends (where the jerk steps), both ends."""
        marks = self._dt * np.arange(self.params.intervals + 1)
        marks[-1] = self.duration_s  # exactly T, not N (T / N)
        return self.t_start_s + marks


def fit_freeform(trajectory: Trajectory, intervals: int,
                 duration_s: float | None = None) -> FreeformParams:
    """The free-form move nearest ``trajectory`` (a law, a family member) on ``intervals``.

    Each interval's jerk is the trajectory's mean jerk there (its acceleration change
    over the interval, so the acceleration agrees at every interior interval end), then
    projected onto the end conditions (:func:`project_to_end`). With ``duration_s`` the
    move is stretched in time to that duration first (same shape, ``x(T) = h``).

    Raises
    ------
    ParameterError
        Fewer than :data:`MIN_INTERVALS` intervals, or a trajectory without motion.
    """
    if isinstance(intervals, bool) or not isinstance(intervals, int | np.integer) \
            or intervals < MIN_INTERVALS:
        raise ParameterError(f"intervals = {intervals!r}: expected an integer >= "
                             f"{MIN_INTERVALS}")
    T0, t0 = float(trajectory.duration_s), float(trajectory.t_start_s)
    ends = trajectory.sample([t0, t0 + T0]).position
    h = float(ends[1] - ends[0])
    T = T0 if duration_s is None else _finite("duration_s", duration_s)
    s = np.linspace(0.0, 1.0, int(intervals) + 1)
    acc = trajectory.sample(t0 + T0 * s).acceleration * (T0 / T) ** 2
    # At rest at both ends: a step of acceleration there (constant acceleration) becomes
    # a ramp over the first and the last interval.
    acc[0] = acc[-1] = 0.0
    return project_to_end(h, T, np.diff(acc) / (T / intervals))


def polynomial_guess(h: float, duration_s: float, intervals: int) -> FreeformParams:
    """The quintic rest-to-rest move ``x = h (10 s^3 - 15 s^4 + 6 s^5)``, ``s = t / T``,
    on ``intervals`` (each jerk the interval's mean): the plainest smooth start."""
    T = _finite("duration_s", duration_s)
    s = np.linspace(0.0, 1.0, int(intervals) + 1)
    acc = h / T**2 * (60.0 * s - 180.0 * s**2 + 120.0 * s**3)
    return project_to_end(h, T, np.diff(acc) / (T / int(intervals)))
