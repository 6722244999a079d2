"""The flux-frame integration: the symmetry it rests on, its results, the loop's poles.

In rotor coordinates a loaded drive's space vectors turn at the slip frequency even at
rest; the full model is a stiff system whose eigenvectors turn (Kreiss's problem), which
cost cvodes ~160 steps/s at rest. The simulator integrates the vectors instead in a
frame turning with the observed flux, where that rest state stands still. This is
exact only because the model is rotation-equivariant; both are checked here, and the
closed loop's poles in that frame (its true, Floquet, exponents) are pinned.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from motionopt.errors import ParameterError
from motionopt.plant.drivetrain import gear_side_inertia, shaft_inertia
from motionopt.plant.model import build_model
from motionopt.plant.schedule import brake_release_windows, move_windows_of
from motionopt.plant.simulate import (
    _flux_frame_ode,
    evaluate_outputs,
    integrate_model,
    simulate,
    space_vector_pairs,
)
from motionopt.plant.tolerance import state_scales
from motionopt.profiles.duty import DutyCycle, Dwell, Move
from motionopt.profiles.laws import LawTrajectory


def rotate(x: np.ndarray, angle: float, pairs) -> np.ndarray:
    """All space vectors of ``x`` turned by ``angle`` [rad]."""
    y = x.copy()
    c, s = np.cos(angle), np.sin(angle)
    for a, b in pairs:
        y[a], y[b] = c * x[a] - s * x[b], s * x[a] + c * x[b]
    return y


@pytest.fixture(scope="module")
def full(problem):
    return build_model(problem.plant, "full")


def test_model_is_rotation_equivariant(full):
    pairs = space_vector_pairs(full)
    assert len(pairs) == 4  # one motor's current, flux, observed flux, filtered current
    assert full.state_names[pairs[0][0]] == "psihat_a_1"
    rng = np.random.default_rng(3)
    x = full.initial_state(5.0) * (1.0 + 0.2 * rng.standard_normal(full.nx))
    ref = [5.1, 0.8, 0.3]
    for brake in (0.0, 1.0):
        f = np.asarray(full.ode_drive(x, ref, brake, 0.7)).ravel()
        f_rot = np.asarray(full.ode_drive(rotate(x, 0.9, pairs), ref, brake, 0.7)).ravel()
        assert np.allclose(f_rot, rotate(f, 0.9, pairs), rtol=1e-10, atol=1e-9 * np.abs(f).max())
        y = np.asarray(full.outputs(x, ref, brake)).ravel()
        y_rot = np.asarray(full.outputs(rotate(x, 0.9, pairs), ref, brake)).ravel()
        assert np.allclose(y_rot, y, rtol=1e-10, atol=1e-9)


def test_flux_and_rotor_frames_give_the_same_run(problem, full):
    cycle = DutyCycle(12.0, [Dwell(1.0), Move("modified_trapezoidal", 1.0, 1.5), Dwell(1.0)])
    x0 = full.initial_state(12.0)
    releases = brake_release_windows(move_windows_of(cycle), problem.plant.brake)
    runs = {fr: integrate_model(full, cycle, x0, releases, 0.005, frame=fr)
            for fr in ("flux", "rotor")}
    assert all(r.success for r in runs.values())
    sig = {fr: evaluate_outputs(full, cycle, r.t, r.x, r.brake) for fr, r in runs.items()}
    rated = problem.plant.rated_torque_Nm
    # Bound: 0.3 % of rated. Where the gear comes to rest after the move its (sharply
    # regularised) Coulomb friction amplifies the two runs' rtol-sized differences to
    # ~0.15 % of rated for a few samples; elsewhere they agree to ~0.02 %.
    for name in ("torque_gearbox_input_Nm", "torque_em_Nm"):
        assert np.max(np.abs(sig["flux"][name] - sig["rotor"][name])) < 3e-3 * rated
    # The rotor-coordinate states themselves come back (the frame angle is integrated).
    i_a = full.state_index("i_a_1")
    assert np.max(np.abs(runs["flux"].x[i_a] - runs["rotor"].x[i_a])) < 1e-3 * 380.0
    with pytest.raises(ParameterError):
        integrate_model(full, cycle, x0, releases, 0.005, frame="stator")


def flux_frame_poles(model, x, ref, brake, drive=1.0) -> np.ndarray:
    """Eigenvalues [1/s] of the flux-frame linearisation at ``x`` (a steady state).

    The frame angle is a pure quadrature (nothing depends on it): its zero eigenvalue is
    left out by taking the model states' block only.
    """
    fun = _flux_frame_ode(model, space_vector_pairs(model))
    z = ca.SX.sym("z", model.nx + 1)
    jac = ca.Function("jac_flux", [z], [ca.jacobian(fun(z, ref, brake, drive), z)])
    s = state_scales(model)
    a = np.asarray(jac(np.append(x, 0.0)))[: model.nx, : model.nx]
    return np.linalg.eigvals(a * s[None, :] / s[:, None])


@pytest.mark.parametrize("brake", [1.0, 0.0])
def test_closed_loop_at_rest_is_stable_and_well_damped(full, brake):
    x0 = full.initial_state(0.0)
    poles = flux_frame_poles(full, x0, [0.0, 0.0, 0.0], brake)
    # Neutral modes: the payload position and the encoder's (every position is a rest
    # state), the observed flux's angle (fixed by the frame) and the stuck gearbox's
    # (its friction balances any torque below its capacity, so the coupling twist at
    # rest is free within that band); with the brake engaged also the split of the load
    # between the drive and the stuck brake (the speed integrator and the brake's
    # contact torque both integrate the shaft speed).
    neutral = np.abs(poles) < 1e-6
    assert np.count_nonzero(neutral) <= 4 + int(brake)
    active = poles[~neutral]
    assert np.all(active.real < 0.0)
    # No lightly damped fast pair in the electrical loops (observer, derivative filter,
    # current PI): every mode faster than 300 rad/s has a damping ratio >= 0.4. (One
    # motor's electrical states stand for the identical motors: the current loops' four
    # and the derivative filter's two.)
    fast = active[np.abs(active) > 300.0]
    assert fast.size >= 6
    assert np.all(-fast.real / np.abs(fast) >= 0.4)
    # The flux loop: poles at -alpha (the flux-PI zero) and -flux bandwidth.
    ig_alpha = full.gains.flux_ki / full.gains.flux_kp
    for pole in (ig_alpha, full.plant.control.flux_bandwidth_rad_s):
        assert np.min(np.abs(active + pole)) < 0.05 * pole
    if brake:
        # The stuck brake is a stiff spring to ground on the motor shaft
        # (sqrt(k_b / J_shaft) ~ 460 rad/s): with its contact damping nothing between
        # 100 rad/s and the electrical loops is lightly damped (cvodes steps over it).
        mid = active[np.abs(active) > 100.0]
        assert np.all(-mid.real / np.abs(mid) >= 0.4)


def test_closed_loop_while_hoisting_has_only_the_mechanical_modes_lightly_damped(problem, full):
    # Cruise at ~1.15 m/s (a modified-sinusoidal move with 70 % cruise, x0 = 12 m).
    ref = LawTrajectory("modified_sinusoidal", 12.0, 12.0, cruise_fraction=0.7, x0=12.0)
    res = simulate(problem, ref, model="full", sample_time_s=0.01)
    assert res.success, res.status
    k = int(np.searchsorted(res.t, 9.0))
    x = np.array([res.signals[f"state_{n}"][k] for n in full.state_names])
    r = [res.signals[n][k] for n in ("x_ref", "v_ref", "a_ref")]
    poles = flux_frame_poles(full, x, r, 0.0)
    active = poles[np.abs(poles) > 1e-6]
    assert np.all(active.real < 0.0)
    fast = active[np.abs(active) > 300.0]
    assert fast.size >= 6
    assert np.all(-fast.real / np.abs(fast) >= 0.4)
    # The one lightly damped pair is the coupling's torsional mode (motors + brake disc
    # against gearbox input + drum), at the two-inertia frequency of its stiffness; its
    # low damping is the coupling's (an assumed 25 N m s/rad), not the controller's.
    light = active[(-active.real / np.abs(active) < 0.4) & (active.imag > 0.0)]
    j1, j2 = shaft_inertia(full.plant), gear_side_inertia(full.plant)
    w_coupling = np.sqrt(full.plant.coupling.stiffness_Nm_per_rad * (1.0 / j1 + 1.0 / j2))
    coupling = light[np.argmin(np.abs(np.abs(light) - w_coupling))]
    assert abs(coupling) == pytest.approx(w_coupling, rel=0.05)
    # Everything else that is lightly damped is slow (the wire-payload mode: motionopt modes).
    others = light[light != coupling]
    assert np.all(np.abs(others) < 0.2 * w_coupling)
