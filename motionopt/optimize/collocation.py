"""Direct collocation of one move over the closed-loop plant, free final time.

Transcription
-------------
The decision variables are the family parameters ``q = (T, r, f, s, c)`` (see
:mod:`motionopt.optimize.family`), the plant states at every collocation point, the two
states of the surrogate's high-pass filter, and the epigraph torques ``M >= T_k``,
``m <= T_k`` of the damage surrogate. The grid is *aligned with the pieces of the
reference*: the move is cut into its segments (rise, hold, fall, cruise, and the
mirrored fall, hold, rise of the deceleration half), then the settling time; each
segment gets a fixed number of Radau IIA intervals whose lengths scale with the
segment's duration (an expression of ``q``). So each interval sees one smooth
closed-form reference (no ``if_else``), and the final time is free. The plant ODE is
collocated at every point, the reference entering as ``(x_ref, v_ref, a_ref)``.

Objectives and constraints
--------------------------
- jerk energy ``int j^2 dt / (j_n^2 T_ref)`` of the payload, ``j`` the derivative of
  the collocation polynomial of the payload acceleration on each interval (a smooth
  differentiator of the model's response, like the exact metric's);
- damage surrogate (:mod:`motionopt.optimize.surrogate`);
- move duration ``T``;
- path constraints at every point: current of every motor, inverter voltage demand,
  speed-controller torque demand, motor speed, gearbox torque, wire tension margin, and
  the drive's limits on the reference's v, a and j where the problem sets them (the
  reference's jerk in closed form, :func:`reference_jerk_at`);
- end of the move (t = T): position, payload speed and wire-payload oscillation energy.

Solving it
----------
The NLP builds in well under a second (SX, sparse differentiation matrices, running
sums instead of dense rows, one reference formula per segment); its exact sparse
Jacobians take about 1 s (reduced model) and 3 s (full model) more. Two ways to solve
it:

- simultaneous (:meth:`MoveCollocation.solve`, IPOPT on states and design together):
  a fixed-design solve (a simulation by collocation, :meth:`solve_fixed`) converges in
  a few Newton steps, but with the family parameters free IPOPT does not converge on
  the case study (the barrier parameter runs away within a few iterations, from any
  start tried, even a consistent one);
- reduced space (:class:`motionopt.optimize.reduced_space.ReducedSpaceSolver`, what
  ``motionopt optimize --method collocation`` runs): Newton on the collocation
  equations at each design, SLSQP on the design with implicit-function gradients.
  It converges on the reduced model in seconds. On the full model the collocation
  equations are so nonlinear in the design (the current and flux loops, the drive's
  limits) that Newton needs a fine continuation and fails far from the optimum, so the
  full-model search is started at the reduced model's optimum
  (:func:`motionopt.optimize.api.optimize_move` does this and says so in its status);
  from there it converges in about ten seconds.

Scaling: states are centred and scaled by the initial guess's ranges (currents ~100 A,
torques ~1000 N m, fluxes ~1 Wb, positions ~10 m all become O(1)), objectives by
reference values.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from motionopt.errors import ParameterError, SimulationError, SolverError
from motionopt.optimize.evaluate import reference_limits, surrogate_for
from motionopt.optimize.family import (
    FamilyParams,
    FamilyTrajectory,
    amplitude,
    shape_at,
    shape_totals,
)
from motionopt.optimize.radau import (
    differentiation_matrix,
    quadrature_weights,
    radau_scheme,
)
from motionopt.optimize.spec import ObjectiveSpec
from motionopt.optimize.surrogate import (
    excursion_damage,
    highpass_matrices,
    highpass_states,
    oscillation_density,
)
from motionopt.optimize.window import MoveCase, MoveWindow, oscillation_energy
from motionopt.profiles.trajectory import CASADI, NUMPY, Backend

__all__ = [
    "SEGMENTS",
    "EQUATION_BLOCKS",
    "PARAMETER_BOUNDS",
    "Segment",
    "CollocationSolution",
    "MoveCollocation",
    "reference_at",
    "reference_jerk_at",
    "raise_unless_solved",
    "segment_durations",
]

#: Bounds of the family parameters searched (r and f > 0: no infinite jerk).
PARAMETER_BOUNDS: dict[str, tuple[float, float]] = {
    "rise_fraction": (0.01, 0.5),
    "fall_fraction": (0.01, 0.5),
    "shape": (0.0, 1.0),
    "cruise_fraction": (0.0, 0.6),
}

#: The equality blocks: they define the collocated trajectory of a design.
EQUATION_BLOCKS = frozenset({"collocation", "highpass", "running_sums"})

#: Weight of the damage surrogate that every objective carries (see ``_build``).
_EPIGRAPH_WEIGHT = 1e-4

_IPOPT_OPTIONS = {
    "print_level": 0,
    "sb": "yes",
    "max_iter": 400,
    "max_wall_time": 120.0,
    "tol": 1e-7,
    "acceptable_tol": 1e-5,
    "acceptable_iter": 5,
    "mu_strategy": "adaptive",
    "linear_solver": "mumps",
    "mumps_mem_percent": 5000,
    "hessian_approximation": "exact",
    # QAMD ordering: AMD (the default pick) is ~10x slower on the dense parameter rows.
    "mumps_pivot_order": 6,
    "print_timing_statistics": "no",
}


@dataclass(frozen=True)
class Segment:
    """One segment of the grid.

    Attributes
    ----------
    name : str
    piece : str or None
        The family piece whose formula holds ("rise", "hold", "fall"), None for the
        cruise and the settling.
    mirror : bool
        In the deceleration half (the point reflection of ``piece``).
    brake : float
        Brake command during the segment (1 engaged, 0 released).
    """

    name: str
    piece: str | None
    mirror: bool
    brake: float


#: The move's segments in time order (the settling segments are added per case).
SEGMENTS: tuple[Segment, ...] = (
    Segment("rise", "rise", False, 0.0),
    Segment("hold", "hold", False, 0.0),
    Segment("fall", "fall", False, 0.0),
    Segment("cruise", None, False, 0.0),
    Segment("fall_m", "fall", True, 0.0),
    Segment("hold_m", "hold", True, 0.0),
    Segment("rise_m", "rise", True, 0.0),
)


@dataclass(frozen=True)
class CollocationSolution:
    """One solved (or failed) collocation.

    Attributes
    ----------
    success : bool
        The solver converged: IPOPT with ``Solve_Succeeded`` or
        ``Solved_To_Acceptable_Level`` (simultaneous), SLSQP with every constraint met
        (reduced space, :mod:`motionopt.optimize.reduced_space`).
    status : str
        The solver's return status.
    params : FamilyParams
        The optimum's family parameters.
    t : ndarray
        Times of the start and of every collocation point [s].
    states : ndarray, shape (nx, n)
        Plant states at ``t``.
    filter_states : ndarray, shape (2, n)
        High-pass filter states at ``t``.
    torque_Nm : ndarray
        Counted torque at ``t`` [N m].
    jerk_m_s3 : ndarray
        Payload jerk at the collocation points (``t[1:]``) [m/s^3].
    cycle_time_s : float
        Move duration T [s].
    jerk_energy_normalized : float
        Collocated normalised jerk energy [-].
    damage_surrogate : float
        Collocated damage surrogate [-].
    objective : float
        Scalarised objective value [-].
    binding : tuple of str
        Constraint groups active (or, on failure, most violated) at the returned point.
    iterations : int
    solve_time_s : float
        Wall time of the solve [s].
    variables : dict
        Raw decision values, for warm starts.
    """

    success: bool
    status: str
    params: FamilyParams
    t: np.ndarray
    states: np.ndarray
    filter_states: np.ndarray
    torque_Nm: np.ndarray
    jerk_m_s3: np.ndarray
    cycle_time_s: float
    jerk_energy_normalized: float
    damage_surrogate: float
    objective: float
    binding: tuple[str, ...]
    iterations: int
    solve_time_s: float
    variables: dict[str, np.ndarray] = field(repr=False)


def segment_durations(q: Any, settle: list[float], xp: Backend = NUMPY) -> list[Any]:
    """Durations [s] of :data:`SEGMENTS` and then of the settling segments."""
    T, r, f, _, c = (q[i] for i in range(5))
    tm = (1.0 - c) * T
    half = [r * tm, (0.5 - r - f) * tm, f * tm]
    return [*half, c * T, half[2], half[1], half[0], *settle]


def reference_at(
    seg: Segment, u: Any, q: Any, h: float, x0: float, xp: Backend = NUMPY
) -> tuple[Any, Any, Any]:
    """Reference ``(x, v, a)`` at local time ``u in [0, 1]`` of segment ``seg``.

    After the move (settling segments) the reference rests at ``x0 + h``.
    """
    T, r, f, s, c = (q[i] for i in range(5))
    tm = (1.0 - c) * T
    amp = amplitude(h, T, r, f, s, c, xp)
    if seg.name == "cruise":
        v_tot, p_tot = shape_totals(r, f, s, xp)
        vc = amp * tm * v_tot
        return x0 + amp * tm**2 * p_tot + vc * u * c * T, vc + 0.0 * u, 0.0 * u
    if seg.piece is None:
        return x0 + h + 0.0 * u, 0.0 * u, 0.0 * u
    if not seg.mirror:
        g, _, g1, g2 = shape_at(seg.piece, u, r, f, s, xp)
        return x0 + amp * tm**2 * g2, amp * tm * g1, amp * g
    g, _, g1, g2 = shape_at(seg.piece, 1.0 - u, r, f, s, xp)
    return x0 + h - amp * tm**2 * g2, amp * tm * g1, -amp * g


def reference_jerk_at(seg: Segment, u: Any, q: Any, h: float, xp: Backend = NUMPY) -> Any:
    """Reference jerk [m/s^3] at local time ``u in [0, 1]`` of segment ``seg``.

    ``a = A g(sigma)`` with ``d sigma / dt = 1 / T_m`` on the rising half; the mirrored
    half runs ``sigma`` backwards and negates ``g``, so both give ``A g'(sigma) / T_m``.
    """
    if seg.name == "cruise" or seg.piece is None:
        return 0.0 * u
    T, r, f, s, c = (q[i] for i in range(5))
    tm = (1.0 - c) * T
    amp = amplitude(h, T, r, f, s, c, xp)
    _, dg, _, _ = shape_at(seg.piece, 1.0 - u if seg.mirror else u, r, f, s, xp)
    return amp * dg / tm


def _settle_segments(case: MoveCase) -> tuple[list[Segment], list[float]]:
    lag = min(case.engage_lag_s, case.settle_time_s)
    segs, durs = [], []
    if lag > 0.0:
        segs.append(Segment("settle", None, False, 0.0))
        durs.append(lag)
    if case.settle_time_s > lag:
        segs.append(Segment("braked", None, False, 1.0))
        durs.append(case.settle_time_s - lag)
    return segs, durs


class MoveCollocation:
    """The collocation NLP of one move, built once, solved for many objectives.

    Parameters
    ----------
    problem : Problem
        With an ``[optimize]`` section.
    case : MoveCase
    model : str
        ``"full"`` or ``"reduced"`` plant.
    guess : FamilyParams
        The design the grid is sized for and the first initial guess is simulated from.

    Raises
    ------
    ParameterError
        Unsupported settings (e.g. jerk of the motor signal).
    SimulationError
        If the initial guess cannot be simulated.
    """

    def __init__(self, problem: Any, case: MoveCase, model: str, guess: FamilyParams) -> None:
        from motionopt.plant.model import build_model

        if problem.optimize is None:
            raise ParameterError(f"{problem.source}: no [optimize] section")
        if problem.metrics.jerk_signal != "payload":
            raise ParameterError(
                f"metrics.jerk_signal = {problem.metrics.jerk_signal!r}: the optimiser "
                "supports the payload response only"
            )
        self.problem = problem
        self.case = case
        self.model_kind = model
        self.model = build_model(problem.plant, model)
        self.opt = problem.optimize
        self.st = surrogate_for(problem, case)
        self.scheme = radau_scheme(self.opt.collocation_degree)
        settle_segs, self.settle_durations = _settle_segments(case)
        self.segments = (*SEGMENTS, *settle_segs)
        self.counts = self._interval_counts(guess)
        self.n_intervals = int(sum(self.counts))
        self.n_points = self.n_intervals * self.scheme.degree
        self._guess_sim = self._simulate_guess(guess)
        self.x_init = self._guess_sim["x0"]
        self._build()

    # ------------------------------------------------------------------ grid

    def _interval_counts(self, guess: FamilyParams) -> list[int]:
        """Intervals per segment: the target interval length on the guess, with margin
        for the durations to grow during the optimisation."""
        dt = self.opt.collocation_interval_s
        durs = segment_durations(guess.as_array(), self.settle_durations)
        counts = []
        for seg, d in zip(self.segments, durs, strict=True):
            low = 1 if seg.name == "cruise" else 2
            counts.append(max(low, int(math.ceil(1.25 * float(d) / dt))))
        return counts

    def point_layout(self) -> list[tuple[int, int, int]]:
        """``(segment, interval in segment, point in interval)`` of every point."""
        out = []
        for k, n in enumerate(self.counts):
            for i in range(n):
                for j in range(self.scheme.degree):
                    out.append((k, i, j))
        return out

    def point_times(self, q: Any, xp: Backend = NUMPY) -> tuple[list[Any], list[Any]]:
        """Times of the collocation points and the interval length at each [s]."""
        durs = segment_durations(q, self.settle_durations, xp)
        tau = self.scheme.tau
        starts, acc = [], 0.0
        for d in durs:
            starts.append(acc)
            acc = acc + d
        times, steps = [], []
        for k, i, j in self.point_layout():
            h = durs[k] / self.counts[k]
            times.append(starts[k] + (i + tau[j + 1]) * h)
            steps.append(h)
        return times, steps

    def move_end_index(self) -> int:
        """Index (among the points) of the last point of the move (t = T)."""
        return int(sum(self.counts[: len(SEGMENTS)])) * self.scheme.degree - 1

    def reference_blocks(self, q: Any, xp: Backend = NUMPY) -> list[tuple[Any, Any, Any]]:
        """Reference ``(x, v, a)`` of each segment, as vectors over its points.

        One formula per segment, vectorised over its points: the segment's amplitude
        and piece starts enter the expression graph once, not once per point.
        """
        h, x0 = self.case.displacement_m, self.case.start_position_m
        return [reference_at(seg, u, q, h, x0, xp)
                for seg, u in zip(self.segments, self._local_times(xp), strict=True)]

    def reference_jerk(self, q: Any, xp: Backend = NUMPY) -> list[Any]:
        """Reference jerk [m/s^3] of each segment, as a vector over its points."""
        h = self.case.displacement_m
        return [reference_jerk_at(seg, u, q, h, xp)
                for seg, u in zip(self.segments, self._local_times(xp), strict=True)]

    def _local_times(self, xp: Backend) -> list[Any]:
        """Local times ``u in (0, 1]`` of each segment's points."""
        tau, deg = self.scheme.tau, self.scheme.degree
        out = []
        for n in self.counts:
            u = np.array([(i + tau[j + 1]) / n for i in range(n) for j in range(deg)])
            out.append(ca.DM(u) if xp.name == "casadi" else u)
        return out

    def references(self, q: Any, xp: Backend = NUMPY) -> list[tuple[Any, Any, Any]]:
        """Reference ``(x, v, a)`` at every point."""
        out = []
        for x, v, a in self.reference_blocks(q, xp):
            out.extend((x[m], v[m], a[m]) for m in range(x.shape[0]))
        return out

    # ------------------------------------------------------------------ guess

    def _simulate_guess(self, params: FamilyParams) -> dict[str, Any]:
        from motionopt.plant.simulate import simulate

        traj = MoveWindow(FamilyTrajectory(self.case.displacement_m, params,
                                           x0=self.case.start_position_m), self.case)
        res = simulate(self.problem, traj, model=self.model_kind)
        if not res.success:
            raise SimulationError(f"initial guess could not be simulated: {res.status}")
        k0 = int(np.argmin(np.abs(res.t)))
        xs = np.vstack([res.signals[f"state_{n}"] for n in self.model.state_names])
        return {"params": params, "t": res.t, "xs": xs, "x0": xs[:, k0].copy(),
                "torque": res.signals[self._torque_name()]}

    def _torque_name(self) -> str:
        from motionopt.plant.simulate import fatigue_torque_output

        return fatigue_torque_output(self.problem)

    def guess_from_simulation(self, params: FamilyParams) -> dict[str, np.ndarray]:
        """Initial values of every decision variable from a simulation of ``params``."""
        sim = self._guess_sim if params == self._guess_sim["params"] else None
        if sim is None:
            sim = self._simulate_guess(params)
        times, _ = self.point_times(params.as_array())
        tp = np.asarray(times, dtype=float)
        xs = np.vstack([np.interp(tp, sim["t"], row) for row in sim["xs"]])
        w = sim["t"] >= -1e-12
        tq = sim["torque"][w]
        zf = highpass_states(sim["t"][w], tq, self.st.highpass_hz)
        filt = np.vstack([np.interp(tp, sim["t"][w], zf[:, i]) for i in range(2)])
        tq_pts = np.interp(tp, sim["t"][w], tq)
        return self._pack(params, xs, filt, float(np.max(tq_pts)), float(np.min(tq_pts)))

    # ------------------------------------------------------------------ scaling

    def _scales(self) -> tuple[np.ndarray, np.ndarray]:
        xs = self._guess_sim["xs"]
        lo, hi = xs.min(axis=1), xs.max(axis=1)
        center = 0.5 * (lo + hi)
        half = 0.5 * (hi - lo)
        floor = np.maximum(1e-3 * np.max(np.abs(xs), axis=1), 1e-6)
        return center, np.maximum(half, floor)

    def _pack(self, params: FamilyParams, xs: np.ndarray, filt: np.ndarray,
              peak: float, trough: float) -> dict[str, np.ndarray]:
        q = params.as_array()
        return {
            "q": np.array([q[0] / self._t_nom, *q[1:]]),
            "z": (xs - self._center[:, None]) / self._scale[:, None],
            "zf": (filt - self._fcenter[:, None]) / self._fscale[:, None],
            "peak": np.array([(peak - self._tq_center) / self._tq_scale]),
            "trough": np.array([(trough - self._tq_center) / self._tq_scale]),
        }

    # ------------------------------------------------------------------ NLP

    def _point_function(self) -> ca.Function:
        """Per point: scaled ODE residual rate, the constrained outputs, torque, accel."""
        m = self.model
        x = ca.SX.sym("x", m.nx)
        ref = ca.SX.sym("ref", 3)
        br = ca.SX.sym("brake", 1)
        xdot = m.ode(x, ref, br)
        y = m.outputs(x, ref, br)
        names = self.constrained_outputs()
        cons = ca.vertcat(*[y[m.output_index(n)] for n in names])
        tq = y[m.output_index(self._torque_name())]
        acc = y[m.output_index("acceleration_m_s2")]
        return ca.Function("point", [x, ref, br], [xdot, cons, tq, acc])

    def constrained_outputs(self) -> tuple[str, ...]:
        """Output names with path limits (see :meth:`output_limits`)."""
        count = self.problem.plant.motor_count
        currents = tuple(f"current_{k}_A" for k in range(1, count + 1))
        return (
            *currents,
            "voltage_limit_ratio",
            "torque_limit_ratio",
            "motor_speed_rad_s",
            "torque_gearbox_input_Nm",
            "wire_tension_N",
        )

    def output_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper path limits of :meth:`constrained_outputs`."""
        p, o = self.problem.plant, self.opt
        count = p.motor_count
        big = np.inf
        lo = [-big] * count + [-big, -1.0, -o.max_motor_speed_rad_s,
                               -o.max_gearbox_torque_Nm, o.min_wire_tension_N]
        hi = [p.drive.current_limit_A] * count + [1.0, 1.0, o.max_motor_speed_rad_s,
                                                  o.max_gearbox_torque_Nm, big]
        return np.asarray(lo), np.asarray(hi)

    def _build(self) -> None:
        nx, npts = self.model.nx, self.n_points
        guess = self._guess_sim
        self._t_nom = float(guess["params"].duration_s)
        self._center, self._scale = self._scales()
        tq = guess["torque"]
        self._tq_center = float(0.5 * (tq.max() + tq.min()))
        self._tq_scale = float(max(0.5 * (tq.max() - tq.min()), 1.0))
        w_hp = 2.0 * np.pi * self.st.highpass_hz
        self._fcenter = np.array([self._tq_center, 0.0])
        self._fscale = np.array([self._tq_scale, self._tq_scale * w_hp])

        qv = ca.SX.sym("q", 5)
        z = ca.SX.sym("z", nx, npts)
        zf = ca.SX.sym("zf", 2, npts)
        peak_z = ca.SX.sym("peak")
        trough_z = ca.SX.sym("trough")
        p_w, p_eps, p_ref = ca.SX.sym("w", 3), ca.SX.sym("eps", 3), ca.SX.sym("ref", 3)
        # Running sums of the jerk-energy and oscillation-damage integrals: a chain of
        # sparse rows instead of one dense row (a dense row makes the Jacobian's
        # colouring, and so the NLP's construction, cost O(n^2)).
        cum_j = ca.SX.sym("cum_j", npts)
        cum_o = ca.SX.sym("cum_o", npts)
        self._layout = [("q", (5,)), ("z", (nx, npts)), ("zf", (2, npts)), ("peak", (1,)),
                        ("trough", (1,)), ("cum_j", (npts,)), ("cum_o", (npts,))]
        xvec = ca.vertcat(qv, ca.vec(z), ca.vec(zf), peak_z, trough_z, cum_j, cum_o)
        pvec = ca.vertcat(p_w, p_eps, p_ref)
        g: list[Any] = []
        lbg: list[np.ndarray] = []
        ubg: list[np.ndarray] = []

        blocks: list[tuple[str, int, int]] = []

        def add(expr: Any, lo: float, hi: float, name: str = "") -> None:
            e = ca.vec(expr)
            start = blocks[-1][2] if blocks else 0
            blocks.append((name, start, start + e.shape[0]))
            g.append(e)
            lbg.append(np.full(e.shape[0], lo))
            ubg.append(np.full(e.shape[0], hi))

        q = ca.vertcat(self._t_nom * qv[0], qv[1], qv[2], qv[3], qv[4])
        scale = ca.DM(self._scale)
        x_all = ca.repmat(ca.DM(self._center), 1, npts) + ca.repmat(scale, 1, npts) * z
        ref_mat = ca.horzcat(*[ca.horzcat(*r).T for r in self.reference_blocks(q, CASADI)])
        times, steps = self.point_times(q, CASADI)
        h_row = ca.horzcat(*steps)
        # A zero-length segment (no cruise, no plateau) has zero-length intervals: its
        # polynomial derivatives are 0/0; a tiny floor keeps them 0 and smooth.
        h_safe = ca.sqrt(h_row**2 + 1e-12)
        brake_row = ca.DM([[self.segments[k].brake for k, _, _ in self.point_layout()]])
        fpt = self._point_function()
        xdot, cons, tq_row, acc_row = fpt.map(npts)(x_all, ref_mat, brake_row)

        dm = _sparse_dm(differentiation_matrix(self.scheme, self.n_intervals))
        z0 = (self.x_init - self._center) / self._scale
        z_all = ca.horzcat(ca.DM(z0), z)
        add(z_all @ dm - xdot / ca.repmat(scale, 1, npts) * ca.repmat(h_row, nx, 1), 0.0, 0.0,
            "collocation")

        # High-pass filter of the torque (the surrogate's oscillation term).
        f_hp, g_hp = highpass_matrices(self.st.highpass_hz)
        fc, fs = ca.DM(self._fcenter), ca.DM(self._fscale)
        filt = ca.repmat(fc, 1, npts) + ca.repmat(fs, 1, npts) * zf
        tq0 = float(fpt(self.x_init, [self.case.start_position_m, 0.0, 0.0], 0.0)[2])
        zf0 = (np.array([tq0, 0.0]) - self._fcenter) / self._fscale
        zf_all = ca.horzcat(ca.DM(zf0), zf)
        fdot = ca.DM(f_hp) @ filt + ca.DM(g_hp) @ tq_row
        add(zf_all @ dm - fdot / ca.repmat(fs, 1, npts) * ca.repmat(h_row, 2, 1), 0.0, 0.0,
            "highpass")

        # Interval-polynomial derivatives: jerk of the payload, rate of the torque.
        jerk_num = ca.horzcat(0.0, acc_row) @ dm
        tq_rate = (ca.horzcat(tq0, tq_row) @ dm) / h_safe
        b_row = ca.DM(quadrature_weights(self.scheme, self.n_intervals)).T
        wq = b_row * h_row
        problem = self.problem
        je_nom = problem.metrics.nominal_jerk_m_s3**2 * self.case.reference_duration_s
        je_terms = ca.vec(b_row * jerk_num**2 * h_row / h_safe**2) / je_nom
        ydot = tq_rate - fdot[0, :]
        osc_terms = ca.vec(wq * oscillation_density(tq_row, tq_row - filt[0, :], ydot, self.st,
                                                    CASADI))
        for cum, terms, sc in ((cum_j, je_terms, 0.1), (cum_o, osc_terms, 1e-3)):
            prev = ca.vertcat(0.0, cum[:-1])
            add((cum - prev - terms) / sc, 0.0, 0.0, "running_sums")
        self._terms = ca.Function("terms", [xvec], [je_terms, osc_terms])
        je, osc = cum_j[-1], cum_o[-1]
        peak = self._tq_center + self._tq_scale * peak_z
        trough = self._tq_center + self._tq_scale * trough_z
        damage = excursion_damage(tq0, peak, trough, tq_row[-1], self.st, CASADI) + osc
        ts = self._tq_scale
        add((peak - tq_row) / ts, 0.0, np.inf, "epigraph")
        add((tq_row - trough) / ts, 0.0, np.inf, "epigraph")
        add(ca.vertcat(peak - tq0, tq0 - trough) / ts, 0.0, np.inf, "epigraph")

        self._groups: dict[str, tuple[Any, float, float | None]] = {}

        def add_limit(expr: Any, lo: float, hi: float, name: str, mag: float) -> None:
            # A named limit: its rows scaled by ``mag``, its unscaled value kept for
            # the binding report.
            add(expr / mag, lo / mag, hi / mag, name)
            self._groups[name] = (expr, lo, hi)

        # Path limits, scaled by their magnitudes.
        lo, hi = self.output_limits()
        for k, name in enumerate(self.constrained_outputs()):
            finite = [abs(v) for v in (lo[k], hi[k]) if np.isfinite(v)]
            add_limit(cons[k, :], lo[k], hi[k], name, float(max([*finite, 1.0])))

        # The drive's limits on the reference's peaks, where the problem sets them.
        ref_rows = (ref_mat[1, :], ref_mat[2, :],
                    ca.horzcat(*[j.T for j in self.reference_jerk(q, CASADI)]))
        for name, k, limit in reference_limits(problem):
            add_limit(ref_rows[k], -limit, limit, name, limit)

        # End of the move.
        ie = self.move_end_index()
        xe = x_all[:, ie]
        ix, iv, iw = (self.model.state_index(n) for n in ("x", "v", "wire_e"))
        o = self.opt
        pos_err = xe[ix] - self.case.target_position_m
        e_osc = oscillation_energy(problem.plant, xe[ix], xe[iw], xe[iv])
        for expr, lim, lower, name in (
            (pos_err, o.final_position_tolerance_m, True, "final_position_m"),
            (xe[iv], o.residual_velocity_m_s, True, "residual_velocity_m_s"),
            (e_osc, o.residual_vibration_energy_J, False, "residual_vibration_energy_J"),
        ):
            add_limit(expr, -lim if lower else -np.inf, lim, name, lim)
        add(qv[1] + qv[2], -np.inf, 0.5, "rise_plus_fall")

        # Epsilon constraints (an absent bound is passed as a large number).
        T = q[0]
        add(ca.vertcat(T / p_ref[0] - p_eps[0], je / p_ref[1] - p_eps[1],
                       damage / p_ref[2] - p_eps[2]), -np.inf, 0.0, "epsilon")
        self._groups["max_time_s"] = (T, -np.inf, None)
        self._groups["max_jerk_energy"] = (je, -np.inf, None)
        self._groups["max_damage"] = (damage, -np.inf, None)

        # The epigraph torques are free above max T_k (below min T_k) unless the damage
        # presses on them; without it the barrier would push them away for ever. A tiny
        # damage weight holds them at the extremes (it does not move the optimum
        # measurably: 1e-4 of the scaled damage against O(1) objectives).
        objective = (p_w[0] * T / p_ref[0] + p_w[1] * je / p_ref[1]
                     + (p_w[2] + _EPIGRAPH_WEIGHT) * damage / p_ref[2])

        # Variable bounds: the family's parameters; states and epigraphs free.
        nv = xvec.shape[0]
        lbx, ubx = np.full(nv, -np.inf), np.full(nv, np.inf)
        lbx[0], ubx[0] = o.min_duration_s / self._t_nom, o.max_duration_s / self._t_nom
        for i, key in enumerate(("rise_fraction", "fall_fraction", "shape",
                                 "cruise_fraction"), start=1):
            lbx[i], ubx[i] = PARAMETER_BOUNDS[key]
        limit = self.opt.max_gearbox_torque_Nm
        for key in ("peak", "trough"):
            k = self.variable_slices()[key].start
            lbx[k] = (-limit - self._tq_center) / self._tq_scale
            ubx[k] = (limit - self._tq_center) / self._tq_scale
        self._lbx, self._ubx = lbx, ubx
        self._lbg, self._ubg = np.concatenate(lbg), np.concatenate(ubg)
        gvec = ca.vertcat(*g)
        self._gblocks = tuple(blocks)
        self._nlp = {"x": xvec, "p": pvec, "f": objective, "g": gvec}
        self._ipopt: Any = None
        self._fg = ca.Function("fg", [xvec, pvec], [objective, gvec])
        exprs = {"q": q, "je": je, "damage": damage, "objective": objective,
                 "tq": tq_row, "jerk": jerk_num / h_safe, "x_all": x_all, "filt": filt,
                 "times": ca.horzcat(*times)}
        for name, (expr, _, _) in self._groups.items():
            exprs[f"group:{name}"] = expr
        self._expr_names = list(exprs)
        self._eval = ca.Function("evaluate", [xvec, pvec], list(exprs.values()))
        self._tq0 = tq0

    def _with_sums(self, init: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """``init`` completed with the running sums consistent with its states."""
        npts = self.n_points
        full = {**init, "cum_j": np.zeros(npts), "cum_o": np.zeros(npts)}
        je_t, osc_t = (np.asarray(v).ravel() for v in self._terms(self._flatten(full)))
        full["cum_j"], full["cum_o"] = np.cumsum(je_t), np.cumsum(osc_t)
        return full

    def _flatten(self, values: dict[str, np.ndarray]) -> np.ndarray:
        parts = []
        for key, _ in self._layout:
            parts.append(np.asarray(values[key], dtype=float).ravel(order="F"))
        return np.concatenate(parts)

    def _unflatten(self, x: np.ndarray) -> dict[str, np.ndarray]:
        out, k = {}, 0
        for key, shape in self._layout:
            n = int(np.prod(shape))
            out[key] = x[k : k + n].reshape(shape, order="F")
            k += n
        return out

    # ------------------------------------------------------------------ solve

    def solve(
        self,
        spec: ObjectiveSpec,
        references: tuple[float, float, float],
        warm: CollocationSolution | dict[str, np.ndarray] | None = None,
    ) -> CollocationSolution:
        """Solve for ``spec``, warm-started from ``warm`` (else the simulated guess).

        Parameters
        ----------
        spec : ObjectiveSpec
        references : tuple of float
            ``(T_ref [s], JE_ref [-], D_ref [-])``: the objective and epsilon scales.
        warm : CollocationSolution or dict, optional

        Returns
        -------
        CollocationSolution
            ``success=False`` with IPOPT's status when it did not converge (the caller
            raises or records it).
        """
        pval = self.parameter_vector(spec, references)
        return self._run(self.initial_point(warm), pval, spec, self._lbx, self._ubx,
                         self._lbg, self._ubg)

    @property
    def ipopt(self) -> ca.Function:
        """The simultaneous (full-space) IPOPT solver, built on first use (its exact
        Hessian costs seconds to generate)."""
        if self._ipopt is None:
            self._ipopt = ca.nlpsol("move", "ipopt", self._nlp,
                                    {"print_time": False, "ipopt": dict(_IPOPT_OPTIONS)})
        return self._ipopt

    @property
    def blocks(self) -> tuple[tuple[str, int, int], ...]:
        """``(name, first row, end row)`` of every constraint block of ``g``."""
        return self._gblocks

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(lbx, ubx, lbg, ubg)`` of the NLP."""
        return self._lbx, self._ubx, self._lbg, self._ubg

    def variable_slices(self) -> dict[str, slice]:
        """Where each variable group sits in the flat decision vector."""
        out, k = {}, 0
        for name, shape in self._layout:
            n = int(np.prod(shape))
            out[name] = slice(k, k + n)
            k += n
        return out

    def objective_and_constraints(self) -> ca.Function:
        """``(x, p) -> (f, g)``: the NLP's objective and constraint vector."""
        return self._fg

    def solution_at(self, x: np.ndarray, pval: np.ndarray, spec: ObjectiveSpec, ok: bool,
                    status: str, iterations: int, wall_s: float) -> CollocationSolution:
        """A :class:`CollocationSolution` of the flat point ``x``."""
        vals = dict(zip(self._expr_names, self._eval(x, pval), strict=True))
        value = {k: np.asarray(v, dtype=float) for k, v in vals.items()}
        return self._solution(value, self._unflatten(x), ok, status, iterations, wall_s, spec)

    def _run(self, x0: np.ndarray, pval: np.ndarray, spec: ObjectiveSpec, lbx: np.ndarray,
             ubx: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> CollocationSolution:
        start = time.perf_counter()
        solver = self.ipopt
        res = solver(x0=np.clip(x0, lbx, ubx), p=pval, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        wall = time.perf_counter() - start
        stats = solver.stats()
        status = str(stats.get("return_status", "unknown"))
        ok = status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
        return self.solution_at(np.asarray(res["x"]).ravel(), pval, spec, ok, status,
                                int(stats.get("iter_count", -1)), wall)

    def parameter_vector(self, spec: ObjectiveSpec,
                         references: tuple[float, float, float]) -> np.ndarray:
        """The NLP's parameters: weights, scaled epsilon bounds, reference scales."""
        refs = np.asarray(references, dtype=float)
        if refs.shape != (3,) or not np.all(np.isfinite(refs) & (refs > 0.0)):
            raise ParameterError(f"references = {references!r}: expected three numbers > 0")
        bounds = np.array(spec.bounds()) / refs
        return np.concatenate([np.asarray(spec.weights, dtype=float),
                               np.where(np.isfinite(bounds), bounds, 1e8), refs])

    def initial_point(self, warm: CollocationSolution | dict[str, np.ndarray] | None
                      ) -> np.ndarray:
        """The flat initial point: ``warm``'s values, else the simulated guess."""
        if warm is None:
            init = self.guess_from_simulation(self._guess_sim["params"])
        elif isinstance(warm, CollocationSolution):
            init = warm.variables
        else:
            init = warm
        if "cum_j" not in init:
            init = self._with_sums(init)
        return np.clip(self._flatten(init), self._lbx, self._ubx)

    def simulated_point(self, q_scaled: np.ndarray) -> np.ndarray:
        """The flat point interpolated from a simulation of the design ``q_scaled`` (the
        NLP's scaled family parameters): a start for Newton far from any solved design.

        Raises
        ------
        ParameterError
            ``q_scaled`` is outside the family.
        SimulationError
            The design cannot be simulated.
        """
        q = np.asarray(q_scaled, dtype=float)
        params = FamilyParams(float(q[0]) * self._t_nom, *(float(v) for v in q[1:5]))
        return self.initial_point(self.guess_from_simulation(params))

    def solve_fixed(self, params: FamilyParams) -> CollocationSolution:
        """Collocate the plant along a fixed design (a simulation by collocation).

        The family parameters are pinned to ``params``; only the states move. Used to
        check the transcription against the cvodes simulation.
        """
        # Only the dynamics: the limits and end conditions are relaxed, so that a design
        # outside them still has its (consistent) collocated trajectory, the natural
        # starting point of a free solve.
        q = params.as_array()
        pinned = np.array([q[0] / self._t_nom, *q[1:]])
        lbx, ubx = self._lbx.copy(), self._ubx.copy()
        lbx[:5] = ubx[:5] = pinned
        lbg, ubg = self._lbg.copy(), self._ubg.copy()
        for name, a, b in self._gblocks:
            if name not in EQUATION_BLOCKS and name != "epigraph":
                lbg[a:b], ubg[a:b] = -np.inf, np.inf
        spec = ObjectiveSpec("weighted", (1e-9, 0.0, 0.0))
        pval = self.parameter_vector(spec, (self._t_nom, 1.0, 1.0))
        x0 = self.initial_point(self.guess_from_simulation(params))
        return self._run(x0, pval, spec, lbx, ubx, lbg, ubg)

    def _solution(self, value: dict[str, np.ndarray], variables: dict[str, np.ndarray],
                  ok: bool, status: str, iters: int, wall: float,
                  spec: ObjectiveSpec) -> CollocationSolution:
        q = value["q"].ravel()
        try:
            params = FamilyParams(*(float(x) for x in q))
        except ParameterError:
            ok, status = False, status + " (parameters outside the family)"
            params = self._guess_sim["params"]
        t = np.concatenate([[0.0], value["times"].ravel()])
        xs = np.hstack([self.x_init[:, None], value["x_all"]])
        filt = np.hstack([np.array([[self._tq0], [0.0]]), value["filt"]])
        tq = np.concatenate([[self._tq0], value["tq"].ravel()])
        return CollocationSolution(
            success=ok,
            status=status,
            params=params,
            t=t,
            states=xs,
            filter_states=filt,
            torque_Nm=tq,
            jerk_m_s3=value["jerk"].ravel(),
            cycle_time_s=float(q[0]),
            jerk_energy_normalized=float(value["je"].ravel()[0]),
            damage_surrogate=float(value["damage"].ravel()[0]),
            objective=float(value["objective"].ravel()[0]),
            binding=self._binding(value, spec),
            iterations=iters,
            solve_time_s=wall,
            variables=variables,
        )

    def _binding(self, value: dict[str, np.ndarray], spec: ObjectiveSpec) -> tuple[str, ...]:
        """Constraint groups within 0.1 % of a limit (active) or beyond it (violated)."""
        eps_bounds = dict(zip(("max_time_s", "max_jerk_energy", "max_damage"),
                              spec.bounds(), strict=True))
        out: list[tuple[float, str]] = []
        for name, (_, lo, hi) in self._groups.items():
            if hi is None:
                hi = eps_bounds[name]
            vals = value[f"group:{name}"].ravel()
            rel = []
            for bound, sign in ((hi, 1.0), (lo, -1.0)):
                if np.isfinite(bound):
                    rel.append(float(np.max(sign * (vals - bound))) / max(abs(bound), 1e-9))
            if rel and max(rel) > -1e-3:
                out.append((max(rel), name))
        out.sort(reverse=True)
        return tuple(name for _, name in out)


def _sparse_dm(dense: np.ndarray) -> ca.DM:
    """A numpy matrix as a CasADi DM with only its nonzeros stored (keeps SX products
    with the differentiation matrix linear in the number of points)."""
    cols, rows = np.nonzero(dense.T)  # column-major: the order CasADi stores nonzeros
    return ca.DM(ca.Sparsity.triplet(dense.shape[0], dense.shape[1], rows.tolist(),
                                     cols.tolist()), dense[rows, cols])


def raise_unless_solved(sol: CollocationSolution, spec: ObjectiveSpec) -> CollocationSolution:
    """Return ``sol`` if it converged, else raise SolverError naming the binding limits."""
    if sol.success:
        return sol
    which = ", ".join(sol.binding) if sol.binding else "no single constraint"
    infeasible = "infeasible" in sol.status.lower() or "Restoration" in sol.status
    raise SolverError(
        f"{spec.describe()}: {'infeasible' if infeasible else 'not solved'} "
        f"(solver status: {sol.status}); violated or binding: {which}"
    )

