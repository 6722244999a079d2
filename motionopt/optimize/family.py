"""A parameterised family of point-to-point motions that contains the four laws.

Design
------
The laws of Table I (see :mod:`motionopt.profiles.laws`) share one structure: on the
normalised time of the acceleration half, ``sigma = t / Tm in [0, 1/2]`` with the
motion time ``Tm = (1 - c) T``, the unit acceleration shape ``g`` *rises* from 0 to 1
over a rise fraction ``r``, *holds* 1, and *falls* back to 0 over a fall fraction
``f`` (``r + f <= 1/2``); a cruise ``c T`` at constant velocity follows, and the
deceleration half is the point reflection ``a(t) = -a(T - t)``. The rise is a blend of
two ramps,

    g_s(u) = (1 - s) sin(pi u / 2) + s (u - sin(2 pi u) / (2 pi)),   u in [0, 1],

the quarter sine (``s = 0``, the modified laws) and the integral of the trigonometric
jerk bump (``s = 1``, a cycloid). The fall is the time-reversed rise ``g_s(1 - u)``.
A zero rise fraction is a step (constant acceleration). So, with the blend fraction
``b``:

==========================  =====  ==========  =====
law                          r      f           s
==========================  =====  ==========  =====
constant acceleration        0      0           any
modified trapezoidal         b      b           0
modified sinusoidal          b      1/2 - b     0
trigonometric jerk           b      b           1
==========================  =====  ==========  =====

and every law's cruise fraction is the family's ``c``. Both ramps and their first two
integrals are closed-form, so the kinematics are exact (no quadrature) and CasADi can
differentiate them with respect to every parameter. The amplitude follows from
``x(T) = h`` exactly as for the laws: ``A = h / (T^2 D)``,
``D = 2 (1 - c)^2 P + c (1 - c) V`` with ``V = G1(1/2)``, ``P = G2(1/2)``.

Peak velocity ``(1 - c) V / D h/T``, peak acceleration ``1 / D h/T^2``; the peak jerk
is ``max|g_s'| / (min(r, f) (1 - c) D) h/T^3`` (infinite for a step).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from motionopt.errors import ParameterError
from motionopt.profiles.laws import move_from_shape
from motionopt.profiles.trajectory import NUMPY, Backend, Trajectory, is_symbolic

__all__ = [
    "FamilyParams",
    "FamilyPeaks",
    "PIECES",
    "law_parameters",
    "ramp",
    "piece_shape",
    "shape_totals",
    "amplitude",
    "evaluate_family",
    "family_peaks",
    "FamilyTrajectory",
    "validate_parameters",
    "piece_lengths",
    "piece_starts",
    "shape_at",
]

_PI = math.pi

#: Pieces of the acceleration half in time order: rise, hold, fall.
PIECES: tuple[str, ...] = ("rise", "hold", "fall")


@dataclass(frozen=True)
class FamilyParams:
    """One member of the family (fractions of the motion time ``Tm = (1 - c) T``).

    Attributes
    ----------
    duration_s : float
        Move duration T [s].
    rise_fraction : float
        r, rise time / Tm, in [0, 1/2].
    fall_fraction : float
        f, fall time / Tm, in [0, 1/2 - r].
    shape : float
        s in [0, 1]: 0 quarter-sine ramps, 1 cycloidal (trigonometric-jerk) ramps.
    cruise_fraction : float
        c, share of T at constant velocity, in [0, 1).
    """

    duration_s: float
    rise_fraction: float
    fall_fraction: float
    shape: float
    cruise_fraction: float

    def __post_init__(self) -> None:
        validate_parameters(
            self.duration_s,
            self.rise_fraction,
            self.fall_fraction,
            self.shape,
            self.cruise_fraction,
        )

    def as_array(self) -> np.ndarray:
        """``[T, r, f, s, c]`` as a float array."""
        return np.array(
            [
                self.duration_s,
                self.rise_fraction,
                self.fall_fraction,
                self.shape,
                self.cruise_fraction,
            ]
        )

    def as_dict(self) -> dict[str, float]:
        """Field names to values (for JSON and CSV output)."""
        return {
            "duration_s": self.duration_s,
            "rise_fraction": self.rise_fraction,
            "fall_fraction": self.fall_fraction,
            "shape": self.shape,
            "cruise_fraction": self.cruise_fraction,
        }


@dataclass(frozen=True)
class FamilyPeaks:
    """Peak magnitudes of one move of the family (its limits), SI units."""

    velocity_m_s: float
    acceleration_m_s2: float
    jerk_m_s3: float


def validate_parameters(T: Any, r: Any, f: Any, s: Any, c: Any) -> None:
    """Raise ParameterError unless ``(T, r, f, s, c)`` is a member of the family.

    Symbolic (CasADi) values are left to the caller's bounds.
    """
    values = {"duration_s": T, "rise_fraction": r, "fall_fraction": f, "shape": s}
    values["cruise_fraction"] = c
    for name, value in values.items():
        if is_symbolic(value):
            continue
        if not math.isfinite(float(value)):
            raise ParameterError(f"{name} = {value!r}: expected a finite number")
    if is_symbolic(T, r, f, s, c):
        return
    tol = 1e-12
    if not float(T) > 0.0:
        raise ParameterError(f"duration_s = {T!r}: expected a duration > 0 s")
    if not 0.0 <= float(r) <= 0.5 + tol:
        raise ParameterError(f"rise_fraction = {r!r}: expected a number in [0, 0.5]")
    if not 0.0 <= float(f) <= 0.5 - float(r) + tol:
        raise ParameterError(
            f"fall_fraction = {f!r}: expected a number in [0, 0.5 - rise_fraction]"
        )
    if not 0.0 <= float(s) <= 1.0:
        raise ParameterError(f"shape = {s!r}: expected a number in [0, 1]")
    if not 0.0 <= float(c) < 1.0:
        raise ParameterError(f"cruise_fraction = {c!r}: expected a number in [0, 1)")


def law_parameters(
    law: str, duration_s: float, blend_fraction: float, cruise_fraction: float = 0.0
) -> FamilyParams:
    """The family member that reproduces ``law`` (see the module's table).

    Parameters
    ----------
    law : str
        One of :data:`motionopt.profiles.laws.LAW_NAMES`.
    duration_s : float
        T [s].
    blend_fraction : float
        The law's blend fraction t1/Tm.
    cruise_fraction : float
        The law's cruise fraction.
    """
    from motionopt.profiles.laws import validate_move_parameters

    validate_move_parameters(law, 1.0, duration_s, blend_fraction, cruise_fraction)
    b = float(blend_fraction)
    table = {
        "constant_acceleration": (0.0, 0.0, 0.0),
        "modified_trapezoidal": (b, b, 0.0),
        "modified_sinusoidal": (b, 0.5 - b, 0.0),
        "trigonometric_jerk": (b, b, 1.0),
    }
    r, f, s = table[law]
    return FamilyParams(float(duration_s), r, f, s, float(cruise_fraction))


# --------------------------------------------------------------------------- shapes


def ramp(u: Any, s: Any, xp: Backend = NUMPY) -> tuple[Any, Any, Any, Any]:
    """The rise ramp and its integrals at ``u in [0, 1]``.

    Returns
    -------
    tuple
        ``(g, dg/du, P1, P2)`` with ``P1 = int_0^u g``, ``P2 = int_0^u P1``.
    """
    q = 0.5 * _PI * u
    w = 2.0 * _PI * u
    sq, cq, sw, cw = xp.sin(q), xp.cos(q), xp.sin(w), xp.cos(w)
    k = 2.0 / _PI
    g = (1.0 - s) * sq + s * (u - sw / (2.0 * _PI))
    gp = (1.0 - s) * 0.5 * _PI * cq + s * (1.0 - cw)
    p1 = (1.0 - s) * k * (1.0 - cq) + s * (0.5 * u**2 + (cw - 1.0) / (4.0 * _PI**2))
    p2 = (1.0 - s) * k * (u - k * sq) + s * (
        u**3 / 6.0 + sw / (8.0 * _PI**3) - u / (4.0 * _PI**2)
    )
    return g, gp, p1, p2


def piece_shape(piece: str, u: Any, s: Any, xp: Backend = NUMPY) -> tuple[Any, Any, Any, Any]:
    """Unit shape of one piece at local time ``u in [0, 1]``, from zero start states.

    Returns
    -------
    tuple
        ``(g, dg/du, P1, P2)``; a piece of length ``d`` (in sigma) adds ``d P1`` to G1
        and ``v0 d u + d^2 P2`` to G2.
    """
    if piece == "rise":
        return ramp(u, s, xp)
    if piece == "hold":
        return 1.0 + 0.0 * u, 0.0 * u, u, 0.5 * u**2
    if piece == "fall":
        g, gp, p1, p2 = ramp(1.0 - u, s, xp)
        _, _, p1_end, p2_end = ramp(1.0, s, xp)
        return g, -gp, p1_end - p1, p1_end * u - p2_end + p2
    raise ParameterError(f"piece = {piece!r}: expected one of {', '.join(PIECES)}")


def piece_lengths(r: Any, f: Any) -> dict[str, Any]:
    """Length of each piece in sigma (rise r, hold 1/2 - r - f, fall f)."""
    return {"rise": r, "hold": 0.5 - r - f, "fall": f}


def piece_starts(r: Any, f: Any, s: Any, xp: Backend = NUMPY) -> dict[str, tuple[Any, Any, Any]]:
    """Start ``(sigma_k, G1, G2)`` of each piece, and ``"end"`` for sigma = 1/2."""
    lengths = piece_lengths(r, f)
    out: dict[str, tuple[Any, Any, Any]] = {}
    sigma, g1, g2 = 0.0, 0.0, 0.0
    for name in PIECES:
        out[name] = (sigma, g1, g2)
        d = lengths[name]
        _, _, p1, p2 = piece_shape(name, 1.0, s, xp)
        sigma, g1, g2 = sigma + d, g1 + d * p1, g2 + g1 * d + d**2 * p2
    out["end"] = (sigma, g1, g2)
    return out


def shape_totals(r: Any, f: Any, s: Any, xp: Backend = NUMPY) -> tuple[Any, Any]:
    """``(V, P) = (G1(1/2), G2(1/2))`` of the unit shape."""
    _, v, p = piece_starts(r, f, s, xp)["end"]
    return v, p


def amplitude(h: Any, T: Any, r: Any, f: Any, s: Any, c: Any, xp: Backend = NUMPY) -> Any:
    """Acceleration amplitude A [m/s^2] with x(T) = h: ``A = h / (T^2 D)``."""
    v, p = shape_totals(r, f, s, xp)
    return h / (T**2 * (2.0 * (1.0 - c) ** 2 * p + c * (1.0 - c) * v))


def shape_at(piece: str, u: Any, r: Any, f: Any, s: Any, xp: Backend = NUMPY) -> tuple:
    """``(g, dg/dsigma, G1, G2)`` of the unit shape at local time ``u`` of ``piece``.

    Used by the collocation, whose grid is aligned with the pieces, so that no
    ``if_else`` is needed and each interval sees one smooth formula.
    """
    d = piece_lengths(r, f)[piece]
    sigma0, g1_0, g2_0 = piece_starts(r, f, s, xp)[piece]
    g, gp, p1, p2 = piece_shape(piece, u, s, xp)
    # dg/dsigma = (dg/du) / d; a zero-length piece has no duration to carry jerk.
    dg = gp / xp.fmax(d, 1e-12) if is_symbolic(d) else gp / max(float(d), 1e-12)
    return g, dg, g1_0 + d * p1, g2_0 + g1_0 * d * u + d**2 * p2


# --------------------------------------------------------------------------- kinematics


def evaluate_family(
    t: Any,
    h: Any,
    params: FamilyParams,
    x0: Any = 0.0,
    t0: Any = 0.0,
    xp: Backend = NUMPY,
) -> tuple[Any, Any, Any, Any]:
    """Position [m], velocity [m/s], acceleration [m/s^2], jerk [m/s^3] of one move.

    Before ``t0`` the move rests at ``x0``; after ``t0 + T`` at ``x0 + h``. The jerk at
    a step of acceleration (zero-length ramp) is not representable: 0 there.
    """
    T, r, f, s, c = (
        params.duration_s,
        params.rise_fraction,
        params.fall_fraction,
        params.shape,
        params.cruise_fraction,
    )
    tm = (1.0 - c) * T
    tau = t - t0
    lam = xp.fmin(tau, T - tau)
    sigma = xp.clip(lam / tm, 0.0, 0.5)
    starts = piece_starts(r, f, s, xp)
    lengths = piece_lengths(r, f)
    # Select the active piece (the last one whose start <= sigma and has a length).
    g = gp = g1 = g2 = 0.0 * sigma
    for name in PIECES:
        sig0, g1_0, g2_0 = starts[name]
        d = lengths[name]
        if not is_symbolic(d) and float(d) <= 0.0:
            continue
        u = xp.clip((sigma - sig0) / d, 0.0, 1.0)
        pg, pgp, p1, p2 = piece_shape(name, u, s, xp)
        cand = (pg, pgp / d, g1_0 + d * p1, g2_0 + g1_0 * d * u + d**2 * p2)
        on = sigma >= sig0
        g, gp, g1, g2 = (xp.where(on, n, o) for n, o in zip(cand, (g, gp, g1, g2), strict=True))
    _, vend, xend = starts["end"]
    return move_from_shape(tau, h, T, c, x0, (g, gp, g1, g2), vend, xend, xp)


def _max_ramp_slope(s: float) -> float:
    """max over u of |dg_s/du| (dense search of a smooth one-dimensional function)."""
    u = np.linspace(0.0, 1.0, 2001)
    return float(np.max(np.abs(ramp(u, s)[1])))


def family_peaks(h: float, params: FamilyParams) -> FamilyPeaks:
    """Peak |v|, |a| and |j| of the move (the limits a drive would be set to)."""
    T, r, f, s, c = params.as_array()
    v_tot, p_tot = shape_totals(r, f, s)
    d = 2.0 * (1.0 - c) ** 2 * p_tot + c * (1.0 - c) * v_tot
    # A zero-length ramp is a step in acceleration: unbounded jerk.
    ramp = min(r, f)
    jerk = math.inf if ramp <= 0.0 else _max_ramp_slope(s) / (ramp * (1.0 - c) * d)
    return FamilyPeaks(
        velocity_m_s=abs(h) * float((1.0 - c) * v_tot / d) / T,
        acceleration_m_s2=abs(h) / (d * T**2),
        jerk_m_s3=abs(h) * jerk / T**3,
    )


class FamilyTrajectory(Trajectory):
    """One move of the family as a reference trajectory (simulate it like a law).

    Parameters
    ----------
    h : float
        Signed displacement [m].
    params : FamilyParams
    x0 : float
        Start position [m].
    t0 : float
        Start time [s].
    """

    def __init__(self, h: float, params: FamilyParams, x0: float = 0.0, t0: float = 0.0) -> None:
        if not math.isfinite(float(h)) or float(h) == 0.0:
            raise ParameterError(f"h = {h!r}: expected a finite non-zero displacement [m]")
        self.h = float(h)
        self.params = params
        self.duration_s = float(params.duration_s)
        self.x0 = float(x0)
        self.t_start_s = float(t0)

    def __repr__(self) -> str:
        return f"FamilyTrajectory(h={self.h}, params={self.params}, x0={self.x0})"

    def evaluate(self, t: Any, xp: Backend) -> tuple[Any, Any, Any, Any]:
        """x, v, a, j at ``t`` with backend ``xp``."""
        return evaluate_family(t, self.h, self.params, self.x0, self.t_start_s, xp)

    def peaks(self) -> FamilyPeaks:
        """Peak |v|, |a|, |j| of this move."""
        return family_peaks(self.h, self.params)

    def breakpoints(self) -> np.ndarray:
        """Absolute times [s] where a piece starts or ends."""
        p = self.params
        tm = (1.0 - p.cruise_fraction) * p.duration_s
        half = [0.0, p.rise_fraction * tm, (0.5 - p.fall_fraction) * tm, 0.5 * tm]
        marks = half + [p.duration_s - m for m in half]
        return self.t_start_s + np.unique(np.round(np.asarray(marks), 15))

