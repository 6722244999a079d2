"""Simulate the closed-loop plant along a reference with CasADi's cvodes.

The reference enters the ODE as CasADi expressions of time (``trajectory.symbolic``),
so the whole duty cycle is one compiled integration (no Python loop over time steps).
One cvodes run covers the whole trajectory: the right-hand side is continuous in time
(the brake's engagement and the drive's torque enable ramp, :mod:`.schedule`; the
acceleration feedforward passes a filter), so nothing restarts the solver; CasADi stops,
without a restart, at every breakpoint of the reference and of the brake sequence (a
piecewise-constant input changes there and CasADi never steps across an input change),
where the right-hand side's derivative is not continuous. The same input carries the
sequence's linear pieces. Outputs are evaluated on the uniform grid of
``problem.metrics.sample_time_s``; the states are passed to and from CasADi through
zero-copy buffers.

Frame: the space vectors are integrated in a frame turning with the first motor's
observed flux, the frame angle as one more state (the model is rotation-equivariant,
so this is exact; the states returned are the model's rotor coordinates). In rotor
coordinates a loaded drive's vectors turn at the slip frequency (~4 rad/s) even at
rest, and with stiff modes up to 7e4 1/s whose eigenvectors turn with them (Kreiss's
problem) cvodes needed ~160 steps/s at rest; in the flux frame a loaded dwell takes a
few steps. What remains is the ringing of the coupling's torsional mode after each step
of the reference acceleration and the friction's stick and slip as a move comes to
rest: physics, resolved on purpose. (The constant-acceleration law with the inertia
feedforward: each of a move's three steps of a_ref steps the feedforward torque, and
the gearbox torque rings at 35 Hz with up to 15 % of rated torque, down to 0.3 % only
~0.5 s later; its cycle takes 1.7 x the steps of the jerk-limited laws, most of the
surplus within 0.5 s of those steps. cvodes is not restarted there: at such a step
four attempts with shorter and shorter steps fail, and it goes on at order 1 with a
step 1000 x shorter (4.3 ms to 4.3 us), ~20 wasted evaluations; a restart at every
breakpoint of the reference cost 1-2 % more evaluations.)

Speed: the plant's ``ode_drive`` and its Jacobian are compiled once per parameter set
(C, cached on disk by :mod:`motionopt.plant.compiled`) and called from a small MX graph
that adds the interpreted reference, so a new trajectory compiles nothing and builds
its one integrator in milliseconds; the absolute tolerance is set per state from
physical scales (:mod:`motionopt.plant.tolerance`), which also saves steps. The
integrator writes into one preallocated array, and the rotation back to rotor
coordinates is fused with the outputs into one compiled, mapped Function evaluated once
over the run. Nothing is cached per trajectory. Figures: ``results/benchmarks/plant.json``.
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from motionopt.errors import ParameterError, PlantStartError, SimulationError
from motionopt.interrupts import raise_if_interrupted
from motionopt.plant.compiled import compiled, compiled_many
from motionopt.plant.model import MODEL_KINDS, PlantModel, build_model
from motionopt.plant.schedule import (
    BrakeSequence,
    brake_release_windows,
    brake_sequence,
    move_windows_of,
    stop_times,
)
from motionopt.plant.tolerance import DEFAULT_ATOL_FRACTION, absolute_tolerances
from motionopt.plant.vectors import ABS_EPSILON
from motionopt.problem import Problem

__all__ = [
    "FATIGUE_TORQUE_OUTPUTS",
    "fatigue_torque_output",
    "INTEGRATION_FRAMES",
    "space_vector_pairs",
    "SimulationResult",
    "simulate",
    "integrate_model",
    "Integration",
    "evaluate_outputs",
    "evaluate_columns",
    "collect_warnings",
    "DEFAULT_RTOL",
    "DEFAULT_ATOL",
    "DEFAULT_ATOL_FRACTION",
]

#: Frames cvodes may integrate the space vectors in (see :func:`integrate_model`).
INTEGRATION_FRAMES: tuple[str, ...] = ("flux", "rotor")
#: cvodes relative tolerance.
DEFAULT_RTOL = 1e-6
#: A uniform absolute tolerance (the default before per-state tolerances; pass it as
#: ``atol`` to get the old behaviour). The default is now per state:
#: ``DEFAULT_ATOL_FRACTION`` times each state's error scale (motionopt.plant.tolerance).
DEFAULT_ATOL = 1e-8
#: Observed-flux error that counts as a diverging observer, as a share of rated flux.
_OBSERVER_WARN_FRACTION = 0.05
#: Share of the current limit the current references may reach before it is reported.
_CURRENT_WARN_RATIO = 0.98


@dataclass(frozen=True)
class SimulationResult:
    """Outcome of :func:`simulate`.

    Attributes
    ----------
    success : bool
        The integration reached the end of the trajectory.
    status : str
        ``"ok"`` or the integrator's error.
    model : str
        ``"full"`` or ``"reduced"``.
    t : ndarray
        Uniform time grid [s].
    signals : dict of str to ndarray
        Every model output on ``t`` (names and units in the keys), plus ``brake``.
    peak_torque_Nm, rms_torque_Nm : float
        Peak |T| and RMS of the fatigue torque signal (problem.fatigue.torque_signal).
    max_tracking_error_m : float
        max |x_ref - x| of the payload [m].
    energy_J : float
        Electrical energy drawn by the drives over the run [J].
    wall_time_s : float
        Wall-clock time of the simulation [s].
    warnings : tuple of str
        Slack wire, voltage or current saturation, diverging observer.
    """

    success: bool
    status: str
    model: str
    t: np.ndarray
    signals: dict[str, np.ndarray]
    peak_torque_Nm: float
    rms_torque_Nm: float
    max_tracking_error_m: float
    energy_J: float
    wall_time_s: float
    warnings: tuple[str, ...]

    @property
    def duration_s(self) -> float:
        """Simulated time [s]."""
        return float(self.t[-1] - self.t[0]) if self.t.size else 0.0


@dataclass(frozen=True)
class Integration:
    """Raw integration: states ``x`` (nx x N) on ``t`` (``keep`` marks the uniform
    samples), the brake command and the drive's torque enable per sample, success and
    status."""

    success: bool
    status: str
    t: np.ndarray
    x: np.ndarray
    brake: np.ndarray
    keep: np.ndarray
    drive: np.ndarray


def integrate_model(
    model: PlantModel,
    trajectory: Any,
    x0: np.ndarray,
    releases: list[tuple[float, float]],
    sample_time_s: float,
    *,
    rtol: float = DEFAULT_RTOL,
    atol: float | np.ndarray | None = None,
    frame: str = "flux",
    sequence: BrakeSequence | None = None,
) -> Integration:
    """Integrate ``model`` along ``trajectory`` from ``x0`` (cvodes).

    One cvodes run over the whole trajectory: the right-hand side is continuous in
    time (the brake's engagement and the drive's torque enable ramp, the acceleration
    feedforward is filtered), and where its derivative is not (the reference's
    breakpoints, the ramps' ends) CasADi stops (a piecewise-constant dummy input
    changes there, and CasADi never steps across a change of input). Returns the states
    on the union of the uniform grid and the stop times (``keep`` marks the uniform
    samples), the brake's engagement and the drive's torque enable.

    ``atol`` is one absolute tolerance for every state (float), one per state (array),
    or, by default, :func:`~motionopt.plant.tolerance.absolute_tolerances` (each
    state's error scale times ``DEFAULT_ATOL_FRACTION``).

    ``frame`` is the frame cvodes integrates the space vectors in (the states returned
    are always the model's, rotor coordinates): ``"flux"`` (default) a frame turning
    with the first motor's observed flux (:func:`space_vector_pairs`), ``"rotor"`` the
    model's own coordinates. Both solve the same equations; in rotor coordinates a
    loaded drive's vectors turn at the slip frequency even at rest, and a stiff system
    whose eigenvectors turn (Kreiss's problem) costs BDF ~160 steps/s; in the flux frame
    they stand still.

    ``sequence`` is the brake's engagement and the drive's torque enable over time;
    by default :func:`motionopt.plant.schedule.brake_sequence` of ``releases`` and the
    model's brake parameters.
    """
    raw = _integrate_raw(model, trajectory, x0, releases, sample_time_s, rtol=rtol, atol=atol,
                         frame=frame, sequence=sequence)
    if not raw.success:
        return Integration(False, raw.status, raw.t[1:], raw.z[1:, : model.nx].T, np.zeros(0),
                           raw.keep[1:], np.zeros(0))
    z = raw.z[1:]
    # (nx, N) view of a C-ordered (N, nx) array: the layout CasADi reads without a copy.
    xs = evaluate_columns(_to_rotor(model, raw.pairs), [z.T]) if raw.pairs else z.T
    raise_if_interrupted()  # a signal CasADi swallowed: not a result (see simulate)
    return Integration(True, "ok", raw.t[1:], xs, raw.brake[1:], raw.keep[1:], raw.drive[1:])


@dataclass(frozen=True)
class _RawIntegration:
    """States ``z`` as integrated (frame angle last in the flux frame), C-ordered
    (N + 1, nz): row 0 is the initial state at ``t[0]``, then the uniform grid and the
    stop times (``keep`` marks row 0 and the uniform samples)."""

    success: bool
    status: str
    t: np.ndarray
    z: np.ndarray
    brake: np.ndarray
    keep: np.ndarray
    pairs: list[tuple[int, int]]
    drive: np.ndarray


def _integrate_raw(
    model: PlantModel,
    trajectory: Any,
    x0: np.ndarray,
    releases: list[tuple[float, float]],
    sample_time_s: float,
    *,
    rtol: float,
    atol: float | np.ndarray | None,
    frame: str,
    sequence: BrakeSequence | None = None,
) -> _RawIntegration:
    """The cvodes run of :func:`integrate_model`, states left in the integration frame."""
    if frame not in INTEGRATION_FRAMES:
        raise ParameterError(f"frame = {frame!r}: expected one of {', '.join(INTEGRATION_FRAMES)}")
    seq = sequence if sequence is not None else brake_sequence(releases, model.plant.brake)
    pairs = space_vector_pairs(model) if frame == "flux" else []
    t0 = float(trajectory.t_start_s)
    tf = t0 + float(trajectory.duration_s)
    n = int(math.floor((tf - t0) / sample_time_s + 1e-9))
    # The last sample may land a rounding error beyond tf (t0 + n dt > tf): it is tf, or
    # it would lie past the integrated span.
    uniform = np.minimum(t0 + sample_time_s * np.arange(1, n + 1), tf)
    breaks = stop_times(t0, tf, np.concatenate([np.asarray(trajectory.breakpoints(), float),
                                                seq.breakpoints()]), [])
    grid, keep = _merged_grid(np.concatenate([[t0], uniform]), np.append(breaks, tf))
    scale, abstol = _state_scaling(model, atol)
    if pairs:
        # The frame angle [rad]: its error moves the vectors as much as the same relative
        # error of the observed flux (the angle's tolerance is that flux's over rated flux).
        scale = np.append(scale, scale[pairs[0][0]] / model.plant.control.rated_flux_Wb)
    dae = _closed_loop_dae(model, trajectory, scale, pairs, seq)
    # BDF order <= 3: where a move comes to rest the friction's stick and slip make
    # higher orders fail their error test more often than they gain (18 % fewer steps
    # measured on the case study's cycle); LAPACK's dense LU beats the default QR here.
    # Order 5 would resolve the coupling's ringing after the constant-acceleration law's
    # steps (24 % fewer on that law's cycle), but orders 4 and 5 are erratic here
    # (likely BDF's stability limit on the lightly damped modes: CasADi does not expose
    # CVODE's stability-limit detection): order 5 took 39 x the evaluations in one dwell
    # of the modified-sinusoidal cycle (+58 % steps), order 4 2.1 x the steps of the
    # trigonometric-jerk cycle. Order 5 only where the ringing is (a separate integrator
    # from the first to 1 s after the last step of a_ref of each move) took 19 % fewer
    # evaluations on that cycle and ~6 % less wall time, but the brake's loss in the
    # small hoist's energy test dipped to -4.4 mW (order 3: -1.4 mW, the test's floor
    # -2.1 mW); order 4 there: 13 % fewer evaluations, a few % of wall time at best.
    opts = {"abstol": abstol, "reltol": rtol, "max_num_steps": 1000000, "max_order": 3,
            "linear_solver": "lapacklu", "regularity_check": True}
    # The integrator writes straight into rows 1.. of one C-ordered (N + 1, nz) array
    # (CasADi's (nz, N) layout). NaN, not np.empty: a row it does not write fails the
    # finiteness check below instead of passing uninitialised memory on as states.
    zs = np.full((grid.size, scale.size), np.nan)
    zs[0] = (np.append(x0, 0.0) if pairs else np.asarray(x0, dtype=float)) / scale
    # The piecewise-constant input: the piece index (a change makes CasADi stop there)
    # and the linear pieces' coefficients of the brake's engagement and the drive's
    # torque enable (cheaper per call than their expressions of t). The coefficients are
    # taken once per piece, at its midpoint, so that they are the same numbers on every
    # interval of the piece: taken per interval, c0 = value - slope * t differed in its
    # last bits from one interval to the next on a ramp, and CasADi, which stops wherever
    # the input changes, stopped at every sample of the brake's ramps (~330 stops).
    index = np.searchsorted(breaks, 0.5 * (grid[1:] + grid[:-1]))
    edges = np.concatenate([[t0], breaks, [tf]])
    centre = 0.5 * (edges[1:] + edges[:-1])
    table = np.vstack([np.arange(centre.size, dtype=float), seq.brake.coefficients(centre),
                       seq.drive.coefficients(centre)])
    # (nu, N), the transpose of a C-ordered (N, nu) array: CasADi's layout, not copied again.
    piece = table.T[index].T
    try:
        # A list, not an array: SWIG converts a numpy grid element by element.
        f = ca.integrator("plant", "cvodes", dae, t0, grid[1:].tolist(), opts)
        _run_integrator(f, zs[0], piece, zs[1:])
    except RuntimeError as exc:
        raise_if_interrupted()  # Ctrl-C inside cvodes is an interrupt, not a failure
        text = str(exc).strip().splitlines()
        msg = text[-1][:300] if text else "integrator error"
        return _RawIntegration(False, f"integrator failed: {msg}", grid,
                               np.zeros((0, scale.size)), np.zeros(0), keep, pairs, np.zeros(0))
    # One pass over the whole array first (2.6x cheaper than the per-row reduction, 50 000
    # rows for a 100 s run); the rows only to name the first bad one.
    if not np.isfinite(zs).all():
        bad = int(np.argmin(np.all(np.isfinite(zs), axis=1)))
        return _RawIntegration(False, f"non-finite states after t = {grid[max(bad - 1, 0)]:.4f} s",
                               grid, zs * scale, np.zeros(0), keep, pairs, np.zeros(0))
    zs *= scale  # back from the scaled states, in place
    return _RawIntegration(True, "ok", grid, zs, seq.brake.value(grid), keep, pairs,
                           seq.drive.value(grid))


def _merged_grid(kept: np.ndarray, others: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The sorted union of the times ``kept`` and ``others`` [s], each time once, and the
    mask of the union's times that are in ``kept``.

    The same as ``np.unique`` of both and ``np.searchsorted`` of ``kept`` in it, in one
    stable sort of nearly sorted data: ~3x cheaper for a 100 s run's 50 000 samples.
    """
    times = np.concatenate([kept, others])
    order = np.argsort(times, kind="stable")
    ordered = times[order]
    first = np.empty(ordered.size, dtype=bool)
    first[:1] = True
    np.not_equal(ordered[1:], ordered[:-1], out=first[1:])
    grid = ordered[first]
    # The union's index of every sorted time: a time of ``kept`` marks its entry, even
    # where one of ``others`` holds the same value.
    where = np.cumsum(first) - 1
    mask = np.zeros(grid.size, dtype=bool)
    mask[where[order < kept.size]] = True
    return grid, mask


def _state_scaling(model: PlantModel, atol: float | np.ndarray | None) -> tuple[np.ndarray, float]:
    """Scale ``s`` of the states cvodes integrates (``z = x / s``) and its scalar abstol.

    cvodes in CasADi takes one absolute tolerance; per-state tolerances ``atol_i`` are
    the same error test on the scaled states ``z_i = x_i / s_i`` with
    ``s_i = atol_i / max(atol)`` and ``abstol = max(atol)``.
    """
    if atol is None:
        atol = absolute_tolerances(model)
    vec = np.broadcast_to(np.asarray(atol, dtype=float), (model.nx,))
    if not np.all(np.isfinite(vec) & (vec > 0.0)):
        raise ParameterError(f"atol = {atol!r}: expected positive finite tolerances")
    top = float(np.max(vec))
    return vec / top, top


#: Compiled ``ode`` Functions (with their Jacobian) by the id of the interpreted one.
_COMPILED_ODE: dict[int, tuple[ca.Function, ca.Function]] = {}
#: The flux-frame right-hand sides (SX Functions) by the id of the model's ``ode``.
_FLUX_ODE: dict[int, tuple[ca.Function, ca.Function]] = {}


def _compiled_function(fun: ca.Function) -> ca.Function | None:
    """``fun`` compiled with its Jacobian (cached on disk), or None without gcc."""
    hit = _COMPILED_ODE.get(id(fun))
    if hit is None or hit[0] is not fun:
        # The entry keeps the Function alive, so its id cannot be reused while cached.
        hit = (fun, compiled(fun, with_jacobian=True))
        _COMPILED_ODE[id(fun)] = hit
    return None if hit[1] is fun else hit[1]


#: The compiled scaled plants (right-hand side, Jacobian in the states) by the plant.
_COMPILED_STEP: dict[int, tuple[ca.Function, tuple[ca.Function, ca.Function] | None]] = {}


def _compiled_step(plant: ca.Function) -> tuple[ca.Function, ca.Function] | None:
    """``(rhs, jac)`` of a scaled plant (:func:`_scaled_plant`) compiled into one
    library (cached on disk): ``rhs(t, z, ref, u)`` and its Jacobian in ``z`` alone; None
    without a compiler."""
    hit = _COMPILED_STEP.get(id(plant))
    if hit is None or hit[0] is not plant:
        t, z, ref, u = (ca.SX.sym(plant.name_in(i), plant.sparsity_in(i)) for i in range(4))
        rhs = plant(t, z, ref, u)
        jac = ca.Function(f"{plant.name()}_jac", [t, z, ref, u], [ca.jacobian(rhs, z)],
                          ["t", "z", "ref", "u"], ["jac_zdot_z"])
        funs = compiled_many([plant, jac])
        # The entry keeps the plant alive, so its id cannot be reused while cached.
        hit = (plant, None if funs[0] is plant else (funs[0], funs[1]))
        _COMPILED_STEP[id(plant)] = hit
    return hit[1]


def _flux_frame_ode(model: PlantModel, pairs: list[tuple[int, int]]) -> ca.Function:
    """``ode_flux(z[nx+1], ref, brake, drive) -> dz/dt``: the model in the flux frame (SX)."""
    hit = _FLUX_ODE.get(id(model.ode_drive))
    if hit is None or hit[0] is not model.ode_drive:
        z = ca.SX.sym("z", model.nx + 1)
        ref = ca.SX.sym("ref", 3)
        brake = ca.SX.sym("brake", 1)
        drive = ca.SX.sym("drive", 1)
        # Common subexpressions left by the model's small functions cost ~6 % of the
        # instructions; ca.cse merges them (same values up to rounding).
        rhs = ca.cse(_flux_frame_rhs(model.ode_drive, z, ref, brake, drive, pairs))
        fun = ca.Function("ode_flux", [z, ref, brake, drive], [rhs],
                          ["x", "ref", "brake", "drive"], ["xdot"])
        hit = (model.ode_drive, fun)
        _FLUX_ODE[id(model.ode_drive)] = hit
    return hit[1]


def _closed_loop_dae(
    model: PlantModel, trajectory: Any, scale: np.ndarray, pairs: list[tuple[int, int]],
    sequence: BrakeSequence,
) -> Any:
    """The DAE cvodes integrates: the plant driven by the reference, in scaled states.

    With a compiler everything but the reference is compiled, the right-hand side and
    its Jacobian in the states (:func:`_scaled_plant`: the scaling, the brake's
    engagement and the drive's enable from their linear pieces, the flux frame), and the
    integrator gets them from a :class:`_StepOracle`, so that only the reference
    ``trajectory.symbolic(t)`` is interpreted and nothing is compiled per trajectory.
    Without one, a single SX graph (a dict of expressions). The input ``u`` holds the
    piece index, which does not change the ODE but makes CasADi stop at the reference's
    breakpoints and the sequence's ramp ends, and the coefficients of the brake's
    engagement and the drive's enable on the current linear piece, ``c0 + c1 t``. With
    ``pairs`` the space vectors are integrated in the observed-flux frame
    (:func:`_flux_frame_rhs`), the frame angle appended last.
    """
    plant = _scaled_plant(model, pairs, scale)
    step = _compiled_step(plant)
    ts = ca.SX.sym("t")
    xr, vr, ar, _ = trajectory.symbolic(ts)
    if step is None:
        x, u = ca.SX.sym("x", scale.size), ca.SX.sym("piece", _NU)
        return {"x": x, "t": ts, "u": u, "ode": plant(ts, x, ca.vertcat(xr, vr, ar), u)}
    # The interpreted reference is evaluated at every right-hand side and Jacobian call;
    # ca.cse merges the subexpressions its pieces repeat (20 % fewer instructions on the
    # case study's cycles, the same values bit for bit).
    reference = ca.Function("reference", [ts], [ca.cse(ca.vertcat(xr, vr, ar))])
    return _StepOracle(scale.size, reference, *step)


class _StepOracle(ca.Callback):
    """The integrator's DAE as a Function whose derived Functions are given, not derived.

    cvodes asks its DAE for the right-hand side (``daeF``) and for its Jacobian in the
    states (``jacF``); from an MX graph CasADi derives the latter by forward AD with
    seeds (21 colours for this sparsity), which cost 2.5 x the compiled Jacobian itself.
    This oracle answers both requests with the compiled Functions behind the
    interpreted reference. It is never evaluated itself. Keep it alive while its
    integrator runs (CasADi refers to it; a deleted one raises, it does not crash).
    """

    def __init__(self, nz: int, reference: ca.Function, rhs: ca.Function,
                 jac: ca.Function) -> None:
        ca.Callback.__init__(self)
        self._nz, self._reference, self._rhs, self._jac = nz, reference, rhs, jac
        self.construct("closed_loop", {})

    def get_n_in(self) -> int:
        return len(ca.dyn_in())

    def get_n_out(self) -> int:
        return len(ca.dyn_out())

    def get_name_in(self, i: int) -> str:
        return ca.dyn_in()[i]

    def get_name_out(self, i: int) -> str:
        return ca.dyn_out()[i]

    def _size_in(self, name: str) -> int:
        return {"t": 1, "x": self._nz, "u": _NU}.get(name, 0)

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self._size_in(ca.dyn_in()[i]), 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self._nz if ca.dyn_out()[i] == "ode" else 0, 1)

    def eval(self, arg: Any) -> Any:
        raise SimulationError("the closed-loop oracle is not evaluated: its factory is")

    def has_factory(self, name: str) -> bool:
        return True

    def get_factory(self, name: str, s_in: list[str], s_out: list[str], aux: Any,
                    opts: dict) -> ca.Function:
        sym = {n: ca.MX.sym(n, self._size_in(n)) for n in ca.dyn_in()}
        ref = self._reference(sym["t"])
        outs = []
        for out in s_out:
            if out == "ode":
                outs.append(self._rhs(sym["t"], sym["x"], ref, sym["u"]))
            elif out == "jac:ode:x":
                outs.append(self._jac(sym["t"], sym["x"], ref, sym["u"]))
            elif out in ("alg", "quad", "zero"):
                outs.append(ca.MX(0, 1))
            elif out.startswith("jac:") and out.count(":") == 2:
                # The algebraic states are empty: the other blocks are empty too.
                f, x = out.split(":")[1:]
                outs.append(ca.MX(self._nz if f == "ode" else 0, self._size_in(x)))
            else:
                raise SimulationError(f"the closed-loop oracle cannot provide {out!r}")
        return ca.Function(name, [sym[n] for n in s_in], outs, s_in,
                           [o.replace(":", "_") for o in s_out])


#: Rows of the integrator's piecewise-constant input: the piece index and the (c0, c1)
#: of the brake's engagement and of the drive's torque enable.
_NU = 5
#: The scaled plants (SX Functions) by the id of the model's ``ode_drive``, the frame and
#: the scale.
_SCALED: dict[tuple[int, bool, bytes], tuple[ca.Function, ca.Function]] = {}


def _scaled_plant(model: PlantModel, pairs: list[tuple[int, int]],
                  scale: np.ndarray) -> ca.Function:
    """``plant(t, z, ref, u) -> dz/dt``: the model in scaled states ``z = x / scale``.

    ``u`` is the integrator's input (:data:`_NU` rows): the brake's engagement is
    ``u[1] + u[2] t``, the drive's enable ``u[3] + u[4] t``. With ``pairs`` the model
    in the flux frame (:func:`_flux_frame_ode`). One SX Function, so that the scaling
    and the sequence are compiled with the plant (its Jacobian is what cvodes factorises
    at every setup: called through an MX graph, the scaling cost 3x the compiled
    Jacobian itself).
    """
    key = (id(model.ode_drive), bool(pairs), np.asarray(scale, dtype=float).tobytes())
    hit = _SCALED.get(key)
    if hit is None or hit[0] is not model.ode_drive:
        ode = _flux_frame_ode(model, pairs) if pairs else model.ode_drive
        s = ca.DM(scale)
        t = ca.SX.sym("t")
        z = ca.SX.sym("z", scale.size)
        ref = ca.SX.sym("ref", 3)
        u = ca.SX.sym("u", _NU)
        rhs = ode(z * s, ref, u[1] + u[2] * t, u[3] + u[4] * t) / s
        fun = ca.Function("plant_scaled", [t, z, ref, u], [ca.cse(rhs)],
                          ["t", "z", "ref", "u"], ["zdot"])
        # The entry keeps ``ode_drive`` alive, so its id cannot be reused while cached.
        hit = (model.ode_drive, fun)
        _SCALED[key] = hit
    return hit[1]


def _flux_frame_rhs(
    ode: ca.Function, z: Any, ref: Any, brake: Any, drive: Any, pairs: list[tuple[int, int]]
) -> Any:
    """Right-hand side in a frame turning at the first observed flux's angular speed.

    The model is rotation-equivariant in its space vectors (``ode(R x) = R ode(x)``
    for a common rotation R of all of them: the controller works in the observed-flux
    frame, the scalars are magnitudes, torques and powers; a test checks it). With
    ``x = R(theta) z``, ``dz/dt = ode(z) - w j z`` for every vector and
    ``dtheta/dt = w``; taking ``w`` as the angular speed of the first observed flux
    keeps that flux at a fixed angle in ``z``, so a steady state of the drive (at rest
    or at constant speed) is a steady state of ``z``.
    """
    nx = z.shape[0] - 1
    zx = z[:nx]
    f = ode(zx, ref, brake, drive)
    a, b = pairs[0]  # the first motor's observed flux (space_vector_pairs puts it first)
    w = (zx[a] * f[b] - zx[b] * f[a]) / (zx[a] ** 2 + zx[b] ** 2 + ABS_EPSILON**2)
    rows = [f[k] for k in range(nx)]
    for ia, ib in pairs:
        rows[ia] = f[ia] + w * zx[ib]
        rows[ib] = f[ib] - w * zx[ia]
    return ca.vertcat(*rows, w)


def space_vector_pairs(model: PlantModel) -> list[tuple[int, int]]:
    """Indices ``(a, b)`` of the model's space-vector states (rotor coordinates).

    Every ``<name>_a_<k>`` with its ``<name>_b_<k>``; the first motor's observed flux
    first (it defines the integration frame). Empty for a model without vectors.
    """
    names = model.state_names
    pairs = []
    for k, name in enumerate(names):
        m = re.fullmatch(r"(.+)_a_(\d+)", name)
        if m and f"{m[1]}_b_{m[2]}" in names:
            pairs.append((k, names.index(f"{m[1]}_b_{m[2]}")))
    first = [p for p in pairs if names[p[0]] == "psihat_a_1"]
    if pairs and not first:
        raise ParameterError("model has space vectors but no observed flux psihat_a_1")
    return first + [p for p in pairs if p not in first]


def _rotate_pairs(z: np.ndarray, theta: np.ndarray, pairs: list[tuple[int, int]]) -> np.ndarray:
    """States (N, nx) from the flux frame back to rotor coordinates: ``x = R(theta) z``.

    Works in place on ``z`` (returned); vectorised over the pairs (a 100 s run has
    50 000 rows).
    """
    ia = np.array([p[0] for p in pairs])
    ib = np.array([p[1] for p in pairs])
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    za, zb = z[:, ia], z[:, ib]
    z[:, ia] = c * za - s * zb
    z[:, ib] = s * za + c * zb
    return z


def _run_integrator(f: ca.Function, x0: np.ndarray, piece: np.ndarray, out: np.ndarray) -> None:
    """Call an integrator through zero-copy buffers; states into ``out``, a C-ordered
    (N, nx) array (CasADi's (nx, N) layout); ``piece`` is the (nu, N) input."""
    buf, run = f.buffer()
    x0_c = np.ascontiguousarray(x0, dtype=float)
    u_c = np.asfortranarray(piece, dtype=float).ravel(order="F")
    buf.set_arg(f.index_in("x0"), memoryview(x0_c))
    buf.set_arg(f.index_in("u"), memoryview(u_c))
    buf.set_res(f.index_out("xf"), memoryview(out))
    run()
    if not buf.ret() == 0:
        raise RuntimeError("cvodes returned an error")


#: The flux-frame-to-rotor rotation (SX Functions) by the id of the model's ``ode``.
_TO_ROTOR: dict[int, tuple[ca.Function, ca.Function]] = {}


def _to_rotor(model: PlantModel, pairs: list[tuple[int, int]]) -> ca.Function:
    """``to_rotor(z[nx+1]) -> x[nx]``: flux-frame states back to rotor coordinates.

    The same rotation as :func:`_rotate_pairs`, as a CasADi Function so that
    :func:`evaluate_columns` runs it compiled over a whole run (numpy's strided column
    indexing took ~12 ms for a 100 s run, the compiled map ~1 ms).
    """
    hit = _TO_ROTOR.get(id(model.ode))
    if hit is None or hit[0] is not model.ode:
        z = ca.SX.sym("z", model.nx + 1)
        c, s = ca.cos(z[model.nx]), ca.sin(z[model.nx])
        rows = [z[k] for k in range(model.nx)]
        for ia, ib in pairs:
            rows[ia] = c * z[ia] - s * z[ib]
            rows[ib] = s * z[ia] + c * z[ib]
        hit = (model.ode, ca.Function("to_rotor", [z], [ca.vertcat(*rows)]))
        _TO_ROTOR[id(model.ode)] = hit
    return hit[1]


def simulate(
    problem: Problem,
    trajectory: Any,
    *,
    model: str = "full",
    sample_time_s: float | None = None,
    initial_state: np.ndarray | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float | np.ndarray | None = None,
) -> SimulationResult:
    """Simulate the closed-loop plant of ``problem`` along ``trajectory``.

    Parameters
    ----------
    problem : Problem
    trajectory : Trajectory
        Reference with ``t_start_s``, ``duration_s``, ``symbolic(t)``, ``sample(t)``,
        ``breakpoints()`` and optionally ``move_windows`` (the brake is engaged outside
        the moves, released ``release_lead_s`` before and engaged ``engage_lag_s``
        after each; a trajectory without ``move_windows`` is one move).
    model : str
        ``"full"`` or ``"reduced"``.
    sample_time_s : float, optional
        Output grid step [s]; default ``problem.metrics.sample_time_s``.
    initial_state : ndarray, optional
        State at ``t_start_s``; default the rest state holding the load at the
        reference's start position (:meth:`PlantModel.initial_state`), with the drive's
        torque enable the brake sequence gives at ``t_start_s``.
    rtol : float
        cvodes relative tolerance.
    atol : float or ndarray, optional
        cvodes absolute tolerance: one for every state, one per state, or by default
        each state's error scale times ``DEFAULT_ATOL_FRACTION``
        (:func:`motionopt.plant.tolerance.absolute_tolerances`).

    Returns
    -------
    SimulationResult
        ``success=False`` with the status when the integrator fails (never a result
        that looks like success).

    Raises
    ------
    ParameterError
        Unknown model kind, bad sample time or initial state shape.
    PlantStartError
        No rest state holding the load at the start (the plant cannot start).
    Interrupted
        SIGINT/SIGTERM arrived (:mod:`motionopt.interrupts`), also inside cvodes.
    """
    start = time.perf_counter()
    if model not in MODEL_KINDS:
        raise ParameterError(f"model = {model!r}: expected one of {', '.join(MODEL_KINDS)}")
    dt = problem.metrics.sample_time_s if sample_time_s is None else float(sample_time_s)
    if not (math.isfinite(dt) and dt > 0.0):
        raise ParameterError(f"sample_time_s = {sample_time_s!r}: expected a step > 0 s")
    if not trajectory.duration_s >= dt:
        raise ParameterError(
            f"trajectory duration {trajectory.duration_s!r} s: expected >= one sample ({dt} s)"
        )
    pm = build_model(problem.plant, model)
    t0 = float(trajectory.t_start_s)
    releases = brake_release_windows(move_windows_of(trajectory), problem.plant.brake)
    sequence = brake_sequence(releases, problem.plant.brake)
    if initial_state is None:
        try:
            x0 = pm.initial_state(float(trajectory.sample([t0]).position[0]),
                                  float(sequence.drive.value([t0])[0]))
        except (SimulationError, RuntimeError) as exc:  # RuntimeError: a singular rootfinder
            # The plant cannot start (the drive cannot hold the load, a singular rest-state
            # Jacobian): a property of the problem, said in one line, not a failed run.
            raise_if_interrupted()
            last = (str(exc).strip().splitlines() or ["?"])[-1][:300]
            raise PlantStartError(f"the plant has no rest state at the start: {last}") from None
    else:
        x0 = np.asarray(initial_state, dtype=float).ravel()
        if x0.shape != (pm.nx,):
            raise ParameterError(f"initial_state has shape {x0.shape}: expected ({pm.nx},)")
    raw = _integrate_raw(pm, trajectory, x0, releases, dt, rtol=rtol, atol=atol, frame="flux",
                         sequence=sequence)
    if not raw.success:
        return _failed(model, raw.status, time.perf_counter() - start)
    signals = _evaluate_raw_outputs(pm, trajectory, raw)
    # A signal CasADi swallowed (its evaluations check for Ctrl-C and may drop it): the
    # flag still says so, and an interrupted run is not a result.
    raise_if_interrupted()
    return _summarise(problem, model, signals.pop("_t"), signals, time.perf_counter() - start)


def _evaluate_raw_outputs(
    pm: PlantModel, trajectory: Any, raw: _RawIntegration
) -> dict[str, np.ndarray]:
    """Outputs and rotor-frame states on the uniform samples of ``raw``, in one compiled
    pass (the rotation back from the flux frame fused with the outputs); the times
    under the key ``"_t"``."""
    # compress, not boolean indexing: the same rows, a third faster on 50 000 x 33.
    z = raw.z.compress(raw.keep, axis=0)
    t = raw.t[raw.keep]
    brake = raw.brake[raw.keep]
    drive = raw.drive[raw.keep]
    kin = trajectory.sample(t)
    ref = np.vstack([kin.position, kin.velocity, kin.acceleration])
    y = evaluate_columns(_outputs_and_states(pm, raw.pairs),
                         [z.T, ref, brake[None, :], drive[None, :]])
    ny = len(pm.output_names)
    signals = _signals(pm, kin, y[:ny], y[ny:], brake)
    signals["_t"] = t
    return signals


#: ``(outputs; states)`` of integrated states, SX Functions by model and frame.
_OUTPUTS_AND_STATES: dict[tuple[int, bool], tuple[ca.Function, ca.Function]] = {}


def _outputs_and_states(pm: PlantModel, pairs: list[tuple[int, int]]) -> ca.Function:
    """``f(z, ref, brake, drive) -> [y; x]``: outputs and rotor-frame states of
    integrated ``z``."""
    key = (id(pm.outputs_drive), bool(pairs))
    hit = _OUTPUTS_AND_STATES.get(key)
    if hit is None or hit[0] is not pm.outputs_drive:
        z = ca.SX.sym("z", pm.nx + 1 if pairs else pm.nx)
        ref = ca.SX.sym("ref", 3)
        brake = ca.SX.sym("brake", 1)
        drive = ca.SX.sym("drive", 1)
        x = _to_rotor(pm, pairs)(z) if pairs else z
        fun = ca.Function("outputs_and_states", [z, ref, brake, drive],
                          [ca.cse(ca.vertcat(pm.outputs_drive(x, ref, brake, drive), x))])
        hit = (pm.outputs_drive, fun)
        _OUTPUTS_AND_STATES[key] = hit
    return hit[1]


def evaluate_outputs(
    pm: PlantModel, trajectory: Any, t: np.ndarray, xs: np.ndarray, brake: np.ndarray,
    drive: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """All outputs of ``pm`` at the states ``xs`` (nx x N) and times ``t``, with the
    brake command and the drive's torque enable per sample (default 1)."""
    kin = trajectory.sample(t)
    ref = np.vstack([kin.position, kin.velocity, kin.acceleration])
    b = np.asarray(brake, dtype=float)
    e = np.ones_like(b) if drive is None else np.asarray(drive, dtype=float)
    y = evaluate_columns(pm.outputs_drive, [xs, ref, b[None, :], e[None, :]])
    return _signals(pm, kin, y, xs, b)


def _signals(
    pm: PlantModel, kin: Any, y: np.ndarray, xs: np.ndarray, brake: np.ndarray
) -> dict[str, np.ndarray]:
    """The signals dict: outputs ``y`` (ny x N), brake, jerk reference, states ``xs``."""
    signals = {name: y[k] for k, name in enumerate(pm.output_names)}
    signals["brake"] = brake
    signals["jerk_ref_m_s3"] = kin.jerk
    for k, name in enumerate(pm.state_names):
        signals[f"state_{name}"] = xs[k]
    return signals


#: Columns per call of the mapped output Function: CasADi's map costs grow faster than
#: linearly with its width, so long runs are evaluated in chunks of this size. The
#: mapped Function is compiled once (cached on disk, :mod:`motionopt.plant.compiled`).
_CHUNK = 2048
_MAPPED: dict[int, tuple[ca.Function, ca.Function]] = {}


def _chunk_map(fun: ca.Function) -> ca.Function:
    hit = _MAPPED.get(id(fun))
    if hit is None or hit[0] is not fun:
        # The entry keeps ``fun`` alive, so its id cannot be reused while cached.
        hit = (fun, compiled(fun.map(_CHUNK, "serial")))
        _MAPPED[id(fun)] = hit
    return hit[1]


def evaluate_columns(fun: ca.Function, args: list[np.ndarray]) -> np.ndarray:
    """Evaluate a one-output CasADi Function column by column on numpy arrays.

    ``args[i]`` has ``fun.size1_in(i)`` rows and N columns; the result has
    ``fun.size1_out(0)`` rows. A mapped Function and a zero-copy buffer avoid the slow
    element-wise DM-to-numpy conversion (10x faster for a 100 s run). Arguments that are
    transposes of C-ordered (N, rows) arrays are used without a copy.
    """
    n = args[0].shape[1]
    mapped = _chunk_map(fun)
    buf, run = mapped.buffer()
    # A CasADi matrix is column-major: the C-ordered transpose shares its memory layout.
    cols = [np.ascontiguousarray(np.asarray(a, dtype=float).T) for a in args]
    out = np.empty((n, fun.size1_out(0)))
    for start in range(0, n, _CHUNK):
        stop = min(start + _CHUNK, n)
        if stop - start == _CHUNK:
            views = [c[start:stop] for c in cols]
            res = out[start:stop]
        else:  # the last, partial chunk: pad with its last column
            views = [np.concatenate([c[start:stop], np.repeat(c[stop - 1 : stop],
                                                              _CHUNK - (stop - start), 0)])
                     for c in cols]
            res = np.empty((_CHUNK, out.shape[1]))
        for i, v in enumerate(views):
            buf.set_arg(i, memoryview(v))
        buf.set_res(0, memoryview(res))
        run()
        if stop - start < _CHUNK:
            out[start:stop] = res[: stop - start]
    return out.T


def _failed(model: str, status: str, wall: float) -> SimulationResult:
    raise_if_interrupted()  # an interrupt is never reported as a failed simulation
    nan = float("nan")
    return SimulationResult(
        success=False,
        status=status,
        model=model,
        t=np.zeros(0),
        signals={},
        peak_torque_Nm=nan,
        rms_torque_Nm=nan,
        max_tracking_error_m=nan,
        energy_J=nan,
        wall_time_s=wall,
        warnings=(status,),
    )


#: The model output counted for fatigue, by ``fatigue.torque_signal``.
FATIGUE_TORQUE_OUTPUTS: dict[str, str] = {"gearbox_input": "torque_gearbox_input_Nm",
                                          "motor": "torque_em_Nm"}


def fatigue_torque_output(problem: Problem) -> str:
    """Name of the output whose history fatigue (and the surrogate) is computed on."""
    return FATIGUE_TORQUE_OUTPUTS[problem.fatigue.torque_signal]


def _summarise(
    problem: Problem, model: str, t: np.ndarray, s: dict[str, np.ndarray], wall: float
) -> SimulationResult:
    torque = s[fatigue_torque_output(problem)]
    warnings = collect_warnings(problem, s)
    return SimulationResult(
        success=True,
        status="ok",
        model=model,
        t=t,
        signals=s,
        peak_torque_Nm=float(np.max(np.abs(torque))),
        rms_torque_Nm=float(np.sqrt(np.mean(torque**2))),
        max_tracking_error_m=float(np.max(np.abs(s["tracking_error_m"]))),
        energy_J=float(np.trapezoid(s["power_electrical_W"], t)),
        wall_time_s=wall,
        warnings=warnings,
    )


def collect_warnings(problem: Problem, s: dict[str, np.ndarray]) -> tuple[str, ...]:
    """Slack wire, voltage and current saturation and observer divergence, as text."""
    out = []
    tension = s["wire_tension_N"]
    if np.min(tension) <= 0.0:
        out.append(f"slack wire: tension down to {np.min(tension):.0f} N")
    v = np.max(s["voltage_limit_ratio"])
    if v > 1.0:
        out.append(f"voltage saturation: demand up to {v:.2f} x U_dc/sqrt(3)")
    # The current references are clamped smoothly inside the limit (ratio < 1); the torque
    # demand before the clamp shows by how much the limit was hit.
    demand = float(np.max(np.abs(s["torque_limit_ratio"])))
    if max(np.max(s["current_limit_ratio"]) / _CURRENT_WARN_RATIO, demand) > 1.0:
        out.append(f"current limit: torque demand up to {demand:.2f} x what the limit allows")
    err = np.max(s["observer_error_Wb"])
    if err > _OBSERVER_WARN_FRACTION * problem.plant.control.rated_flux_Wb:
        out.append(f"flux observer diverging: |psi_hat - psi| up to {err:.3f} Wb")
    return tuple(out)
