"""A smooth surrogate of rainflow + Goodman + Miner damage for one point-to-point move.

What it approximates
--------------------
The exact damage (:func:`motionopt.metrics.fatigue.fatigue_damage`) of a torque history
``T(t)`` is ``D = sum_i n_i (T_eq,i / Tn)^b`` over the rainflow cycles, with the
Goodman amplitude ``T_eq = (range/2) / (1 - |mean| / Su)``. Rainflow is a discrete
algorithm on the reversals: not differentiable. For one move that starts and ends at
rest the history is, to first order, a *large excursion* (the static torque
``T_s``, the acceleration peak ``M``, the deceleration trough ``m``, back to the static
torque ``T_e``; the order of M and m flips for a lowering move) with *small
oscillations* (the wire-payload and torsional modes) superposed. The surrogate is the
sum of two terms, one for each:

1. **Large excursion**: rainflow counts the four-point history ``[T_s, M, m, T_e]`` as
   exactly three half cycles, ``(T_s, M)``, ``(M, m)`` and ``(m, T_e)`` (ASTM three-point
   rule: the first range contains the starting point, the rest is residue). So

       D_main = 1/2 [d(T_s, M) + d(M, m) + d(m, T_e)],
       d(a, b) = ( |a - b| / 2 / (1 - |a + b| / (2 Su)) / Tn )^b.

   ``d`` increases with the range and with the mean magnitude, so ``D_main`` is
   monotone increasing in ``M`` and decreasing in ``m`` (for ``|M|, |m| < Su``). In the
   optimiser ``M`` and ``m`` are epigraph variables (``M >= T_k``, ``m <= T_k`` at every
   collocation point): smooth constraints, and at the optimum ``M = max T``,
   ``m = min T`` exactly, because the damage pushes them there.
2. **Small oscillations**: ``y = HP(T)``, the torque through a second-order
   Butterworth high-pass whose corner (a problem setting) lies between the move's
   time scale and the lowest structural mode. For a cycle of amplitude ``A`` of a
   sinusoid, ``int |y'| |y|^(b-1) dt = 4 A^b / b`` over one period, so

       D_osc = (b/4) int |y'| |y|^(b-1) / (Tn (1 - |T - y| / Su))^b dt

   counts each full oscillation cycle as ``(A_eq / Tn)^b``, like rainflow, and is a
   smooth integral (``|z|`` is replaced by ``sqrt(z^2 + eps^2)``, ``eps`` a small torque).

Where it is exact
-----------------
``D_main`` is exact for a history made of the monotone rise to ``M``, the fall to ``m``
and the return to the static torque (a vibration-free move); ``D_osc`` is exact, per
full cycle, for a sinusoid riding on a constant mean. Between the two (an oscillation
that interrupts a ramp, a decaying ring-down counted in half cycles) it is an
approximation; its validation is a rank correlation with the exact damage over random
members of the motion family and the relative error at every optimum (see the
benchmark ``tests/benchmarks/test_bench_optimize.py``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from motionopt.errors import DataError, ParameterError
from motionopt.profiles.trajectory import NUMPY, Backend

__all__ = [
    "SurrogateSettings",
    "SurrogateResult",
    "half_cycle_damage",
    "excursion_damage",
    "oscillation_density",
    "highpass_matrices",
    "highpass_states",
    "highpass_filter",
    "damage_surrogate",
]

#: Torque scale of the smooth |z| in the oscillation term [N m].
SMOOTH_ABS_EPS_NM = 0.5


@dataclass(frozen=True)
class SurrogateSettings:
    """Constants of the surrogate (from the problem's fatigue and optimize sections).

    Attributes
    ----------
    exponent : float
        S-N exponent b.
    ultimate_torque_Nm : float
        Su [N m].
    rated_torque_Nm : float
        Tn [N m].
    highpass_hz : float
        Corner of the high-pass that isolates the oscillations [Hz].
    hoisting : bool
        True when the acceleration peak comes first (h > 0), so the history is
        ``[T_s, M, m, T_e]``; False for ``[T_s, m, M, T_e]``.
    """

    exponent: float
    ultimate_torque_Nm: float
    rated_torque_Nm: float
    highpass_hz: float
    hoisting: bool = True

    def __post_init__(self) -> None:
        for name in ("exponent", "ultimate_torque_Nm", "rated_torque_Nm", "highpass_hz"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v > 0.0):
                raise ParameterError(f"{name} = {v!r}: expected a finite number > 0")


@dataclass(frozen=True)
class SurrogateResult:
    """Surrogate damage of one torque history (rated-cycle equivalents, like damage_miner).

    Attributes
    ----------
    success : bool
    status : str
    damage : float
        ``damage_excursion + damage_oscillation`` [-].
    damage_excursion : float
        The three half cycles of the large excursion [-].
    damage_oscillation : float
        The small cycles [-].
    peak_Nm, trough_Nm : float
        M and m [N m].
    """

    success: bool
    status: str
    damage: float
    damage_excursion: float
    damage_oscillation: float
    peak_Nm: float
    trough_Nm: float


def half_cycle_damage(a: Any, b: Any, st: SurrogateSettings, xp: Backend = NUMPY) -> Any:
    """Damage ``d(a, b)`` of one full cycle between torques ``a`` and ``b`` [N m].

    Smooth in ``a, b`` wherever ``a != b`` (and ``(a - b)^2`` keeps it smooth at 0
    for b >= 2). Half of it is a half cycle.
    """
    amp = 0.5 * xp.sqrt((a - b) ** 2 + 1e-12)
    mean = 0.5 * xp.sqrt((a + b) ** 2 + 1e-12)
    return (amp / (1.0 - mean / st.ultimate_torque_Nm) / st.rated_torque_Nm) ** st.exponent


def excursion_damage(
    start: Any, peak: Any, trough: Any, end: Any, st: SurrogateSettings, xp: Backend = NUMPY
) -> Any:
    """``D_main``: the three half cycles of ``[T_s, M, m, T_e]`` (or ``[T_s, m, M, T_e]``)."""
    first, second = (peak, trough) if st.hoisting else (trough, peak)
    return 0.5 * (
        half_cycle_damage(start, first, st, xp)
        + half_cycle_damage(first, second, st, xp)
        + half_cycle_damage(second, end, st, xp)
    )


def oscillation_density(
    torque: Any, y: Any, ydot: Any, st: SurrogateSettings, xp: Backend = NUMPY, *,
    eps_Nm: float = SMOOTH_ABS_EPS_NM, eps_rate_Nm_s: float = SMOOTH_ABS_EPS_NM,
) -> Any:
    """Integrand of ``D_osc`` [1/s] at one instant (torque, its high-pass y and y').

    ``eps_Nm`` and ``eps_rate_Nm_s`` are the widths of the smooth ``|y|`` [N m] and
    ``|y'|`` [N m/s] (:data:`SMOOTH_ABS_EPS_NM` for both by default).
    """
    eps2 = eps_Nm**2
    b = st.exponent
    level = xp.sqrt((torque - y) ** 2 + eps2)
    scale = st.rated_torque_Nm * (1.0 - level / st.ultimate_torque_Nm)
    return (0.25 * b * xp.sqrt(ydot**2 + eps_rate_Nm_s**2) * (y**2 + eps2) ** (0.5 * (b - 1.0))
            / scale**b)


def highpass_matrices(highpass_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """State matrices of the 2nd-order Butterworth high-pass, ``z' = F z + G T``.

    The output is ``y = T - z[0]``: ``z[0]`` is a type-2 low-pass (it follows ramps
    without a steady error), ``(2 zeta w s + w^2) / (s^2 + 2 zeta w s + w^2)``, whose
    complement ``s^2 / (s^2 + 2 zeta w s + w^2)`` is the high-pass; ``zeta = 1/sqrt 2``.
    ``y' = T' - z0'`` needs ``T'``; the oscillation term uses ``y' = -(z0')`` + ``T'``.
    """
    w = 2.0 * np.pi * float(highpass_hz)
    two_zw = np.sqrt(2.0) * w
    f = np.array([[-two_zw, 1.0], [-(w**2), 0.0]])
    g = np.array([two_zw, w**2])
    return f, g


def highpass_states(t: np.ndarray, torque: np.ndarray, highpass_hz: float) -> np.ndarray:
    """States ``z`` (shape (n, 2); ``z0`` the low-pass torque) of the filter of
    :func:`highpass_matrices` on a sampled torque, exact for FOH input.

    The filter starts at rest on the first sample (the move starts at rest). ``t`` is
    uniform (every simulation's output grid; spacing equal to ``numpy.allclose``, as
    :func:`scipy.signal.lsim` requires): the exact FOH discretisation runs as an IIR
    filter (:func:`scipy.signal.sosfilt`, compiled) instead of lsim's per-sample Python
    loop (0.05 s on a move's 3000 samples, a tenth of a warm optimum).

    Raises
    ------
    DataError
        Fewer than 2 samples, or unequal steps.
    """
    t = np.asarray(t, dtype=float)
    torque = np.asarray(torque, dtype=float)
    dt = np.diff(t)
    if t.size < 2 or not (dt[0] > 0.0 and np.allclose(dt, dt[0])):
        raise DataError(f"the surrogate's filter needs a uniform time grid of >= 2 samples "
                        f"(got {t.size} samples, steps {dt.min() if dt.size else 0:.3g}-"
                        f"{dt.max() if dt.size else 0:.3g} s)")
    from scipy.signal import sosfilt, sosfilt_zi

    # z' = F z + G T with T linear between samples, from the steady state of T[0].
    sections = _foh_sections(float(highpass_hz), float(dt[0]))
    out = np.empty((torque.size, len(sections)))
    for i, sos in enumerate(sections):
        out[:, i], _ = sosfilt(sos, torque, zi=sosfilt_zi(sos) * torque[0])
    return out


@functools.lru_cache(maxsize=16)
def _foh_sections(highpass_hz: float, dt: float) -> tuple[np.ndarray, ...]:
    """The filter of :func:`highpass_matrices` sampled every ``dt`` [s] with a
    first-order hold: the exact recursion ``z+ = A z + B0 u + B1 u+`` as the state-space
    system of ``w = z - B1 u`` (``w+ = A w + (A B1 + B0) u``, ``z = w + B1 u``), one
    second-order section per state. Cached: a front filters every move with the same
    filter and step."""
    from scipy.linalg import expm
    from scipy.signal import ss2tf, tf2sos

    f, g = highpass_matrices(highpass_hz)
    n = f.shape[0]
    # Van Loan's block exponential gives A and the integrals that weigh u and u+.
    big = np.zeros((n + 2, n + 2))
    big[:n, :n], big[:n, n] = f * dt, g * dt
    big[n, n + 1] = 1.0
    e = expm(big)
    a, gam1, b1 = e[:n, :n], e[:n, n], e[:n, n + 1]
    b0 = gam1 - b1
    sections = []
    for i in range(n):
        c = np.zeros((1, n))
        c[0, i] = 1.0
        num, den = ss2tf(a, (a @ b1 + b0)[:, None], c, np.array([[b1[i]]]))
        sections.append(tf2sos(np.ravel(num), den))
    return tuple(sections)


def highpass_filter(t: np.ndarray, torque: np.ndarray, highpass_hz: float) -> tuple:
    """High-pass ``y`` of a sampled torque and its derivative ``y'`` (exact for FOH input).

    The filter starts at rest on the first sample (the move starts at rest).
    """
    f, g = highpass_matrices(highpass_hz)
    states = highpass_states(t, torque, highpass_hz)
    y = torque - states[:, 0]
    zdot = states @ f.T + np.outer(torque, g)
    tdot = np.gradient(torque, t)
    return y, tdot - zdot[:, 0]


def damage_surrogate(t: np.ndarray, torque: np.ndarray, st: SurrogateSettings) -> SurrogateResult:
    """The surrogate on a sampled torque history (the same formulas as the optimiser).

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing times [s] of one move with its settling, at rest at both ends.
    torque : array_like, shape (n,)
        Torque at the counted location [N m].
    st : SurrogateSettings

    Returns
    -------
    SurrogateResult
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(torque, dtype=float)
    if t.ndim != 1 or x.shape != t.shape or t.size < 3:
        raise DataError(f"t and torque must be 1-D of equal length >= 3, got {t.shape}, {x.shape}")
    if not (np.all(np.isfinite(x)) and np.all(np.diff(t) > 0.0)):
        raise DataError("torque must be finite and t strictly increasing")
    peak, trough = float(np.max(x)), float(np.min(x))
    main = float(excursion_damage(x[0], peak, trough, x[-1], st))
    y, ydot = highpass_filter(t, x, st.highpass_hz)
    dens = oscillation_density(x, y, ydot, st)
    osc = float(np.sum(0.5 * (dens[1:] + dens[:-1]) * np.diff(t)))
    return SurrogateResult(
        success=True,
        status="ok",
        damage=main + osc,
        damage_excursion=main,
        damage_oscillation=osc,
        peak_Nm=peak,
        trough_Nm=trough,
    )
