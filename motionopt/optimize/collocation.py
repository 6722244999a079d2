"""Simultaneous collocation of one move: a free-form reference, free T, solved by IPOPT.

Transcription
-------------
The move ``[0, T]`` is cut into ``N`` equal intervals (``[optimize] intervals``) of
``h = T / N``, ``T`` free; the settle window ``[T, T + settle_time_s]`` into ``N_s``
intervals of fixed length, the reference at rest. Radau IIA of the problem's degree
collocates on every interval:

- the NLP model's seven plant states (:mod:`motionopt.optimize.nlp_model`);
- the reference ``x_ref, v_ref, a_ref`` as states driven by the **reference jerk, one
  free value per interval** (the decision that shapes the move; the end conditions
  ``x_ref(T) = x0 + h``, ``v_ref(T) = a_ref(T) = 0`` are bounds on states);
- the damage surrogate's high-pass filter of the counted torque (two states) and two
  quadrature states, the jerk energy and the surrogate's oscillation damage (their
  integrands at the collocation points: the Radau quadrature).

The counted torque ``T_k`` is a variable at every point, equal to the model's by a
constraint, so that the surrogate's terms depend on it alone. Two epigraph variables
``M >= T_k``, ``m <= T_k`` (every point) give the surrogate's large excursion
(:func:`motionopt.optimize.surrogate.excursion_damage`).

Every variable is scaled by a physical range of the problem (the plant states by the
integrator's error scales, :func:`motionopt.plant.tolerance.state_scales`; the
reference by the displacement, the payload speed at the motor speed limit, the
acceleration the torque limit gives and the nominal jerk; torques by the gearbox
torque limit; T, JE and D by the constant-acceleration law's values), so that IPOPT
sees O(1) numbers. A limit the problem does not set is left out (an infinite bound).

Constraints at every collocation point: the current, the voltage and torque demand, the
motor speed, the gearbox torque and the wire tension; the drive's limits on the
reference where the problem sets them; over the whole settle window (and at t = T) the
end-of-move position, payload speed and oscillation energy. The epsilon bounds on T,
JE and D and every limit's back-off are bounds of the NLP and the weights are its
parameters, so a front or a sweep solves the same NLP again without rebuilding it.
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import functools
import math
import os
import signal
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from motionopt.errors import ParameterError, SimulationError
from motionopt.optimize.derivatives import PointSeparableNlp, derivative_functions
from motionopt.optimize.evaluate import reference_limits, surrogate_for
from motionopt.optimize.freeform import FreeformParams, FreeformTrajectory, project_to_end
from motionopt.optimize.nlp_model import STATE_NAMES, NlpModel, build_nlp_model
from motionopt.optimize.radau import differentiation_matrix, radau_scheme
from motionopt.optimize.spec import ObjectiveSpec
from motionopt.optimize.surrogate import (
    excursion_damage,
    highpass_matrices,
    highpass_states,
    oscillation_density,
)
from motionopt.optimize.window import MoveCase, MoveWindow, oscillation_energy
from motionopt.profiles.trajectory import CASADI

__all__ = ["MoveNLP", "NlpSolution", "LIMIT_GROUPS", "SOLVED_STATUSES", "IPOPT_OPTIONS",
           "WARM_OPTIONS"]

#: IPOPT statuses that count as converged.
SOLVED_STATUSES: frozenset[str] = frozenset({"Solve_Succeeded", "Solved_To_Acceptable_Level"})

#: IPOPT options of a cold start.
IPOPT_OPTIONS: dict[str, Any] = {
    "print_level": 0,
    "sb": "yes",
    # A cold time optimum of the case study takes 40-190 iterations; an infeasible
    # request is not worth more (each iteration of IPOPT's restoration phase costs up to
    # ~0.2 s): a start that has not converged by then is a failed start.
    "max_iter": 300,
    "max_wall_time": 120.0,
    "tol": 1e-6,
    "acceptable_tol": 1e-4,
    "acceptable_iter": 10,
    "mu_strategy": "adaptive",
    "linear_solver": "mumps",
    # MUMPS's own row/column scaling (automatic by default) doubled the cost of an
    # iteration and cost iterations too (measured: 21 -> 14 on min JE, 237 -> 55 on min
    # T, cold): the NLP is scaled by physical ranges already.
    "mumps_scaling": 0,
    # MUMPS's work space: 100 % above its estimate instead of IPOPT's 1000 % (allocated
    # and cleared at every factorisation; measured: 15-20 % less time in IPOPT and MUMPS
    # an iteration on the case study). IPOPT enlarges it if a factorisation runs out.
    "mumps_mem_percent": 100,
    "hessian_approximation": "exact",
    "print_timing_statistics": "no",
}

#: Options added for a primal-dual warm start from a neighbouring solution: start near
#: the central path instead of re-centring (mu_init), do not push the start off bounds.
#: (The adaptive barrier update took half the iterations of the monotone one on a warm
#: sweep of min JE over T: 5-11 against 10-15 a point.)
WARM_OPTIONS: dict[str, Any] = {
    "max_iter": 150,
    "warm_start_init_point": "yes",
    "mu_init": 1e-5,
    "warm_start_bound_push": 1e-6,
    "warm_start_slack_bound_push": 1e-6,
    "warm_start_mult_bound_push": 1e-6,
}

#: Environment variables by which a user sets OpenBLAS's thread count himself.
BLAS_THREAD_VARIABLES: tuple[str, ...] = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS",
                                          "OMP_NUM_THREADS")


#: Names under which CasADi's IPOPT plugin loads its OpenBLAS (the soname MUMPS links on
#: Linux, the install name on macOS). A wheel ships the library as copies under several
#: names, so it is looked up among the libraries already loaded, not by file.
CASADI_OPENBLAS_NAMES: tuple[str, ...] = ("libcasadi-tp-openblas.so.0",
                                          "libcasadi-tp-openblas.0.dylib")


@functools.cache
def single_threaded_blas() -> int | None:
    """Run the OpenBLAS bundled with CasADi, which IPOPT's MUMPS factorises with, on one
    thread; once per process, after an IPOPT solver is built (which loads it), and not
    where the user has set its thread count (:data:`BLAS_THREAD_VARIABLES`).

    MUMPS's fronts here are small (at most ~145 wide on the case study): a second BLAS
    thread only synchronises. Measured on the case study's 15-point front (2 cores,
    alternating runs, the same IPOPT iterations): alone, the same wall time (15-18 s)
    and 15 % less CPU time (it equals the wall time; OpenBLAS's default two threads took
    19-22 s of CPU); two fronts at once in two processes on the two cores, 21-23 s for
    the pair instead of 25-27 s. The simulator's LU (cvodes, a few tens of states) runs
    on one thread either way.

    Returns
    -------
    int or None
        The thread count the loaded OpenBLAS reports afterwards; None where it was left
        alone (set by the user, not loaded, or a platform without ``RTLD_NOLOAD``).
    """
    no_load = getattr(os, "RTLD_NOLOAD", None)
    if no_load is None or any(name in os.environ for name in BLAS_THREAD_VARIABLES):
        return None
    for name in CASADI_OPENBLAS_NAMES:
        try:
            lib = ctypes.CDLL(name, mode=no_load | os.RTLD_GLOBAL)
            lib.openblas_set_num_threads(1)
            return int(lib.openblas_get_num_threads())
        except (OSError, AttributeError):  # not loaded under that name, or another BLAS
            continue
    return None


#: The named limits of the NLP, in the names of the verification's violations.
LIMIT_GROUPS: tuple[str, ...] = (
    "current_A", "voltage_limit_ratio", "torque_limit_ratio", "motor_speed_rad_s",
    "torque_gearbox_input_Nm", "wire_tension_N", "final_position_m", "residual_velocity_m_s",
    "residual_vibration_energy_J",
)

#: Weight of the damage surrogate every objective carries: without it the epigraph
#: torques are free above max T_k (below min T_k) and the barrier pushes them away. It
#: is 1e-4 of the normalised damage against O(1) objectives.
_EPIGRAPH_WEIGHT = 1e-4

#: Weight of the reference's normalised jerk energy in every objective (see ``_build``).
REGULARISATION = 1e-4

#: Output sample step of the simulation that gives a cold start its states [s].
_GUESS_STEP_S = 1e-3

_N_PLANT = len(STATE_NAMES)
#: Rows of the collocated state: plant, reference (x, v, a), filter (2), quadratures (2).
_REF, _FILT, _QUAD = _N_PLANT, _N_PLANT + 3, _N_PLANT + 5
_NZ = _N_PLANT + 7


@dataclass(frozen=True)
class NlpSolution:
    """One solve of the move's NLP.

    Attributes
    ----------
    success : bool
        IPOPT converged (:data:`SOLVED_STATUSES`).
    status : str
        IPOPT's return status.
    params : FreeformParams
        The reference (its jerks projected onto the end conditions).
    move_duration_s : float
    jerk_energy_normalized, damage_surrogate : float
        The NLP's values of the objectives (its model, its quadrature) [-].
    objective : float
        The scalarised objective [-].
    binding : tuple of str
        Limits active (within 0.1 %) or, on failure, most violated, worst first.
    iterations : int
    solve_time_s : float
    t : ndarray
        Start and collocation times [s].
    states : ndarray, shape (7, n)
        The NLP model's states at ``t``.
    primal_dual : dict
        ``x``, ``lam_x``, ``lam_g`` for a warm start.
    nlp_id : int
        ``id`` of the :class:`MoveNLP` solved: a warm start needs the same NLP
        (another one, e.g. on another mesh, starts cold from :attr:`params`).
    limit_values : dict
        Limit group -> the NLP's own value of it, in the verification's terms and as a
        fraction of the limit, larger = worse (:meth:`MoveNLP.limit_values`): what the
        back-off compares with the full model's value of the same limit.
    """

    success: bool
    status: str
    params: FreeformParams
    move_duration_s: float
    jerk_energy_normalized: float
    damage_surrogate: float
    objective: float
    binding: tuple[str, ...]
    iterations: int
    solve_time_s: float
    t: np.ndarray = field(repr=False)
    states: np.ndarray = field(repr=False)
    primal_dual: dict[str, np.ndarray] = field(repr=False)
    limit_values: dict[str, float] = field(default_factory=dict, repr=False)
    nlp_id: int = field(default=0, repr=False)


#: The limit groups that are a magnitude (|value| <= limit), the others an upper bound
#: (the wire tension a lower one).
_MAGNITUDE_GROUPS = ("torque_limit_ratio", "motor_speed_rad_s", "torque_gearbox_input_Nm",
                     "final_position_m", "residual_velocity_m_s")
#: The end-of-move groups: the verification measures them at t = T only.
_END_GROUPS = ("final_position_m", "residual_velocity_m_s", "residual_vibration_energy_J")


class MoveNLP:
    """The collocation NLP of one move: built once, solved for many objectives.

    Parameters
    ----------
    problem : Problem
        With an ``[optimize]`` section.
    case : MoveCase
    references : tuple of float
        ``(T_ref [s], JE_ref [-], D_ref [-])``: the objective's normalisation
        (:func:`motionopt.optimize.api.reference_scales`).

    Raises
    ------
    ParameterError
        Unsupported settings (the jerk of the motor signal).
    """

    def __init__(self, problem: Any, case: MoveCase,
                 references: tuple[float, float, float]) -> None:
        if problem.metrics.jerk_signal != "payload":
            raise ParameterError(
                f"metrics.jerk_signal = {problem.metrics.jerk_signal!r}: the optimiser "
                "supports the payload response only")
        refs = tuple(float(r) for r in references)
        if len(refs) != 3 or not all(math.isfinite(r) and r > 0.0 for r in refs):
            raise ParameterError(f"references = {references!r}: expected three numbers > 0")
        t_build = time.perf_counter()
        self.problem, self.case, self.refs = problem, case, refs
        self.model: NlpModel = build_nlp_model(problem)
        o = problem.optimize
        self.opt = o
        self.scheme = radau_scheme(o.collocation_degree)
        self.n_move = int(o.intervals)
        # Collocation intervals of each reference piece (the first and last
        # end_refinement_pieces split in end_refinement_split), the reference piece of
        # each interval and its fraction of T. One jerk a piece whatever the split.
        sub = np.ones(self.n_move, dtype=int)
        self._end_pieces = k = min(o.end_refinement_pieces, self.n_move // 2)
        if k:
            sub[:k] = sub[-k:] = o.end_refinement_split
        self.piece_of = np.repeat(np.arange(self.n_move), sub)
        self.frac = 1.0 / (self.n_move * sub[self.piece_of])
        self.n_coll = int(sub.sum())
        # A uniform mesh keeps the expressions (and so the iterates, to the last bit) of
        # the mesh without refinement.
        self._uniform = self.n_coll == self.n_move
        # The settle window on intervals as long as the move's at the reference duration.
        self.n_settle = max(2, math.ceil(self.n_move * case.settle_time_s
                                         / case.reference_duration_s))
        self.n_int = self.n_coll + self.n_settle
        self.n_pts = self.n_int * self.scheme.degree
        self.st = surrogate_for(problem, case)
        self.x_rest = self.model.rest_state(case.start_position_m)
        self._scaling()
        self._build()
        self._solvers: dict[bool, ca.Function] = {}
        self._stop: _StopOnInterrupt | None = None
        self._guess_fn: ca.Function | None = None
        self.build_time_s = time.perf_counter() - t_build

    # ------------------------------------------------------------------ scaling

    def _scaling(self) -> None:
        """Centre and scale of every collocated state, from the problem's own ranges.

        Plant states: the integrator's error scales (rated speed, static elongation,
        rated flux, ...), the position by the move's displacement; the reference by the
        displacement, the payload speed at the motor speed limit and the acceleration
        the torque limit gives the whole inertia; the filter by the gearbox torque
        limit (and its rate at the filter corner); the quadratures by the objectives'
        reference values. Each state is centred on the rest state it starts from.
        """
        from motionopt.plant.drivetrain import total_inertia_at_motor
        from motionopt.plant.tolerance import state_scales

        p, o, case = self.problem.plant, self.opt, self.case
        g = self.model.plant_model.gains
        h = abs(case.displacement_m)
        v_s = o.max_motor_speed_rad_s * p.load_per_motor_rad
        a_s = g.torque_limit_Nm / total_inertia_at_motor(p) * p.load_per_motor_rad
        tq = o.max_gearbox_torque_Nm
        w_hp = 2.0 * math.pi * self.st.highpass_hz
        plant_scale = state_scales(self.model.plant_model)
        plant_scale[STATE_NAMES.index("x")] = h
        self.j_scale = float(self.problem.metrics.nominal_jerk_m_s3)
        self.t_scale = self.refs[0]
        self.tq_scale = tq
        self.scale = np.concatenate([plant_scale, [h, v_s, a_s], [tq, tq * w_hp],
                                     [self.refs[1], self.refs[2]]])
        self.torque0 = float(self._counted_torque(self.x_rest))
        # The filter starts at rest on the start torque; the quadratures at 0.
        self.center = np.concatenate([self.x_rest, [case.start_position_m, 0.0, 0.0],
                                      [self.torque0, 0.0], [0.0, 0.0]])
        self.z0 = np.zeros(_NZ)

    def _counted_torque(self, x: np.ndarray) -> float:
        pm = self.model.plant_model
        y = np.asarray(pm.outputs(x, [self.case.start_position_m, 0.0, 0.0], 0.0)).ravel()
        return float(y[pm.output_names.index(self._torque_output())])

    def _torque_output(self) -> str:
        return ("torque_em_Nm" if self.problem.fatigue.torque_signal == "motor"
                else "torque_gearbox_input_Nm")

    # ------------------------------------------------------------------ grid

    def brakes(self) -> np.ndarray:
        """Brake command of every interval (1 once the brake closes in the window)."""
        lag = self.case.engage_lag_s
        hs = self.case.settle_time_s / self.n_settle
        settle = [1.0 if i * hs >= lag - 1e-12 else 0.0 for i in range(self.n_settle)]
        return np.array([0.0] * self.n_coll + settle)

    def point_times(self, duration_s: float) -> np.ndarray:
        """Times [s] of the collocation points for a move of ``duration_s``."""
        tau = self.scheme.tau[1:]
        hs = self.case.settle_time_s / self.n_settle
        if self._uniform:
            h0 = duration_s / self.n_move
            move = [(i + tau) * h0 for i in range(self.n_move)]
        else:
            h = duration_s * self.frac
            start = np.concatenate([[0.0], np.cumsum(h)[:-1]])
            move = [start[i] + tau * h[i] for i in range(self.n_coll)]
        settle = [duration_s + (i + tau) * hs for i in range(self.n_settle)]
        return np.concatenate(move + settle)

    # ------------------------------------------------------------------ NLP

    def _point_function(self) -> ca.Function:
        """Per point: scaled state derivative (the oscillation-damage row left 0, see
        :meth:`_oscillation_function`), path rows, end rows, counted torque (scaled)."""
        m = self.model
        pm = m.plant_model
        z = ca.SX.sym("z", _NZ)
        jerk = ca.SX.sym("jerk")
        brake = ca.SX.sym("brake")
        phys = ca.DM(self.center) + ca.DM(self.scale) * z
        x, ref, filt = phys[:_N_PLANT], phys[_REF:_FILT], phys[_FILT:_QUAD]
        xdot = pm.ode(x, ref, brake)
        y = pm.outputs(x, ref, brake)
        out = {name: y[i] for i, name in enumerate(pm.output_names)}
        torque = out[self._torque_output()]
        f_hp, g_hp = highpass_matrices(self.st.highpass_hz)
        fdot = ca.DM(f_hp) @ filt + ca.DM(g_hp) * torque
        je_norm = self.problem.metrics.nominal_jerk_m_s3 ** 2 * self.case.reference_duration_s
        jerk_payload = m.payload_jerk(x, ref, brake)
        deriv = ca.vertcat(xdot, ref[1], ref[2], jerk, fdot, jerk_payload**2 / je_norm,
                           0.0) / ca.DM(self.scale)
        o, drive = self.opt, self.problem.plant.drive
        path = ca.vertcat(out["current_A"] / drive.current_limit_A, out["voltage_limit_ratio"],
                          out["torque_limit_ratio"],
                          out["motor_speed_rad_s"] / o.max_motor_speed_rad_s,
                          out["torque_gearbox_input_Nm"] / o.max_gearbox_torque_Nm,
                          out["wire_tension_N"] / max(o.min_wire_tension_N, 1.0))
        e_osc = oscillation_energy(self.problem.plant, x[2], x[1], x[3])
        end = ca.vertcat((x[2] - self.case.target_position_m) / o.final_position_tolerance_m,
                         x[3] / o.residual_velocity_m_s, e_osc / o.residual_vibration_energy_J)
        outs = [ca.cse(e) for e in (deriv, path, end, (torque - self.torque0) / self.tq_scale)]
        return ca.Function("point", [z, jerk, brake], outs)

    def _oscillation_widths(self) -> dict[str, float]:
        """Widths of the smooth |y| and |y'| of the oscillation damage in the NLP.

        The plain surrogate's 0.5 N m (and 0.5 N m/s) make ``|y'|`` a kink wherever the
        torque turns: IPOPT then wanders at a dual infeasibility of ~0.3 (measured: 500
        iterations on the damage objective). The rainflow counting ignores reversals
        below its hysteresis gate, so that is the width of ``|y|`` (at least the plain
        surrogate's), and the gate's rate at the filter corner, ``2 pi f_c`` times it,
        that of ``|y'|``; what they add to the damage of a move at rest is ~1e-6 of
        rated-cycle equivalents.
        """
        from motionopt.optimize.surrogate import SMOOTH_ABS_EPS_NM

        f = self.problem.fatigue
        gate = max(f.hysteresis_fraction_of_rated * self.problem.plant.rated_torque_Nm,
                   SMOOTH_ABS_EPS_NM)
        return {"eps_Nm": gate, "eps_rate_Nm_s": 2.0 * math.pi * self.st.highpass_hz * gate}

    def _oscillation_function(self) -> ca.Function:
        """Per point: the surrogate's oscillation-damage rate (scaled), from the counted
        torque, the filter states and the torque's rate (scaled)."""
        tq, rate = ca.SX.sym("torque"), ca.SX.sym("rate")
        zf = ca.SX.sym("zf", 2)
        torque = self.torque0 + self.tq_scale * tq
        filt = ca.DM(self.center[_FILT:_QUAD]) + ca.DM(self.scale[_FILT:_QUAD]) * zf
        f_hp, g_hp = highpass_matrices(self.st.highpass_hz)
        fdot = ca.DM(f_hp) @ filt + ca.DM(g_hp) * torque
        dens = oscillation_density(torque, torque - filt[0], self.tq_scale * rate - fdot[0],
                                   self.st, CASADI, **self._oscillation_widths())
        return ca.Function("oscillation", [tq, zf, rate], [dens / self.scale[_QUAD + 1]])

    def _build(self) -> None:
        n_move, n_coll, n_pts, deg = self.n_move, self.n_coll, self.n_pts, self.scheme.degree
        # SX throughout (MX with a map of the point function evaluated 2x slower:
        # measured 0.2 against 0.09 s an iteration). IPOPT's derivatives are not this
        # graph's (~3e6 instructions a Hessian call) but assembled from the point
        # function's, compiled (:mod:`motionopt.optimize.derivatives`).
        sym = ca.SX.sym
        # One duration variable per interval (each T / T_ref), equal by constraints: T
        # then enters each interval's equations through its own variable, and the KKT
        # matrix has no dense column (a single T couples every collocation equation).
        tT = sym("T", n_coll)
        jerk = sym("jerk", n_move)
        Z = sym("Z", _NZ, n_pts)
        peak, trough = sym("peak"), sym("trough")
        w = sym("w", 4)
        n_tj = n_coll + n_move
        self._layout = {"T": (0, n_coll), "jerk": (n_coll, n_tj),
                        "Z": (n_tj, n_tj + _NZ * n_pts)}
        k_peak = n_tj + _NZ * n_pts
        self._layout["peak"], self._layout["trough"] = (k_peak, k_peak + 1), \
            (k_peak + 1, k_peak + 2)
        # The counted torque at every point, a variable equal to the model's by a
        # constraint: the damage surrogate's terms (the oscillation density of the torque
        # and its rate on each interval, the epigraph, the excursion) then see one
        # variable a point instead of every state the torque depends on, and the
        # Lagrangian's Hessian keeps the point function's sparsity.
        tq = sym("tq", 1, n_pts)
        self._layout["torque"] = (k_peak + 2, k_peak + 2 + n_pts)
        xvec = ca.vertcat(tT, jerk, ca.vec(Z), peak, trough, tq.T)
        T = self.t_scale * tT[0]

        spread = np.kron(np.eye(n_coll), np.ones((deg, 1)))  # each interval on its points
        piece = np.eye(n_move)[self.piece_of]  # each interval's reference piece
        jerk_pts = ca.vertcat(_sparse_dm(spread @ piece) @ jerk,
                              ca.DM.zeros(self.n_settle * deg)) * self.j_scale
        brake_pts = np.repeat(self.brakes(), deg)
        hs = self.case.settle_time_s / self.n_settle
        # Each interval's duration (scaled T times its fraction of the move).
        t_int = tT if self._uniform else tT * ca.DM(self.frac * n_move)
        h_row = ca.horzcat((_sparse_dm(spread) @ t_int).T * (self.t_scale / n_move),
                           ca.DM.ones(1, self.n_settle * deg) * hs)
        # The points' outputs as symbols of an outer expression (the derivatives are
        # assembled from the point function's, :mod:`motionopt.optimize.derivatives`);
        # the NLP proper substitutes the point function's outputs.
        point = self._point_function()
        sizes = [point.size1_out(i) for i in range(point.n_out())]
        O = sym("O", sum(sizes), n_pts)
        deriv, path, end, torque_model = ca.vertsplit(O, np.cumsum([0, *sizes]).tolist())
        torque = tq
        dm = _sparse_dm(differentiation_matrix(self.scheme, self.n_int))
        # The torque's rate from its collocation polynomial on each interval (the start
        # of an interval is the end of the previous one), for the oscillation damage.
        rate = (ca.horzcat(0.0, torque) @ dm) / h_row
        osc = self._oscillation_function().map(n_pts)(torque, Z[_FILT:_QUAD, :], rate)
        deriv = ca.vertcat(deriv[:_QUAD + 1, :], osc)

        rows: list[Any] = []
        self._blocks: dict[str, tuple[int, int]] = {}

        def add(name: str, expr: Any) -> None:
            e = ca.vec(expr)
            start = sum(r.shape[0] for r in rows)
            rows.append(e)
            self._blocks[name] = (start, start + e.shape[0])

        z_all = ca.horzcat(ca.DM(self.z0), Z)
        add("collocation", z_all @ dm - deriv * ca.repmat(h_row, _NZ, 1))
        add("equal_steps", tT[1:] - tT[:-1])
        add("torque_lift", tq - torque_model)
        for k, name in enumerate(LIMIT_GROUPS[:6]):
            add(name, path[k, :])
        # End of the move: t = T (the move's last point) and the whole settle window.
        last = n_coll * deg - 1
        for k, name in enumerate(LIMIT_GROUPS[6:]):
            add(name, end[k, last:])
        add("epigraph", ca.horzcat(peak - torque, torque - trough, peak, -trough))
        torque_end = self.torque0 + self.tq_scale * torque[-1]
        damage = (excursion_damage(self.torque0, self.torque0 + self.tq_scale * peak,
                                   self.torque0 + self.tq_scale * trough, torque_end, self.st,
                                   CASADI)
                  + self.scale[_QUAD + 1] * Z[_QUAD + 1, -1])
        je = self.scale[_QUAD] * Z[_QUAD, -1]
        add("max_damage", damage / self.refs[2])
        # The reference's own jerk energy, normalised like JE: a tiny weight w[3] picks the
        # smoothest of nearly equal references (a time optimum is otherwise free to
        # chatter where the plant filters it out).
        je_norm = self.problem.metrics.nominal_jerk_m_s3 ** 2 * self.case.reference_duration_s
        jerk_int = jerk if self._uniform else _sparse_dm(piece) @ jerk
        jerk_ref_energy = (ca.dot((jerk_int * self.j_scale) ** 2, t_int)
                           * (self.t_scale / n_move) / je_norm)
        objective = (w[0] * tT[0] + w[1] * je / self.refs[1]
                     + (w[2] + _EPIGRAPH_WEIGHT) * damage / self.refs[2]
                     + w[3] * jerk_ref_energy)
        g = ca.vertcat(*rows)
        c_pts = ca.DM(brake_pts).T
        v1, c1 = sym("v", _NZ + 1), sym("c")
        self._separable = PointSeparableNlp(
            x=xvec, p=w, o=O, f=objective, g=g, v=ca.vertcat(Z, jerk_pts.T), c=c_pts,
            point=ca.Function("point_v", [v1, c1], [ca.vertcat(*point(v1[:_NZ], v1[_NZ], c1))]))
        o_pts = ca.vertcat(*point.map(n_pts)(Z, jerk_pts.T, c_pts))
        f_x, g_x, *values = ca.substitute([objective, g, T, je, damage, path, end, torque],
                                          [O], [o_pts])
        self._nlp = {"x": xvec, "p": w, "f": f_x, "g": g_x}
        self._values = ca.Function("values", [xvec], values)
        self._n_x, self._n_g = xvec.shape[0], g.shape[0]
        self._derivatives: dict[str, ca.Function] | None = None

    def prepare(self, warm: bool = False) -> None:
        """Build the IPOPT solver for cold (or warm) starts now, not in the first solve
        (its exact Hessian takes seconds to generate; the timing of a solve then counts
        the solve only)."""
        self._solver(warm)

    def describe(self) -> str:
        """Which model and grid the NLP uses, in one line."""
        s = self.model.smoothing
        return (f"collocation of the NLP model ({_N_PLANT} states: rigid shaft, ideal current "
                f"loop, position and speed loop, flux loop, elastic wire; friction widths "
                f"{s.speed_rad_s:.3g} "
                f"rad/s, {s.velocity_m_s:.3g} m/s) with a free-form reference on "
                f"{self.n_move} + {self.n_settle} intervals{self._refinement_text()}, "
                f"Radau {self.scheme.degree}")

    def _refinement_text(self) -> str:
        if self._uniform:
            return ""
        return (f" (the first and last {self._end_pieces} split in "
                f"{self.opt.end_refinement_split})")

    def _solver(self, warm: bool) -> ca.Function:
        if warm not in self._solvers:
            opts = dict(IPOPT_OPTIONS) | (WARM_OPTIONS if warm else {})
            if self._stop is None:  # one callback, kept alive as long as the solvers
                self._stop = _StopOnInterrupt(self._n_x, self._n_g, 4)
            # Both solvers (cold and warm IPOPT options) take the derivatives assembled
            # from the point function's (CasADi's own exact Hessian of the SX graph took
            # ~8 s to generate and ~26 ms a call on the case study).
            if self._derivatives is None:
                self._derivatives = derivative_functions(self._separable, name="move")
            self._solvers[warm] = ca.nlpsol(
                "move_warm" if warm else "move", "ipopt", self._nlp,
                {"print_time": False, "show_eval_warnings": False,
                 "iteration_callback": self._stop, "ipopt": opts} | self._derivatives)
            single_threaded_blas()
        return self._solvers[warm]

    # ------------------------------------------------------------------ bounds

    def bounds(self, spec: ObjectiveSpec, backoff: dict[str, float] | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(lbx, ubx, lbg, ubg)`` for ``spec`` with each named limit (and epsilon bound)
        tightened by its ``backoff`` fraction."""
        b = dict(backoff or {})
        o, case = self.opt, self.case
        lbx, ubx = np.full(self._n_x, -np.inf), np.full(self._n_x, np.inf)
        t_max = o.max_duration_s
        if spec.max_time_s is not None:
            t_max = min(t_max, spec.max_time_s * (1.0 - b.get("max_time_s", 0.0)))
        ts = slice(*self._layout["T"])
        lbx[ts], ubx[ts] = o.min_duration_s / self.t_scale, t_max / self.t_scale
        zs = slice(*self._layout["Z"])
        zlo, zhi = np.full((_NZ, self.n_pts), -np.inf), np.full((_NZ, self.n_pts), np.inf)
        jlim = np.inf
        for name, k, limit in reference_limits(self.problem):
            # A hair inside: the jerks' projection onto the end conditions moves them by
            # rounding. The speed peaks between collocation points (where the
            # acceleration crosses zero): that excess is what its back-off absorbs.
            lim = limit * (1.0 - 1e-6 - b.get(name, 0.0))
            if k == 2:
                jlim = lim / self.j_scale
            else:
                zlo[_REF + k + 1, :], zhi[_REF + k + 1, :] = (-lim / self.scale[_REF + k + 1],
                                                              lim / self.scale[_REF + k + 1])
        js = slice(*self._layout["jerk"])
        lbx[js], ubx[js] = -jlim, jlim
        last = self.n_coll * self.scheme.degree - 1
        target = (case.target_position_m - case.start_position_m) / self.scale[_REF]
        for row, value in ((_REF, target), (_REF + 1, 0.0), (_REF + 2, 0.0)):
            zlo[row, last] = zhi[row, last] = value
        if spec.max_jerk_energy is not None:
            zhi[_QUAD, -1] = (spec.max_jerk_energy * (1.0 - b.get("max_jerk_energy", 0.0))
                              / self.scale[_QUAD])
        lbx[zs], ubx[zs] = zlo.ravel(order="F"), zhi.ravel(order="F")
        # The epigraph torques inside the gearbox torque limit (the counted torque's
        # path limit) and below the ultimate torque, where Goodman's mean correction
        # (and so the surrogate) is defined.
        cap = 0.95 * self.problem.fatigue.ultimate_torque_Nm
        if self._torque_output() == "torque_gearbox_input_Nm":
            cap = min(cap, o.max_gearbox_torque_Nm)
        for key in ("peak", "trough"):
            k = self._layout[key][0]
            lbx[k] = (-cap - self.torque0) / self.tq_scale
            ubx[k] = (cap - self.torque0) / self.tq_scale

        lbg, ubg = np.zeros(self._n_g), np.zeros(self._n_g)

        def put(name: str, lo: float, hi: float) -> None:
            a, e = self._blocks[name]
            lbg[a:e], ubg[a:e] = lo, hi

        for name in ("current_A", "voltage_limit_ratio"):
            put(name, -np.inf, 1.0 - b.get(name, 0.0))
        for name in ("torque_limit_ratio", "motor_speed_rad_s", "torque_gearbox_input_Nm",
                     "final_position_m", "residual_velocity_m_s"):
            c = 1.0 - b.get(name, 0.0)
            put(name, -c, c)
        put("residual_vibration_energy_J", -np.inf, 1.0 - b.get("residual_vibration_energy_J",
                                                                0.0))
        put("wire_tension_N", o.min_wire_tension_N / max(o.min_wire_tension_N, 1.0)
            + b.get("wire_tension_N", 0.0), np.inf)
        put("epigraph", 0.0, np.inf)
        d_max = np.inf
        if spec.max_damage is not None:
            d_max = spec.max_damage * (1.0 - b.get("max_damage", 0.0)) / self.refs[2]
        put("max_damage", -np.inf, d_max)
        return lbx, ubx, lbg, ubg

    # ------------------------------------------------------------------ guess

    def initial_point(self, params: FreeformParams) -> np.ndarray:
        """The flat decision vector of a cold start: the reference ``params`` and the NLP
        model simulated along it (the project's simulator,
        :func:`motionopt.plant.simulate.integrate_model`), so that the start is
        consistent with the collocation equations to the grid's accuracy.

        Raises
        ------
        SimulationError
            If the simulation fails.
        """
        from scipy.integrate import cumulative_trapezoid

        from motionopt.plant.schedule import brake_release_windows, move_windows_of
        from motionopt.plant.simulate import integrate_model

        case, pm = self.case, self.model.plant_model
        T = params.duration_s
        move = FreeformTrajectory(case.displacement_m, params, x0=case.start_position_m)
        window = MoveWindow(move, dataclasses.replace(case, lead_s=0.0))
        releases = brake_release_windows(move_windows_of(window), self.problem.plant.brake)
        run = integrate_model(pm, window, self.x_rest, releases, _GUESS_STEP_S)
        if not run.success:
            raise SimulationError(f"initial guess: the NLP model's simulation failed "
                                  f"({run.status})")
        t = np.concatenate([[0.0], run.t[run.keep]])
        xs = np.hstack([self.x_rest[:, None], run.x[:, run.keep]])
        kin = move.sample(t)
        refs = np.vstack([kin.position, kin.velocity, kin.acceleration])
        brake = np.asarray(run.brake[run.keep])
        brake = np.concatenate([[brake[0]], brake])
        n = t.size
        torque, jerk_payload = (np.asarray(v).ravel() for v in self._guess_outputs().map(n)(
            xs, refs, brake.reshape(1, -1)))
        rate = np.gradient(torque, t)
        filt = highpass_states(t, torque, self.st.highpass_hz)
        f_hp, g_hp = highpass_matrices(self.st.highpass_hz)
        fdot = filt @ f_hp.T + np.outer(torque, g_hp)
        je_norm = self.problem.metrics.nominal_jerk_m_s3 ** 2 * case.reference_duration_s
        dens = oscillation_density(torque, torque - filt[:, 0], rate - fdot[:, 0], self.st,
                                   **self._oscillation_widths())
        quad = np.vstack([cumulative_trapezoid(jerk_payload ** 2 / je_norm, t, initial=0.0),
                          cumulative_trapezoid(dens, t, initial=0.0)])
        phys = np.vstack([xs, refs, filt.T, quad])
        tp = self.point_times(T)
        at = np.vstack([np.interp(tp, t, row) for row in phys])
        # The reference at the points exactly (its end conditions are bounds).
        kin_p = move.sample(tp)
        at[_REF:_FILT] = [kin_p.position, kin_p.velocity, kin_p.acceleration]
        z = (at - self.center[:, None]) / self.scale[:, None]
        tq_pts = (np.interp(tp, t, torque) - self.torque0) / self.tq_scale
        return np.concatenate([np.full(self.n_coll, T / self.t_scale),
                               np.asarray(params.jerk_m_s3) / self.j_scale, z.ravel(order="F"),
                               [max(tq_pts.max(), 0.0) + 1e-3], [min(tq_pts.min(), 0.0) - 1e-3],
                               tq_pts])

    def _guess_outputs(self) -> ca.Function:
        """``(x, ref, brake) -> (counted torque [N m], payload jerk [m/s^3])`` of the NLP
        model at one point, compiled (:func:`motionopt.plant.compiled.compiled`): a start
        evaluates it at every step of its simulation, ~6000 for a 6 s move (interpreted
        maps of all the model's outputs took 0.04 s of a 0.11 s start)."""
        if self._guess_fn is None:
            from motionopt.plant.compiled import compiled

            pm = self.model.plant_model
            x, ref, brake = ca.SX.sym("x", pm.nx), ca.SX.sym("ref", 3), ca.SX.sym("brake")
            y = pm.outputs(x, ref, brake)
            torque = y[pm.output_names.index(self._torque_output())]
            self._guess_fn = compiled(ca.Function(
                "guess_outputs", [x, ref, brake],
                [torque, self.model.payload_jerk(x, ref, brake)]))
        return self._guess_fn

    # ------------------------------------------------------------------ solve

    def owns(self, solution: NlpSolution) -> bool:
        """Whether ``solution`` is a solve of this NLP (a warm start from it is valid)."""
        return (solution.nlp_id == id(self)
                and np.asarray(solution.primal_dual["x"]).size == self._n_x)

    def solve(self, spec: ObjectiveSpec, start: FreeformParams | NlpSolution, *,
              backoff: dict[str, float] | None = None) -> NlpSolution:
        """Solve for ``spec`` from ``start``: a reference (a cold start from its
        simulation) or a previous solution (a primal-dual warm start).

        Returns
        -------
        NlpSolution
            ``success=False`` with IPOPT's status when it did not converge.
        """
        # The start (a simulation of the NLP model) inside the handler too: a Ctrl-C
        # that lands in one of its CasADi calls would be swallowed there.
        with _interruptible():
            lbx, ubx, lbg, ubg = self.bounds(spec, backoff)
            args: dict[str, Any] = {"p": [*spec.weights, REGULARISATION],
                                    "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
            warm = isinstance(start, NlpSolution)
            if warm:
                pd = start.primal_dual
                x0 = pd["x"]
                t_max = ubx[0] * self.t_scale
                if start.move_duration_s > t_max * (1.0 + 1e-9):
                    # A tighter time bound: the previous move stretched onto it and
                    # simulated (the same shape, consistent states), its multipliers kept.
                    # Clipping T alone left the collocation equations 2 % off and cost
                    # IPOPT ~10 more iterations on a warm min-damage point (29 vs 19).
                    jerk = (np.asarray(start.params.jerk_m_s3)
                            * (start.move_duration_s / t_max) ** 3)
                    x0 = self.initial_point(project_to_end(self.case.displacement_m, t_max,
                                                           jerk))
                args |= {"x0": np.clip(x0, lbx, ubx), "lam_x0": pd["lam_x"],
                         "lam_g0": pd["lam_g"]}
            else:
                args["x0"] = np.clip(self.initial_point(start), lbx, ubx)
            solver = self._solver(warm)
            t0 = time.perf_counter()
            res = solver(**args)
        wall = time.perf_counter() - t0
        stats = solver.stats()
        status = str(stats.get("return_status", "unknown"))
        x = np.asarray(res["x"]).ravel()
        return self._solution(x, res, status in SOLVED_STATUSES, status,
                              int(stats.get("iter_count", -1)), wall, lbg, ubg, ubx)

    def collocate(self, params: FreeformParams) -> NlpSolution:
        """The NLP model collocated along a fixed reference (a simulation by collocation).

        T and the jerks are pinned to ``params``, every limit is lifted: only the
        collocation equations (and the counted torque's definition) remain, so the
        states are the transcription's solution of the model's ODE along that reference
        (the tests compare it with the project's simulator on the same model).
        """
        from motionopt.optimize.spec import ObjectiveSpec

        spec = ObjectiveSpec("weighted", (0.0, 0.0, 0.0))
        lbx, ubx, lbg, ubg = self.bounds(spec)
        x0 = self.initial_point(params)
        for key in ("T", "jerk"):
            sl = slice(*self._layout[key])
            lbx[sl] = ubx[sl] = x0[sl]
        for name, (a, e) in self._blocks.items():
            if name not in ("collocation", "equal_steps", "torque_lift"):
                lbg[a:e], ubg[a:e] = -np.inf, np.inf
        # The epigraph torques keep their bounds; the reference end conditions hold.
        solver = self._solver(False)
        t0 = time.perf_counter()
        with _interruptible():
            res = solver(x0=np.clip(x0, lbx, ubx), p=[0.0, 0.0, 0.0, 0.0], lbx=lbx, ubx=ubx,
                         lbg=lbg, ubg=ubg)
        stats = solver.stats()
        status = str(stats.get("return_status", "unknown"))
        return self._solution(np.asarray(res["x"]).ravel(), res, status in SOLVED_STATUSES,
                              status, int(stats.get("iter_count", -1)),
                              time.perf_counter() - t0, lbg, ubg, ubx)

    def _solution(self, x: np.ndarray, res: dict, ok: bool, status: str, iters: int,
                  wall: float, lbg: np.ndarray, ubg: np.ndarray, ubx: np.ndarray) -> NlpSolution:
        T, je, damage, _, _, _ = (np.asarray(v, dtype=float) for v in self._values(x))
        # IPOPT relaxes bounds by a relative 1e-8 (bound_relax_factor): a move at its time
        # bound may end past it by that much, which the verification would count as an
        # unmet bound (and back off by a whole margin).
        T = float(min(T.ravel()[0], ubx[0] * self.t_scale))
        jerk = x[slice(*self._layout["jerk"])] * self.j_scale
        try:
            params = project_to_end(self.case.displacement_m, T, jerk)
        except ParameterError as exc:  # NaN from a failed solve
            ok, status = False, f"{status} ({exc})"
            params = FreeformParams(max(T, 1e-3) if math.isfinite(T) else 1.0,
                                    (0.0,) * self.n_move)
        g = np.asarray(res["g"]).ravel()
        z = x[slice(*self._layout["Z"])].reshape((_NZ, self.n_pts), order="F")
        states = (self.center[:_N_PLANT, None] + self.scale[:_N_PLANT, None]
                  * np.hstack([self.z0[:_N_PLANT, None], z[:_N_PLANT]]))
        return NlpSolution(
            success=ok, status=status, params=params, move_duration_s=T,
            jerk_energy_normalized=float(je.ravel()[0]),
            damage_surrogate=float(damage.ravel()[0]),
            objective=float(np.asarray(res["f"]).ravel()[0]),
            binding=self._binding(g, lbg, ubg, x, ubx),
            iterations=iters, solve_time_s=wall,
            t=np.concatenate([[0.0], self.point_times(T)]), states=states,
            primal_dual={"x": x, "lam_x": np.asarray(res["lam_x"]).ravel(),
                         "lam_g": np.asarray(res["lam_g"]).ravel()},
            limit_values=self.limit_values(g), nlp_id=id(self))

    def limit_values(self, g: np.ndarray) -> dict[str, float]:
        """The NLP's value of each limit group at the constraint values ``g``, as the
        verification measures it (:func:`motionopt.optimize.evaluate.limit_values`): a
        fraction of the limit, larger = worse; the path limits' worst point, the
        end-of-move ones at t = T; the wire tension's minimum, negated."""
        out: dict[str, float] = {}
        for name in LIMIT_GROUPS:
            a, e = self._blocks[name]
            v = g[a:a + 1] if name in _END_GROUPS else g[a:e]
            if name == "wire_tension_N":
                out[name] = -float(np.min(v))
            elif name in _MAGNITUDE_GROUPS:
                out[name] = float(np.max(np.abs(v)))
            else:
                out[name] = float(np.max(v))
        return out

    def _binding(self, g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray, x: np.ndarray,
                 ubx: np.ndarray) -> tuple[str, ...]:
        """Named limits within 0.1 % of a bound (active) or beyond it, worst first."""
        out: list[tuple[float, str]] = []
        for name in (*LIMIT_GROUPS, "max_damage"):
            a, e = self._blocks[name]
            worst = -np.inf
            for bound, sign in ((ubg[a:e], 1.0), (lbg[a:e], -1.0)):
                fin = np.isfinite(bound)
                if np.any(fin):
                    gap = sign * (g[a:e][fin] - bound[fin]) / np.maximum(np.abs(bound[fin]),
                                                                          1e-9)
                    worst = max(worst, float(np.max(gap)))
            if worst > -1e-3:
                out.append((worst, name))
        if math.isfinite(ubx[0]) and x[0] >= ubx[0] * (1.0 - 1e-3):
            out.append((0.0, "max_time_s"))
        # The drive's limits on the reference are bounds of the variables.
        z = x[slice(*self._layout["Z"])].reshape((_NZ, self.n_pts), order="F")
        zhi = ubx[slice(*self._layout["Z"])].reshape((_NZ, self.n_pts), order="F")
        jerk, jhi = (v[slice(*self._layout["jerk"])] for v in (x, ubx))
        for name, k, _ in reference_limits(self.problem):
            value, bound = (jerk, jhi) if k == 2 else (z[_REF + k + 1], zhi[_REF + k + 1])
            free = bound > 0.0  # the end conditions pin v and a to 0 at t = T
            gap = float(np.max(np.abs(value[free]) / bound[free] - 1.0))
            if gap > -1e-3:
                out.append((gap, name))
        out.sort(reverse=True)
        return tuple(name for _, name in out)


class _Interrupt:
    """Whether SIGINT arrived during a solve (set by :func:`_interruptible`)."""

    pending = False


@contextlib.contextmanager
def _interruptible() -> Any:
    """Let Ctrl-C stop IPOPT and reach the caller as KeyboardInterrupt.

    CasADi catches the KeyboardInterrupt raised inside a function evaluation, prints a
    warning and lets IPOPT go on (measured: the solve then returns
    ``Solve_Succeeded``). So during a solve SIGINT only sets a flag; the iteration
    callback (:class:`_StopOnInterrupt`) stops IPOPT at the next iteration and the
    interrupt is raised here, never reported as a solver verdict.
    """
    main = threading.current_thread() is threading.main_thread()
    previous = signal.getsignal(signal.SIGINT) if main else None
    _Interrupt.pending = False

    def note(signum: int, frame: Any) -> None:
        _Interrupt.pending = True

    if main and previous not in (signal.SIG_IGN, None):
        signal.signal(signal.SIGINT, note)
    try:
        yield
    finally:
        if main and previous not in (signal.SIG_IGN, None):
            signal.signal(signal.SIGINT, previous)
    if _Interrupt.pending:
        _Interrupt.pending = False
        raise KeyboardInterrupt


class _StopOnInterrupt(ca.Callback):
    """IPOPT iteration callback: returns 1 (stop) once SIGINT has arrived."""

    def __init__(self, nx: int, ng: int, npar: int) -> None:
        ca.Callback.__init__(self)
        self._dims = {"x": nx, "lam_x": nx, "g": ng, "lam_g": ng, "lam_p": npar, "f": 1}
        self.construct("stop_on_interrupt", {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "stop"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        n = self._dims.get(ca.nlpsol_out(i), 0)
        return ca.Sparsity.dense(n, 1) if n else ca.Sparsity(0, 0)

    def eval(self, arg: Any) -> list[int]:
        return [1 if _Interrupt.pending else 0]


def _sparse_dm(dense: np.ndarray) -> ca.DM:
    """A numpy matrix as a CasADi DM storing only its nonzeros (keeps the SX product
    with the differentiation matrix linear in the number of points)."""
    cols, rows = np.nonzero(dense.T)  # column-major: the order CasADi stores nonzeros
    return ca.DM(ca.Sparsity.triplet(dense.shape[0], dense.shape[1], rows.tolist(),
                                     cols.tolist()), dense[rows, cols])
