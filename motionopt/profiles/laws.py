"""The four analytical motion laws of the paper's Table I, general in blend and cruise.

Derivation (one form for all four laws)
---------------------------------------
A move of displacement ``h`` in duration ``T`` is built from a *unit acceleration
shape* ``g(sigma)`` on the normalised time of the acceleration half,
``sigma in [0, 1/2]``, with ``max g = 1`` and ``g >= 0`` (so the velocity rises
monotonically to the half). Each law's shape is a chain of pieces of the one form

    g(u) = alpha + beta u + gamma sin(omega u + phi),   u = sigma - sigma_k,

whose first and second integrals are closed-form (see :func:`evaluate_shape`), so that
``G1 = int g`` and ``G2 = int G1`` need no numerical integration. With the blend
fraction ``b = t1/T`` the shapes are (``b = 1/8`` gives PAPER.md section 1):

- constant acceleration: ``g = 1`` (b plays no part).
- modified trapezoidal: ``sin(pi s/(2b))`` on [0, b]; ``1`` on [b, 1/2-b];
  ``cos(pi (s-1/2+b)/(2b))`` on [1/2-b, 1/2].
- modified sinusoidal: ``sin(pi s/(2b))`` on [0, b]; ``cos(pi (s-b)/(1-2b))`` on
  [b, 1/2].
- trigonometric jerk: jerk bump ``(1/b)(1 - cos(2 pi u/b))`` on [0, b] (a rises 0 to 1);
  ``1`` on [b, 1/2-b]; the first of two negative bumps on [1/2-b, 1/2] (a falls to 0).

All need ``1/2 - b >= b``, hence :data:`BLEND_FRACTION_RANGE` = (0, 1/4].

With the cruise fraction ``c``, the motion time is ``Tm = (1-c) T``: the acceleration
half runs on ``[0, Tm/2]``, velocity holds for ``c T``, and the deceleration half is the
point reflection of the acceleration half (``a(t) = -a(T-t)``). The blend fraction is
a share of the motion time, ``t1 = b Tm`` (``t1 = b T`` without cruise), so that every
``b`` in the range stays valid for every ``c``. With ``V = G1(1/2)``
and ``P = G2(1/2)`` the displacement is ``h = A T^2 D`` with

    D(b, c) = 2 (1-c)^2 P(b) + c (1-c) V(b),

so the acceleration amplitude is ``A = h / (T^2 D)`` and x(T) = h, v(T) = 0 hold
exactly. The peak factors follow: ``v = (1-c) V / D``, ``a = 1/D``,
``j = max|g'| / ((1-c) D)`` (infinite where g jumps: the constant-acceleration law).
At b = 1/8, c = 0 they give Table I (e.g. modified trapezoidal: P = (2+pi)/(16 pi),
D = (2+pi)/(8 pi), A = 8 pi/(2+pi) h/T^2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from motionopt.errors import ParameterError
from motionopt.profiles.trajectory import (
    CASADI,
    NUMPY,
    Backend,
    Kinematics,
    Trajectory,
    is_symbolic,
)

__all__ = [
    "LAW_NAMES",
    "BLEND_FRACTION_RANGE",
    "DEFAULT_BLEND_FRACTION",
    "PeakFactors",
    "validate_law",
    "validate_move_parameters",
    "shape_pieces",
    "evaluate_shape",
    "evaluate_law",
    "evaluate_law_unchecked",
    "law_kinematics",
    "law_symbolic",
    "peak_factors",
    "time_marks",
    "LawTrajectory",
]

LAW_NAMES: tuple[str, ...] = (
    "constant_acceleration",
    "modified_trapezoidal",
    "modified_sinusoidal",
    "trigonometric_jerk",
)

#: Valid blend (ramp) fractions t1/T: (low, high], low exclusive. The ramp, plateau and
#: zero-crossing pieces of the acceleration half need 1/2 - b >= b.
BLEND_FRACTION_RANGE: tuple[float, float] = (0.0, 0.25)

#: The paper's blend fraction t1/T.
DEFAULT_BLEND_FRACTION: float = 0.125

_PI = math.pi


@dataclass(frozen=True)
class PeakFactors:
    """Peak magnitudes of a law for h = T = 1.

    Attributes
    ----------
    velocity : float
        Peak |v| in units of h/T.
    acceleration : float
        Peak |a| in units of h/T^2.
    jerk : float
        Peak |j| in units of h/T^3 (``math.inf`` where acceleration jumps).
    """

    velocity: float
    acceleration: float
    jerk: float


# --------------------------------------------------------------------------- validation


def validate_law(law: str) -> str:
    """Return ``law`` if it is one of :data:`LAW_NAMES`, else raise ParameterError."""
    if law not in LAW_NAMES:
        raise ParameterError(f"law = {law!r}: expected one of {', '.join(LAW_NAMES)}")
    return law


def _finite(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r}: expected a finite number") from None
    if not math.isfinite(v):
        raise ParameterError(f"{name} = {value!r}: expected a finite number")
    return v


def validate_move_parameters(
    law: str,
    h: Any = 1.0,
    T: Any = 1.0,
    blend_fraction: Any = DEFAULT_BLEND_FRACTION,
    cruise_fraction: Any = 0.0,
    x0: Any = 0.0,
    t0: Any = 0.0,
) -> None:
    """Check a move's parameters; symbolic (CasADi) ones are left to the caller.

    Raises
    ------
    ParameterError
        Unknown law; blend fraction outside (0, 1/4]; cruise fraction outside [0, 1);
        T not > 0; non-finite h, x0 or t0.
    """
    validate_law(law)
    lo, hi = BLEND_FRACTION_RANGE
    if not is_symbolic(blend_fraction):
        b = _finite("blend_fraction", blend_fraction)
        if not lo < b <= hi:
            raise ParameterError(f"blend_fraction = {b!r}: expected a number in ({lo}, {hi}]")
    if not is_symbolic(cruise_fraction):
        c = _finite("cruise_fraction", cruise_fraction)
        if not 0.0 <= c < 1.0:
            raise ParameterError(f"cruise_fraction = {c!r}: expected a number in [0, 1)")
    if not is_symbolic(T) and not _finite("T", T) > 0.0:
        raise ParameterError(f"T = {T!r}: expected a duration > 0 s")
    for name, value in (("h", h), ("x0", x0), ("t0", t0)):
        if not is_symbolic(value):
            _finite(name, value)


# --------------------------------------------------------------------------- shapes


def shape_pieces(law: str, b: Any) -> list[tuple[Any, ...]]:
    """Pieces ``(sigma_k, alpha, beta, gamma, omega, phi)`` of the unit shape.

    Parameters
    ----------
    law : str
        One of :data:`LAW_NAMES`.
    b : float or CasADi expression
        Blend fraction t1/T.

    Returns
    -------
    list of tuple
        Piece start (normalised time) and the coefficients of
        ``g(u) = alpha + beta u + gamma sin(omega u + phi)``.
    """
    validate_law(law)
    if law == "constant_acceleration":
        return [(0.0, 1.0, 0.0, 0.0, 1.0, 0.0)]
    ramp = _PI / (2.0 * b)
    if law == "modified_trapezoidal":
        return [
            (0.0, 0.0, 0.0, 1.0, ramp, 0.0),
            (b, 1.0, 0.0, 0.0, 1.0, 0.0),
            (0.5 - b, 0.0, 0.0, 1.0, ramp, _PI / 2.0),
        ]
    if law == "modified_sinusoidal":
        return [
            (0.0, 0.0, 0.0, 1.0, ramp, 0.0),
            (b, 0.0, 0.0, 1.0, _PI / (1.0 - 2.0 * b), _PI / 2.0),
        ]
    # trigonometric jerk: a = u/b - sin(2 pi u/b)/(2 pi) integrates the jerk bump.
    bump = 2.0 * _PI / b
    return [
        (0.0, 0.0, 1.0 / b, -1.0 / (2.0 * _PI), bump, 0.0),
        (b, 1.0, 0.0, 0.0, 1.0, 0.0),
        (0.5 - b, 1.0, -1.0 / b, 1.0 / (2.0 * _PI), bump, 0.0),
    ]


def _piece_state(piece: tuple[Any, ...], v0: Any, x0: Any, u: Any, xp: Backend) -> tuple:
    _, alpha, beta, gamma, omega, phi = piece
    return _piece_formulas(
        alpha, beta, gamma, omega, math.cos(phi), math.sin(phi), phi, v0, x0, u, xp
    )


def _piece_formulas(
    alpha: Any,
    beta: Any,
    gamma: Any,
    omega: Any,
    cphi: Any,
    sphi: Any,
    phi: Any,
    v0: Any,
    x0: Any,
    u: Any,
    xp: Backend,
) -> tuple[Any, Any, Any, Any]:
    """g, g', G1, G2 of one piece at local time ``u`` (closed form)."""
    theta = omega * u + phi
    s, c = xp.sin(theta), xp.cos(theta)
    k = gamma / omega
    g = alpha + beta * u + gamma * s
    gp = beta + gamma * omega * c
    g1 = v0 + alpha * u + 0.5 * beta * u**2 + k * (cphi - c)
    g2 = x0 + v0 * u + 0.5 * alpha * u**2 + beta * u**3 / 6.0 + k * (u * cphi - (s - sphi) / omega)
    return g, gp, g1, g2


def _chain(law: str, b: Any, xp: Backend) -> tuple[list[tuple[Any, ...]], list, Any, Any]:
    """Pieces, their start states (v0, x0), and V = G1(1/2), P = G2(1/2)."""
    pieces = shape_pieces(law, b)
    starts = []
    v0, x0 = 0.0, 0.0
    for k, piece in enumerate(pieces):
        starts.append((v0, x0))
        end = pieces[k + 1][0] if k + 1 < len(pieces) else 0.5
        _, _, v0, x0 = _piece_state(piece, v0, x0, end - piece[0], xp)
    return pieces, starts, v0, x0


def evaluate_shape(law: str, sigma: Any, b: Any, xp: Backend = NUMPY) -> tuple[Any, ...]:
    """Unit shape ``g, g', G1, G2`` at normalised times ``sigma`` in [0, 1/2].

    The active piece's coefficients are selected first and the formulas evaluated
    once, which keeps CasADi expressions small.

    Returns
    -------
    tuple
        ``(g, g', G1, G2, V, P)`` with V = G1(1/2), P = G2(1/2).
    """
    pieces, starts, vend, xend = _chain(law, b, xp)
    params = [*pieces[0], math.cos(pieces[0][5]), math.sin(pieces[0][5]), *starts[0]]
    for piece, start in zip(pieces[1:], starts[1:], strict=True):
        cand = [*piece, math.cos(piece[5]), math.sin(piece[5]), *start]
        on = sigma >= piece[0]
        params = [xp.where(on, new, old) for new, old in zip(cand, params, strict=True)]
    s0, alpha, beta, gamma, omega, phi, cphi, sphi, v0, x0 = params
    g, gp, g1, g2 = _piece_formulas(
        alpha, beta, gamma, omega, cphi, sphi, phi, v0, x0, sigma - s0, xp
    )
    return g, gp, g1, g2, vend, xend


# --------------------------------------------------------------------------- the laws


def evaluate_law(
    law: str,
    t: Any,
    h: Any,
    T: Any,
    blend_fraction: Any = DEFAULT_BLEND_FRACTION,
    cruise_fraction: Any = 0.0,
    x0: Any = 0.0,
    t0: Any = 0.0,
    xp: Backend = NUMPY,
) -> tuple[Any, Any, Any, Any]:
    """Position [m], velocity [m/s], acceleration [m/s^2], jerk [m/s^3] of one move.

    The one implementation behind :func:`law_kinematics` (numpy) and
    :func:`law_symbolic` (CasADi). Before ``t0`` the move rests at ``x0``, after
    ``t0 + T`` at ``x0 + h``.
    """
    validate_move_parameters(law, h, T, blend_fraction, cruise_fraction, x0, t0)
    return evaluate_law_unchecked(law, t, h, T, blend_fraction, cruise_fraction, x0, t0, xp)


def evaluate_law_unchecked(
    law: str,
    t: Any,
    h: Any,
    T: Any,
    blend_fraction: Any,
    cruise_fraction: Any,
    x0: Any,
    t0: Any,
    xp: Backend,
) -> tuple[Any, Any, Any, Any]:
    """:func:`evaluate_law` without validation, for parameters that are arrays.

    A duty cycle selects each sample's active move first and passes its parameters
    as arrays (numpy) or ``if_else`` expressions (CasADi).
    """
    c = cruise_fraction
    tau = t - t0
    tm = (1.0 - c) * T
    lam = xp.fmin(tau, T - tau)
    sigma = xp.clip(lam / tm, 0.0, 0.5)
    g, gp, g1, g2, vend, xend = evaluate_shape(law, sigma, blend_fraction, xp)
    return move_from_shape(tau, h, T, c, x0, (g, gp, g1, g2), vend, xend, xp)


def move_from_shape(
    tau: Any,
    h: Any,
    T: Any,
    c: Any,
    x0: Any,
    shape: tuple[Any, Any, Any, Any],
    vend: Any,
    xend: Any,
    xp: Backend,
) -> tuple[Any, Any, Any, Any]:
    """Position, velocity, acceleration and jerk of a move from its normalised half-shape.

    ``shape`` is (g, g', ∫g, ∬g) of the acceleration half at each sample, ``vend`` and
    ``xend`` its totals; the half is mirrored for deceleration, the cruise inserted and
    the rest outside the move added. Shared by the laws and the optimiser's family.
    """
    g, gp, g1, g2 = shape
    tm = (1.0 - c) * T
    lam = xp.fmin(tau, T - tau)
    amp = h / (T**2 * (2.0 * (1.0 - c) ** 2 * xend + c * (1.0 - c) * vend))
    accel_side = tau <= 0.5 * T
    sign = xp.where(accel_side, 1.0, -1.0)
    a = sign * amp * g
    j = amp / tm * gp
    v = amp * tm * g1
    x = xp.where(accel_side, x0 + amp * tm**2 * g2, x0 + h - amp * tm**2 * g2)
    # Cruise: the velocity the acceleration half reached, held for c T.
    cruise = lam > 0.5 * tm
    v_c = amp * tm * vend
    x = xp.where(cruise, x0 + amp * tm**2 * xend + v_c * (tau - 0.5 * tm), x)
    v = xp.where(cruise, v_c, v)
    a = xp.where(cruise, 0.0, a)
    j = xp.where(cruise, 0.0, j)
    # Rest outside the move.
    before, after = tau < 0.0, tau > T
    x = xp.where(before, x0, xp.where(after, x0 + h, x))
    v, a, j = (xp.where(before, 0.0, xp.where(after, 0.0, q)) for q in (v, a, j))
    return x, v, a, j


def law_kinematics(
    law: str,
    t: ArrayLike,
    h: float,
    T: float,
    blend_fraction: float = DEFAULT_BLEND_FRACTION,
    cruise_fraction: float = 0.0,
    x0: float = 0.0,
    t0: float = 0.0,
) -> Kinematics:
    """Sample one move of ``law`` on the time array ``t`` [s] (numpy, vectorised).

    Parameters
    ----------
    law : str
        One of :data:`LAW_NAMES`.
    t : array_like
        Times [s].
    h : float
        Signed displacement [m].
    T : float
        Duration [s].
    blend_fraction : float
        Blend (ramp) time t1 as a fraction of the motion time (1 - cruise_fraction) T
        (t1/T without cruise), in :data:`BLEND_FRACTION_RANGE`.
    cruise_fraction : float
        Share of T at constant velocity, in [0, 1).
    x0 : float
        Start position [m].
    t0 : float
        Start time [s].
    """
    return LawTrajectory(law, h, T, blend_fraction, cruise_fraction, x0, t0).sample(t)


def law_symbolic(
    law: str,
    t: Any,
    h: Any,
    T: Any,
    blend_fraction: Any = DEFAULT_BLEND_FRACTION,
    cruise_fraction: Any = 0.0,
    x0: Any = 0.0,
    t0: Any = 0.0,
) -> tuple[Any, Any, Any, Any]:
    """The same move as CasADi expressions ``(x, v, a, j)`` of ``t`` and the parameters.

    Any of ``t, h, T, blend_fraction, cruise_fraction, x0, t0`` may be ``ca.SX`` /
    ``ca.MX`` (the optimiser makes them decision variables).
    """
    return evaluate_law(law, t, h, T, blend_fraction, cruise_fraction, x0, t0, CASADI)


# --------------------------------------------------------------------------- peaks


def _piece_extremes(piece: tuple[float, ...], length: float) -> tuple[float, float]:
    """max |g| and max |g'| of one piece on [0, length], from its stationary points."""
    _, alpha, beta, gamma, omega, phi = piece
    cand_a = [0.0, length]
    cand_j = [0.0, length]
    if gamma != 0.0:
        # g' stationary where sin(omega u + phi) = 0.
        for k in range(-1, int(omega * length / _PI) + 3):
            cand_j.append((k * _PI - phi) / omega)
        # g stationary where g' = 0: cos(omega u + phi) = -beta / (gamma omega).
        ratio = -beta / (gamma * omega)
        if abs(ratio) <= 1.0:
            base = math.acos(ratio)
            for k in range(-1, int(omega * length / (2 * _PI)) + 3):
                cand_a += [(base + 2 * k * _PI - phi) / omega, (-base + 2 * k * _PI - phi) / omega]
    inside = [u for u in cand_a if 0.0 <= u <= length]
    inside_j = [u for u in cand_j if 0.0 <= u <= length]
    u_a = np.asarray(inside)
    u_j = np.asarray(inside_j)
    g = alpha + beta * u_a + gamma * np.sin(omega * u_a + phi)
    gp = beta + gamma * omega * np.cos(omega * u_j + phi)
    return float(np.max(np.abs(g))), float(np.max(np.abs(gp)))


def peak_factors(
    law: str,
    blend_fraction: float = DEFAULT_BLEND_FRACTION,
    cruise_fraction: float = 0.0,
) -> PeakFactors:
    """Peak velocity, acceleration and jerk of ``law`` in units of h/T^k.

    Derived from the pieces: the extremes of each piece's closed form at its ends and
    stationary points (no sampling), then scaled by the amplitude ``1/D``.
    """
    validate_move_parameters(law, 1.0, 1.0, blend_fraction, cruise_fraction)
    b = float(blend_fraction)
    c = float(cruise_fraction)
    pieces, _, vend, xend = _chain(law, b, NUMPY)
    g_max, gp_max = 0.0, 0.0
    for k, piece in enumerate(pieces):
        end = pieces[k + 1][0] if k + 1 < len(pieces) else 0.5
        ga, gj = _piece_extremes(piece, end - piece[0])
        g_max, gp_max = max(g_max, ga), max(gp_max, gj)
    d = 2.0 * (1.0 - c) ** 2 * xend + c * (1.0 - c) * vend
    # g does not return to 0 at the ends (or at the half): acceleration jumps there.
    g0 = evaluate_shape(law, 0.0, b)[0]
    g_half = evaluate_shape(law, 0.5, b)[0]
    jumps = abs(float(g0)) > 1e-12 or abs(float(g_half)) > 1e-12
    jerk = math.inf if jumps else gp_max / ((1.0 - c) * d)
    return PeakFactors(
        velocity=float((1.0 - c) * vend / d), acceleration=float(g_max / d), jerk=float(jerk)
    )


def time_marks(
    law: str,
    T: float,
    blend_fraction: float = DEFAULT_BLEND_FRACTION,
    cruise_fraction: float = 0.0,
) -> np.ndarray:
    """Times [s] from the move's start where a piece of ``law`` starts or ends."""
    validate_move_parameters(law, 1.0, T, blend_fraction, cruise_fraction)
    tm = (1.0 - cruise_fraction) * T
    starts = [float(p[0]) for p in shape_pieces(law, float(blend_fraction))]
    half = [s * tm for s in starts] + [0.5 * tm]
    marks = half + [T - m for m in half]
    return np.unique(np.round(np.asarray(marks, dtype=float), 15))


class LawTrajectory(Trajectory):
    """One move of an analytical law.

    Parameters
    ----------
    law : str
        One of :data:`LAW_NAMES`.
    h : float
        Signed displacement [m].
    T : float
        Duration [s].
    blend_fraction : float
        t1 / ((1 - cruise_fraction) T) in :data:`BLEND_FRACTION_RANGE` (t1/T without
        cruise).
    cruise_fraction : float
        Share of T at constant velocity, in [0, 1).
    x0 : float
        Start position [m].
    t0 : float
        Start time [s].
    """

    def __init__(
        self,
        law: str,
        h: float,
        T: float,
        blend_fraction: float = DEFAULT_BLEND_FRACTION,
        cruise_fraction: float = 0.0,
        x0: float = 0.0,
        t0: float = 0.0,
    ) -> None:
        validate_move_parameters(law, h, T, blend_fraction, cruise_fraction, x0, t0)
        self.law = law
        self.h = float(h)
        self.duration_s = float(T)
        self.blend_fraction = float(blend_fraction)
        self.cruise_fraction = float(cruise_fraction)
        self.x0 = float(x0)
        self.t_start_s = float(t0)

    def __repr__(self) -> str:
        return (
            f"LawTrajectory({self.law!r}, h={self.h}, T={self.duration_s}, "
            f"blend_fraction={self.blend_fraction}, cruise_fraction={self.cruise_fraction}, "
            f"x0={self.x0}, t0={self.t_start_s})"
        )

    def evaluate(self, t: Any, xp: Backend) -> tuple[Any, Any, Any, Any]:
        """x, v, a, j at ``t`` with backend ``xp``."""
        return evaluate_law(
            self.law,
            t,
            self.h,
            self.duration_s,
            self.blend_fraction,
            self.cruise_fraction,
            self.x0,
            self.t_start_s,
            xp,
        )

    def peak_factors(self) -> PeakFactors:
        """Peak factors of this move's law, blend and cruise."""
        return peak_factors(self.law, self.blend_fraction, self.cruise_fraction)

    def breakpoints(self) -> np.ndarray:
        """Absolute times [s] of the law's time marks."""
        return self.t_start_s + time_marks(
            self.law, self.duration_s, self.blend_fraction, self.cruise_fraction
        )
