"""A free-form reference: piecewise-linear jerk on equal pieces, and a search over it.

Design
------
The parameterised family (:mod:`motionopt.optimize.family`) has five parameters; to see
how far its best member is from the best possible move, this module gives a move whose
jerk is *any* continuous piecewise-linear function of time on ``N`` equal pieces of
``dt = T / N``: nodal values ``j_0 .. j_N`` with ``j_0 = j_N = 0`` (so the jerk, the
acceleration and the velocity all start and end at zero) and ``n = N - 1`` free interior
values. On piece ``k``, with local time ``u in [0, dt]`` and slope
``s_k = (j_{k+1} - j_k) / dt``, the kinematics are exact polynomials,

    j = j_k + s_k u
    a = a_k + j_k u + s_k u^2 / 2
    v = v_k + a_k u + j_k u^2 / 2 + s_k u^3 / 6
    x = x_k + v_k u + a_k u^2 / 2 + j_k u^3 / 6 + s_k u^4 / 24,

whose end values start the next piece: no quadrature anywhere.

The end conditions are three linear equations in the interior nodes. With the hat
function ``phi_k`` of node ``t_k = k dt`` (``int phi_k = dt``, symmetric, and
``int (t - t_k)^2 phi_k = dt^3 / 6``), ``a(T) = int j``, ``v(T) = int (T - t) j`` and
``x(T) = int (T - t)^2 / 2 j`` give exactly

    a(T) = dt sum_k j_k
    v(T) = dt sum_k (T - t_k) j_k
    x(T) = dt / 2 sum_k ((T - t_k)^2 + dt^2 / 6) j_k.

Written in normalised units (time / T, jerk / (h / T^3)) the matrix depends on ``n``
only: ``M n_hat = (0, 0, 1)``. Its minimum-norm solution ``p`` and an orthonormal basis
``B`` of its null space parameterise every admissible move by a free vector ``z`` of
``n - 3`` values, ``j = h / T^3 (p + B z)``: the move ends exactly at ``x0 + h`` at
rest for every ``z`` and ``T``, so the optimiser needs no equality constraints, and
``z`` (the shape) is decoupled from ``T`` (the time scale).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from motionopt.errors import ParameterError
from motionopt.optimize.blackbox import BlackBoxResult, cobyla_search
from motionopt.optimize.evaluate import DesignEvaluation, evaluate_trajectory
from motionopt.optimize.family import FamilyParams, FamilyPeaks, FamilyTrajectory
from motionopt.optimize.spec import ObjectiveSpec
from motionopt.optimize.window import MoveCase
from motionopt.profiles.trajectory import Backend, Trajectory, select_by_start

__all__ = [
    "MIN_INTERIOR_NODES",
    "END_TOLERANCE",
    "FreeformParams",
    "FreeformTrajectory",
    "FreeformResult",
    "end_condition_matrix",
    "free_dimension",
    "freeform_from_free",
    "free_coordinates",
    "fit_freeform",
    "freeform_optimize",
]

#: Fewest interior nodes: three are fixed by the end conditions, one must stay free.
MIN_INTERIOR_NODES = 4

#: Relative tolerance of the end conditions of a move built directly from parameters.
END_TOLERANCE = 1e-9

#: Gauss-Legendre points per sub-interval of the jerk projection in :func:`fit_freeform`.
_FIT_QUADRATURE_POINTS = 16


# --------------------------------------------------------------------------- parameters


@dataclass(frozen=True)
class FreeformParams:
    """One free-form move: its duration and the interior nodal jerk values.

    Attributes
    ----------
    duration_s : float
        Move duration T [s].
    jerk_nodes_m_s3 : tuple of float
        Jerk [m/s^3] at the interior nodes ``t_k = k T / N``, ``k = 1 .. N - 1``, of
        the ``N = len + 1`` equal pieces; the jerk at ``t = 0`` and ``t = T`` is 0.
        At least :data:`MIN_INTERIOR_NODES` values.
    """

    duration_s: float
    jerk_nodes_m_s3: tuple[float, ...]

    def __post_init__(self) -> None:
        t = self.duration_s
        try:
            # Text and booleans convert to floats but are not durations.
            ft = math.nan if isinstance(t, str | bytes | bool) else float(t)
        except (TypeError, ValueError):
            ft = math.nan
        if not math.isfinite(ft):
            raise ParameterError(f"duration_s = {t!r}: expected a finite number [s]")
        if not ft > 0.0:
            raise ParameterError(f"duration_s = {t!r}: expected a duration > 0 s")
        nodes = self.jerk_nodes_m_s3
        if isinstance(nodes, str) or not isinstance(nodes, Sequence | np.ndarray):
            raise ParameterError(
                f"jerk_nodes_m_s3 = {nodes!r}: expected a sequence of at least "
                f"{MIN_INTERIOR_NODES} finite jerk values [m/s^3]"
            )
        if len(nodes) < MIN_INTERIOR_NODES:
            raise ParameterError(
                f"jerk_nodes_m_s3 = {tuple(nodes)!r}: expected at least {MIN_INTERIOR_NODES} "
                f"interior nodes (three are fixed by the end conditions), got {len(nodes)}"
            )
        values = []
        for k, v in enumerate(nodes):
            try:
                fv = math.nan if isinstance(v, str | bytes | bool) else float(v)
            except (TypeError, ValueError):
                fv = math.nan
            if not math.isfinite(fv):
                raise ParameterError(
                    f"jerk_nodes_m_s3[{k}] = {v!r}: expected a finite jerk [m/s^3]"
                )
            values.append(fv)
        # Store plain floats in a tuple so that equal moves compare and hash equal,
        # whatever sequence type the caller passed.
        object.__setattr__(self, "duration_s", ft)
        object.__setattr__(self, "jerk_nodes_m_s3", tuple(values))

    @property
    def n_nodes(self) -> int:
        """Number of interior nodes ``N - 1``."""
        return len(self.jerk_nodes_m_s3)

    @property
    def n_pieces(self) -> int:
        """Number of equal pieces ``N``."""
        return len(self.jerk_nodes_m_s3) + 1

    def as_dict(self) -> dict[str, Any]:
        """Field names to values (for JSON output)."""
        return {"duration_s": self.duration_s, "jerk_nodes_m_s3": list(self.jerk_nodes_m_s3)}


def _check_n_nodes(n_nodes: Any) -> int:
    """``n_nodes`` as an int, or ParameterError."""
    if isinstance(n_nodes, bool) or not isinstance(n_nodes, int | np.integer) \
            or int(n_nodes) < MIN_INTERIOR_NODES:
        raise ParameterError(
            f"n_nodes = {n_nodes!r}: expected an integer >= {MIN_INTERIOR_NODES} "
            "(interior nodes of the piecewise-linear jerk)"
        )
    return int(n_nodes)


def _check_displacement(h: Any) -> float:
    """``h`` as a float, or ParameterError (a free-form move needs h != 0)."""
    try:
        fh = float(h)
    except (TypeError, ValueError):
        fh = math.nan
    if not math.isfinite(fh) or fh == 0.0:
        raise ParameterError(f"h = {h!r}: expected a finite non-zero displacement [m]")
    return fh


def free_dimension(n_nodes: int) -> int:
    """Number of free values ``n_nodes - 3`` (three fixed by a(T) = v(T) = 0, x(T) = h).

    Raises
    ------
    ParameterError
        If ``n_nodes`` is not an integer >= :data:`MIN_INTERIOR_NODES`.
    """
    return _check_n_nodes(n_nodes) - 3


def end_condition_matrix(n_nodes: int) -> np.ndarray:
    """The normalised end-condition matrix ``M`` (3, n_nodes) of the module docstring.

    Rows ``a(T) / T``, ``v(T) / T^2``, ``x(T) / T^3`` per unit interior nodal jerk (the
    exact integrals of the hat functions on the unit interval).
    """
    n = _check_n_nodes(n_nodes)
    dt = 1.0 / (n + 1)
    rest = 1.0 - dt * np.arange(1, n + 1)  # T - t_k, normalised
    return np.vstack([np.full(n, dt), dt * rest, 0.5 * dt * (rest**2 + dt**2 / 6.0)])


@functools.lru_cache(maxsize=64)
def _basis(n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """``(p, B)``: minimum-norm normalised nodes with x(T) = 1 and the null basis of M.

    Cached (read-only arrays): every evaluation of an optimisation maps its free vector
    through the same basis.
    """
    m = end_condition_matrix(n_nodes)
    _, _, vt = np.linalg.svd(m)
    p = np.linalg.lstsq(m, np.array([0.0, 0.0, 1.0]), rcond=None)[0]
    b = vt[3:].T.copy()
    # SVD leaves each basis vector's sign free; fix it (largest entry positive) so that
    # the free coordinates of a move do not depend on the LAPACK build.
    idx = np.argmax(np.abs(b), axis=0)
    b *= np.sign(b[idx, np.arange(b.shape[1])])
    p.setflags(write=False)
    b.setflags(write=False)
    return p, b


def freeform_from_free(h: float, T: float, z: Any) -> FreeformParams:
    """The free-form move of duration ``T`` with free coordinates ``z``.

    Parameters
    ----------
    h : float
        Signed displacement [m].
    T : float
        Duration [s].
    z : array_like, shape (n_nodes - 3,)
        Free coordinates, in units of ``h / T^3`` (normalised jerk): the nodes are
        ``h / T^3 (p + B z)`` (see the module docstring).

    Returns
    -------
    FreeformParams
        A move with ``x(T) = h`` and ``v(T) = a(T) = 0`` exactly (to rounding).
    """
    fh = _check_displacement(h)
    zz = np.atleast_1d(np.asarray(z, dtype=float))
    if zz.ndim != 1 or zz.size < 1 or not np.all(np.isfinite(zz)):
        raise ParameterError(
            f"z = {z!r}: expected a vector of at least 1 finite free coordinate [-]"
        )
    try:
        fT = float(T)
    except (TypeError, ValueError):
        fT = math.nan
    if not (math.isfinite(fT) and fT > 0.0):
        raise ParameterError(f"T = {T!r}: expected a duration > 0 s")
    p, b = _basis(zz.size + 3)
    return FreeformParams(fT, tuple(fh / fT**3 * (p + b @ zz)))


def free_coordinates(h: float, params: FreeformParams) -> np.ndarray:
    """The free coordinates ``z`` of a move (inverse of :func:`freeform_from_free`).

    ``p`` is orthogonal to the null space of ``M``, so ``z = B^T (n_hat - p)``; exact for
    a move that meets its end conditions, a projection onto the admissible set otherwise.
    """
    fh = _check_displacement(h)
    p, b = _basis(params.n_nodes)
    n_hat = np.asarray(params.jerk_nodes_m_s3) * params.duration_s**3 / fh
    return b.T @ (n_hat - p)


# --------------------------------------------------------------------------- trajectory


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
        If ``h`` is zero or not finite, or if the nodes do not end the move at ``x0 + h``
        at rest within :data:`END_TOLERANCE` (relative to ``h``, ``h / T``, ``h / T^2``).
    """

    def __init__(self, h: float, params: FreeformParams, x0: float = 0.0,
                 t0: float = 0.0) -> None:
        self.h = _check_displacement(h)
        if not isinstance(params, FreeformParams):
            raise ParameterError(f"params = {params!r}: expected a FreeformParams")
        self.params = params
        self.duration_s = params.duration_s
        self.x0 = float(x0)
        self.t_start_s = float(t0)
        T = self.duration_s
        nodes = np.asarray(params.jerk_nodes_m_s3)
        # The end conditions from the exact closed form (not the recursion below), each
        # relative to the scale h / T^i of its quantity.
        a_end, v_end, x_end = end_condition_matrix(params.n_nodes) @ nodes * T ** np.arange(1, 4)
        errors = {
            "a(T)": abs(a_end) * T**2 / abs(self.h),
            "v(T)": abs(v_end) * T / abs(self.h),
            "x(T) - h": abs(x_end - self.h) / abs(self.h),
        }
        bad = {k: v for k, v in errors.items() if not v <= END_TOLERANCE}
        if bad:
            which = ", ".join(f"{k} off by {v:.3g}" for k, v in bad.items())
            raise ParameterError(
                f"jerk_nodes_m_s3 = {params.jerk_nodes_m_s3!r}: expected nodes that end the "
                f"move at x0 + h = {self.x0 + self.h:g} m at rest within {END_TOLERANCE:g} "
                f"relative ({which}; build them with freeform_from_free)"
            )
        self._dt = T / params.n_pieces
        self._coefficients = _piece_coefficients(nodes, self._dt)

    def __repr__(self) -> str:
        return f"FreeformTrajectory(h={self.h}, params={self.params}, x0={self.x0})"

    def evaluate(self, t: Any, xp: Backend) -> tuple[Any, Any, Any, Any]:
        """x [m], v [m/s], a [m/s^2], j [m/s^3] at ``t`` [s] with backend ``xp``.

        The move rests at ``x0`` before ``t0`` and at ``x0 + h`` after ``t0 + T``.
        """
        T, dt = self.duration_s, self._dt
        tau = t - self.t_start_s
        c = self._coefficients
        if xp.name == "casadi":
            uc = xp.clip(tau, 0.0, T)
            # A flat if_else chain over the pieces selects each coefficient: constants
            # only, so the polynomial below appears once in the expression graph.
            starts = list(dt * np.arange(c.shape[0]))
            tk, xk, vk, ak, jk, sk = (
                select_by_start(uc, starts, [float(v) for v in c[:, i]], xp)
                for i in range(6)
            )
        else:
            uc = np.clip(tau, 0.0, T)
            k = np.clip(np.floor(uc / dt), 0, c.shape[0] - 1).astype(int)
            tk, xk, vk, ak, jk, sk = (c[k, i] for i in range(6))
        u = uc - tk
        j = jk + sk * u
        a = ak + u * (jk + u * (sk / 2.0))
        v = vk + u * (ak + u * (jk / 2.0 + u * (sk / 6.0)))
        x = xk + u * (vk + u * (ak / 2.0 + u * (jk / 6.0 + u * (sk / 24.0))))
        before, after = tau < 0.0, tau > T
        zero = xp.zeros_like(u)
        x = xp.where(before, self.x0 + zero, xp.where(after, self.x0 + self.h + zero,
                                                      self.x0 + x))
        v, a, j = (xp.where(before, zero, xp.where(after, zero, q)) for q in (v, a, j))
        return x, v, a, j

    def peaks(self) -> FamilyPeaks:
        """Peak |v| [m/s], |a| [m/s^2], |j| [m/s^3] of this move (exact).

        The jerk peaks at a node; the acceleration at a node or where the jerk crosses
        zero inside a piece; the velocity at a node or where the acceleration does.
        """
        c = self._coefficients
        dt = self._dt
        _, _, vk, ak, jk, sk = c.T
        # The piece starts cover every node but the last, where v = a = j = 0.
        a_cand = [np.abs(ak)]
        v_cand = [np.abs(vk)]
        for k in range(c.shape[0]):
            # a' = j_k + s_k u = 0 inside the piece
            for u in _roots_in(np.array([jk[k], sk[k]]), dt):
                a_cand.append([abs(ak[k] + jk[k] * u + sk[k] * u**2 / 2.0)])
            # v' = a_k + j_k u + s_k u^2 / 2 = 0 inside the piece
            for u in _roots_in(np.array([ak[k], jk[k], sk[k] / 2.0]), dt):
                v_cand.append([abs(vk[k] + ak[k] * u + jk[k] * u**2 / 2.0
                                   + sk[k] * u**3 / 6.0)])
        return FamilyPeaks(
            velocity_m_s=float(np.max(np.concatenate(v_cand))),
            acceleration_m_s2=float(np.max(np.concatenate(a_cand))),
            jerk_m_s3=float(np.max(np.abs(jk))),
        )

    def breakpoints(self) -> np.ndarray:
        """Absolute times [s] of the nodes (the jerk's kinks), both ends included."""
        n = self.params.n_pieces
        marks = self._dt * np.arange(n + 1)
        marks[-1] = self.duration_s  # exactly T, not N * (T / N)
        return self.t_start_s + marks


def _piece_coefficients(nodes: np.ndarray, dt: float) -> np.ndarray:
    """Per piece ``(t_k, x_k, v_k, a_k, j_k, s_k)``, shape (N, 6), x relative to x0.

    The start states follow from the exact polynomials of the previous piece.
    """
    j = np.concatenate([[0.0], nodes, [0.0]])
    n = j.size - 1
    s = np.diff(j) / dt
    out = np.zeros((n, 6))
    x = v = a = 0.0
    for k in range(n):
        out[k] = (k * dt, x, v, a, j[k], s[k])
        x, v, a = (
            x + dt * (v + dt * (a / 2.0 + dt * (j[k] / 6.0 + dt * s[k] / 24.0))),
            v + dt * (a + dt * (j[k] / 2.0 + dt * s[k] / 6.0)),
            a + dt * (j[k] + dt * s[k] / 2.0),
        )
    return out


def _roots_in(coeffs: np.ndarray, length: float) -> list[float]:
    """Real roots in ``(0, length)`` of ``sum_i coeffs[i] u^i`` (degree <= 2)."""
    c = np.trim_zeros(np.asarray(coeffs, dtype=float), "b")
    if c.size < 2:
        return []
    r = np.roots(c[::-1])
    r = r[np.abs(r.imag) <= 1e-12 * max(1.0, length)].real
    return [float(u) for u in r if 0.0 < u < length]


# --------------------------------------------------------------------------- fit


def fit_freeform(trajectory: Trajectory, n_nodes: int) -> FreeformParams:
    """Least-squares projection of a move's jerk onto the free-form moves.

    Minimises ``int_0^T (j_ff - j_ref)^2 dt`` over the admissible nodes (the end
    conditions hold exactly), for the same duration, start and displacement as
    ``trajectory``: ``z = (B^T G B)^{-1} B^T (b - G p)`` with the hat functions' Gram
    matrix ``G`` (exact) and their inner products ``b`` with the reference jerk
    (Gauss-Legendre on sub-intervals split at the nodes and at the reference's own
    breakpoints, where its jerk may jump).

    Parameters
    ----------
    trajectory : Trajectory
        The move to fit (e.g. a :class:`~motionopt.optimize.family.FamilyTrajectory`),
        resting outside ``[t_start_s, t_end_s]``.
    n_nodes : int
        Interior nodes of the fit.

    Returns
    -------
    FreeformParams
        Build the move with ``FreeformTrajectory(h, params, x0, t0)``, where ``h``,
        ``x0`` and ``t0`` are the reference's.
    """
    n = _check_n_nodes(n_nodes)
    T = float(trajectory.duration_s)
    t0 = float(trajectory.t_start_s)
    ends = trajectory.sample([t0, t0 + T]).position
    h = _check_displacement(float(ends[1] - ends[0]))
    # Normalised time sigma = (t - t0) / T and jerk j T^3 / h (the basis's units).
    d = 1.0 / (n + 1)
    cuts = [d * np.arange(n + 2)]
    try:
        extra = (np.asarray(trajectory.breakpoints(), dtype=float) - t0) / T
        cuts.append(extra[(extra > 0.0) & (extra < 1.0)])
    except NotImplementedError:
        pass
    edges = np.unique(np.concatenate(cuts))
    edges = edges[np.concatenate([[True], np.diff(edges) > 1e-14])]
    g_nodes, g_weights = np.polynomial.legendre.leggauss(_FIT_QUADRATURE_POINTS)
    lo, hi = edges[:-1, None], edges[1:, None]
    sig = (0.5 * (hi - lo) * g_nodes + 0.5 * (hi + lo)).ravel()
    w = (0.5 * (hi - lo) * g_weights).ravel()
    jref = trajectory.sample(t0 + T * sig).jerk * T**3 / h
    # Hat function of interior node k = 1..n at sigma.
    phi = np.clip(1.0 - np.abs(sig[None, :] / d - np.arange(1, n + 1)[:, None]), 0.0, None)
    b_vec = phi @ (w * jref)
    gram = np.diag(np.full(n, 2.0 * d / 3.0)) + np.diag(np.full(n - 1, d / 6.0), 1) \
        + np.diag(np.full(n - 1, d / 6.0), -1)
    p, basis = _basis(n)
    z = np.linalg.solve(basis.T @ gram @ basis, basis.T @ (b_vec - gram @ p))
    return freeform_from_free(h, T, z)


# --------------------------------------------------------------------------- search


#: The outcome of :func:`freeform_optimize`: the black-box search's result, with
#: ``params`` a :class:`FreeformParams`.
FreeformResult = BlackBoxResult


def freeform_optimize(
    problem: Any,
    case: MoveCase,
    spec: ObjectiveSpec,
    refs: tuple[float, float, float],
    start: FamilyParams | FreeformParams,
    *,
    n_nodes: int = 12,
    model: str = "full",
    max_evaluations: int = 400,
) -> FreeformResult:
    """Minimise the scalarised exact objective over the free-form moves with COBYLA.

    The search variables are ``(T / T_start, z / z_scale)``, with ``z`` the free
    coordinates (:func:`freeform_from_free`) and ``z_scale`` the RMS normalised nodal
    jerk of the start, so that COBYLA's first steps change the duration by 10 % and the
    shape by 10 % of its size. Every move it proposes ends at the target at rest by
    construction; the limits and epsilon bounds are the black-box search's
    (:func:`motionopt.optimize.blackbox.blackbox_optimize`), and so is the scalarised
    objective. Deterministic: a fixed start and no randomness.

    Parameters
    ----------
    problem : Problem
        With an [optimize] section.
    case : MoveCase
    spec : ObjectiveSpec
    refs : tuple of float
        ``(T_ref, JE_ref, D_ref)`` scales of the objective.
    start : FamilyParams or FreeformParams
        Start point; a family member is projected with :func:`fit_freeform`, a
        free-form move with another node count too.
    n_nodes : int
        Interior nodes of the searched moves.
    model : str
        Plant model simulated in the loop.
    max_evaluations : int
        Simulation budget.

    Raises
    ------
    ParameterError
        Bad ``start``, ``n_nodes`` or ``max_evaluations``.
    SolverError
        If no feasible point is found (names the limits violated at the closest point).
    """
    n = _check_n_nodes(n_nodes)
    h = case.displacement_m
    if isinstance(start, FamilyParams):
        first = fit_freeform(FamilyTrajectory(h, start), n)
    elif isinstance(start, FreeformParams):
        traj = FreeformTrajectory(h, start)  # checks the start's end conditions
        first = start if start.n_nodes == n else fit_freeform(traj, n)
    else:
        raise ParameterError(f"start = {start!r}: expected a FamilyParams or FreeformParams")
    o = problem.optimize
    t_lo, t_hi = o.min_duration_s, o.max_duration_s
    t_scale = first.duration_s
    z_first = free_coordinates(h, first)
    n_hat = np.asarray(first.jerk_nodes_m_s3) * t_scale**3 / h
    z_scale = float(np.sqrt(np.mean(n_hat**2)))

    def decode(y: np.ndarray) -> FreeformParams | None:
        T = float(np.clip(y[0] * t_scale, t_lo, t_hi))
        try:
            return freeform_from_free(h, T, y[1:] * z_scale)
        except ParameterError:
            return None

    def evaluate(params: FreeformParams) -> DesignEvaluation:
        return evaluate_trajectory(problem, case,
                                   FreeformTrajectory(h, params, x0=case.start_position_m),
                                   model)

    def box(y: np.ndarray) -> list[float]:
        return [y[0] * t_scale - t_lo, t_hi - y[0] * t_scale]

    y0 = np.concatenate([[1.0], z_first / z_scale])
    return cobyla_search(problem, spec, refs, decode, evaluate, box, y0, max_evaluations,
                         "free-form move")
