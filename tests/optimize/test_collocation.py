"""The NLP model and its transcription against the plant and the project's simulator.

Oracles: the plant's own drivetrain equations (the rigid coupling's torque balance), the
full plant's rest state, and the project's simulator (cvodes) integrating the same NLP
model along the same reference, with the collocation error shrinking as the grid is
refined.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import threading
import time

import numpy as np
import pytest

from motionopt.optimize.collocation import MoveNLP
from motionopt.optimize.family import FamilyTrajectory, law_parameters
from motionopt.optimize.freeform import FreeformTrajectory, fit_freeform
from motionopt.optimize.nlp_model import STATE_NAMES, build_nlp_model, nlp_smoothing
from motionopt.optimize.spec import objective_spec
from motionopt.optimize.window import MoveWindow, move_case
from motionopt.plant.drivetrain import MechState, mechanics, static_load_torque
from motionopt.plant.model import build_model
from motionopt.plant.schedule import brake_release_windows, move_windows_of
from motionopt.plant.simulate import integrate_model
from motionopt.plant.tolerance import state_scales

REFS = (4.9, 1.5, 0.035)


def test_rigid_coupling_torque_balances_both_sides_of_the_shaft(problem):
    """At any state, the coupling torque gives the motor side and the gear side of the
    plant's own drivetrain equations the same acceleration."""
    model = build_nlp_model(problem)
    pm = model.plant_model
    plant, smooth = problem.plant, nlp_smoothing(problem)
    rng = np.random.default_rng(5)
    i_tc = pm.output_names.index("torque_gearbox_input_Nm")
    i_tem = pm.output_names.index("torque_em_Nm")
    x_rest = model.rest_state(12.0)
    for _ in range(20):
        x = x_rest.copy()
        x[0] = rng.uniform(-160.0, 160.0)  # omega_m, through zero speed too
        x[0] *= rng.choice([1.0, 1e-3])
        x[1] *= rng.uniform(0.5, 1.5)  # wire elongation
        x[3] = rng.uniform(-2.0, 2.0) * rng.choice([1.0, 1e-3])
        x[4] = rng.uniform(-0.2, 0.2)
        ref = [12.0, rng.uniform(-2.0, 2.0), rng.uniform(-3.0, 3.0)]
        y = np.asarray(pm.outputs(x, ref, 0.0)).ravel()
        s = MechState(omega_m=x[0], twist=y[i_tc] / plant.coupling.stiffness_Nm_per_rad,
                      omega_g=x[0], wire_e=x[1], x=x[2], v=x[3])
        d = mechanics(plant, s, y[i_tem], 0.0, smooth).derivative
        accel = abs(float(d.omega_m)) + 1.0
        assert abs(float(d.omega_m - d.omega_g)) < 1e-7 * accel


@pytest.mark.parametrize("machine", ["case", "second"])
def test_rest_state_holds_the_load_like_the_full_plant(machine, problem, second_machine):
    p = problem if machine == "case" else second_machine
    x0 = move_case(p).start_position_m
    model = build_nlp_model(p)
    pm = model.plant_model
    rest = model.rest_state(x0)
    y = dict(zip(pm.output_names, np.asarray(pm.outputs(rest, [x0, 0, 0], 0.0)).ravel(),
                 strict=True))
    assert y["torque_gearbox_input_Nm"] == pytest.approx(static_load_torque(p.plant),
                                                         rel=1e-9)
    assert np.max(np.abs(np.asarray(pm.ode(rest, [x0, 0, 0], 0.0)).ravel()
                         / state_scales(pm))) < 1e-9
    full = build_model(p.plant, "full")
    xf = full.initial_state(x0)
    names = full.state_names
    flux = np.hypot(xf[names.index("psi_a_1")], xf[names.index("psi_b_1")])
    assert rest[STATE_NAMES.index("psi")] == pytest.approx(flux, rel=2e-3)
    assert rest[STATE_NAMES.index("wire_e")] == pytest.approx(xf[names.index("wire_e")],
                                                             rel=1e-9)


def _transcription_error(problem, **optimize):
    """The NLP model collocated along a law (``optimize``: [optimize] settings) against
    cvodes on the same model: ``(point times [s], |error| / state scale (nx, points))``."""
    p = dataclasses.replace(problem, optimize=dataclasses.replace(problem.optimize,
                                                                  **optimize))
    case = move_case(p)
    nlp = MoveNLP(p, case, REFS)
    law = FamilyTrajectory(case.displacement_m, law_parameters("modified_trapezoidal",
                                                                1.1 * case.reference_duration_s,
                                                                0.125))
    sol = nlp.collocate(fit_freeform(law, p.optimize.intervals))
    assert sol.success, sol.status
    move = FreeformTrajectory(case.displacement_m, sol.params, x0=case.start_position_m)
    window = MoveWindow(move, dataclasses.replace(case, lead_s=0.0))
    pm = nlp.model.plant_model
    scale = state_scales(pm)
    run = integrate_model(pm, window, nlp.x_rest,
                          brake_release_windows(move_windows_of(window), p.plant.brake),
                          2e-4, rtol=1e-10, atol=1e-12 * scale)
    assert run.success
    t = np.concatenate([[0.0], run.t])
    sim = np.vstack([np.interp(sol.t, t, np.concatenate([[nlp.x_rest[i]], run.x[i]]))
                     for i in range(pm.nx)])
    return sol.t, np.abs(sim - sol.states) / scale[:, None]


def _collocation_error(problem, intervals):
    return np.max(_transcription_error(problem, intervals=intervals)[1], axis=1)


def test_transcription_agrees_with_the_simulator_on_the_same_model(problem):
    """Same model, same smoothing, same reference: the collocated states agree with
    cvodes' to well below the limits' resolution, and the error falls with the grid
    (Radau IIA degree 3: order 5 at the interval ends)."""
    coarse = _collocation_error(problem, problem.optimize.intervals)
    fine = _collocation_error(problem, 2 * problem.optimize.intervals)
    assert np.all(coarse < 5e-4), coarse
    # Each state's error shrinks by at least 4x when the intervals double. (From 30
    # intervals on the flux states shrink by only ~3x: the flux reference's smooth clamp
    # at rated flux, which the inertia feedforward's torque reaches, is not resolved
    # yet; measured 30/60/120: psi 1.3e-4, 4.1e-5, 7.1e-6.)
    assert np.all(fine < coarse / 4.0 + 1e-7), (coarse, fine)


@pytest.mark.parametrize("machine", ["case", "second"])
def test_end_refinement_resolves_narrow_friction_where_a_move_starts_and_stops(
        machine, problem, second_machine):
    """With NLP friction widths 0.03 x the default, the shaft speed and the payload
    velocity pass their friction's width within milliseconds where the move starts and
    stops: the uniform mesh's error there is several times the refined mesh's (the
    first and last 3 pieces split in 8), and the refined mesh is no worse anywhere."""
    p = problem if machine == "case" else second_machine
    s0 = nlp_smoothing(p)
    widths = {"nlp_friction_speed_rad_s": 0.03 * s0.speed_rad_s,
              "nlp_friction_velocity_m_s": 0.03 * s0.velocity_m_s}
    t_u, e_u = _transcription_error(p, **widths)
    t_r, e_r = _transcription_error(p, end_refinement_pieces=3, end_refinement_split=8,
                                    **widths)
    n = p.optimize.intervals
    T = 1.1 * move_case(p).reference_duration_s  # the law's, which collocate pins
    rows = [STATE_NAMES.index("omega_m"), STATE_NAMES.index("v")]

    def at_ends(t, e):
        ends = 3.0 * T / n
        near = (t <= ends + 1e-9) | ((t >= T - ends - 1e-9) & (t <= T + 1e-9))
        return np.max(e[rows][:, near])

    assert at_ends(t_r, e_r) < at_ends(t_u, e_u) / 4.0, (at_ends(t_r, e_r), at_ends(t_u, e_u))
    assert np.max(e_r) <= np.max(e_u) * (1.0 + 1e-6)


def test_the_blas_that_mumps_loads_runs_on_one_thread(problem):
    """After an IPOPT solver is built, every copy of CasADi's OpenBLAS mapped into the
    process reports one thread (read from the process's own memory map, not from the
    name the package looks it up by: a wheel ships it as copies under several names)."""
    import ctypes

    from motionopt.optimize.api import move_nlp
    from motionopt.optimize.collocation import BLAS_THREAD_VARIABLES

    if not os.path.exists("/proc/self/maps"):
        pytest.skip("needs Linux's /proc to see which libraries are loaded")
    if any(name in os.environ for name in BLAS_THREAD_VARIABLES):
        pytest.skip("the user's thread count is left alone")
    move_nlp(problem).prepare()
    with open("/proc/self/maps") as maps:
        mapped = sorted({line.split()[-1] for line in maps if "casadi-tp-openblas" in line})
    if not mapped:
        pytest.skip("this CasADi build links another BLAS")
    for path in mapped:
        assert ctypes.CDLL(path).openblas_get_num_threads() == 1, path


@pytest.mark.parametrize("delay_s", [0.02, 0.3])
def test_an_interrupt_stops_the_solve_and_reaches_the_caller(problem, case, delay_s):
    """CasADi swallows a KeyboardInterrupt raised in a function evaluation: the solver
    must stop on SIGINT and raise it, never return it as a verdict; during the start's
    simulation (0.02 s: its CasADi calls would swallow it too) and during IPOPT.

    Python's own SIGINT handler is installed for the test: a process started as a
    background job of a shell script inherits SIGINT ignored, and the solve then rightly
    leaves it ignored (measured: "Solve_Succeeded, 32 iterations" with the signal sent).
    """
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals are delivered to the main thread only")
    from motionopt.optimize.api import move_nlp

    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _interrupt_the_solve(problem, case, delay_s, move_nlp)
    finally:
        signal.signal(signal.SIGINT, inherited)


def _interrupt_the_solve(problem, case, delay_s, move_nlp):

    nlp = move_nlp(problem)
    nlp.prepare()
    start = fit_freeform(FamilyTrajectory(case.displacement_m, law_parameters(
        "modified_sinusoidal", 5.0, 0.125)), nlp.n_move)
    sent = []

    def send():
        sent.append(time.perf_counter() - t0)
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(delay_s, send)
    t0 = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            sol = nlp.solve(objective_spec("time"), start)
            # Only reached when the interrupt did not come through: say how the solve ended.
            pytest.fail(f"solve returned: {sol.status}, {sol.iterations} iterations, "
                        f"{time.perf_counter() - t0:.3f} s; SIGINT sent at {sent} s; "
                        f"handler {signal.getsignal(signal.SIGINT)}")
    finally:
        timer.cancel()
    assert time.perf_counter() - t0 < 20.0
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
