"""The damage surrogate against exact rainflow + Goodman + Miner (metrics module)."""

from __future__ import annotations

import numpy as np
import pytest

from motionopt.errors import DataError, ParameterError
from motionopt.metrics.fatigue import fatigue_damage
from motionopt.optimize.surrogate import (
    SurrogateSettings,
    damage_surrogate,
    excursion_damage,
    half_cycle_damage,
)

B, SU, TN = 10.0 / 3.0, 3870.0, 968.0
ST = SurrogateSettings(B, SU, TN, 2.0, hoisting=True)


def _exact(x):
    return fatigue_damage(x, exponent=B, ultimate_torque_Nm=SU, rated_torque_Nm=TN).damage_miner


def _move(t, peak=250.0, trough=-200.0, static=1000.0):
    """Vibration-free move history: static, smooth rise to a peak, fall to a trough, back."""
    T = t[-1]
    up = np.sin(np.pi * t / (0.5 * T)) ** 2
    a = np.where(t < 0.5 * T, peak * up, trough * up)
    return static + a


def test_excursion_term_is_exact_for_a_vibration_free_move():
    t = np.linspace(0.0, 6.0, 6001)
    x = _move(t)
    sur = damage_surrogate(t, x, ST)
    assert sur.damage_excursion == pytest.approx(_exact(x), rel=1e-12)
    assert sur.damage_oscillation < 1e-3 * sur.damage


def test_lowering_order_is_exact_too():
    t = np.linspace(0.0, 6.0, 6001)
    x = _move(t, peak=-200.0, trough=250.0)
    st = SurrogateSettings(B, SU, TN, 2.0, hoisting=False)
    assert damage_surrogate(t, x, st).damage_excursion == pytest.approx(_exact(x), rel=1e-12)


def test_half_cycle_damage_is_goodman_miner_by_hand():
    # One full cycle 800 -> 1200: amplitude 200, mean 1000.
    expected = (200.0 / (1.0 - 1000.0 / SU) / TN) ** B
    assert half_cycle_damage(800.0, 1200.0, ST) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("amp, freq", [(30.0, 3.0), (80.0, 2.6), (10.0, 5.0)])
def test_oscillation_term_counts_sinusoid_cycles_like_rainflow(amp, freq):
    # Exact per cycle well above the high-pass corner (here 0.5 Hz, 5x below); the
    # excursion term counts the largest cycle once more (one of 26-50 cycles: <= 4 %).
    st = SurrogateSettings(B, SU, TN, 0.5)
    t = np.linspace(0.0, 10.0, 50001)
    x = 1000.0 + amp * np.sin(2 * np.pi * freq * t)
    assert damage_surrogate(t, x, st).damage == pytest.approx(_exact(x), rel=0.05)


def test_oscillation_near_the_corner_is_attenuated_by_the_filter_gain():
    # The second-order Butterworth passes |H| = f^2 / sqrt((f^2 - fc^2)^2 + 2 f^2 fc^2)
    # of the amplitude: the surrogate's known bias, D ~ |H|^b.
    fc, f = 2.0, 2.6
    gain = f**2 / np.sqrt((f**2 - fc**2) ** 2 + 2.0 * f**2 * fc**2)
    t = np.linspace(0.0, 10.0, 50001)
    x = 1000.0 + 50.0 * np.sin(2 * np.pi * f * t)
    assert damage_surrogate(t, x, ST).damage == pytest.approx(gain**B * _exact(x), rel=0.05)


def test_ring_down_on_a_move_is_close():
    t = np.linspace(0.0, 6.0, 12001)
    x = _move(t) + 40.0 * np.sin(2 * np.pi * 2.6 * t) * np.exp(-t / 2.0)
    assert damage_surrogate(t, x, ST).damage == pytest.approx(_exact(x), rel=0.10)


def test_surrogate_is_monotone_in_the_peak():
    lo = excursion_damage(1000.0, 1200.0, 800.0, 1000.0, ST)
    hi = excursion_damage(1000.0, 1250.0, 800.0, 1000.0, ST)
    deeper = excursion_damage(1000.0, 1200.0, 750.0, 1000.0, ST)
    assert hi > lo and deeper > lo


def test_bad_inputs_raise():
    with pytest.raises(DataError):
        damage_surrogate(np.arange(3.0), np.array([1.0, np.nan, 2.0]), ST)
    with pytest.raises(DataError):
        damage_surrogate(np.array([0.0, 0.0, 1.0]), np.ones(3), ST)
    with pytest.raises(ParameterError):
        SurrogateSettings(B, -1.0, TN, 2.0)


@pytest.mark.parametrize("highpass_hz, dt", [(0.5, 0.002), (3.0, 0.002), (1.0, 0.01)])
def test_filter_on_a_uniform_grid_is_lsim_with_first_order_hold(highpass_hz, dt):
    """The IIR form on a uniform grid against scipy's lsim (FOH), an independent
    implementation of the same exact discretisation; an uneven grid is refused."""
    from scipy.signal import lsim

    from motionopt.optimize.surrogate import highpass_matrices, highpass_states

    rng = np.random.default_rng(7)
    t = np.arange(2000) * dt
    u = 1500.0 + np.cumsum(rng.normal(size=t.size)) * 5.0 + 300.0 * np.sin(7.0 * t)
    f, g = highpass_matrices(highpass_hz)
    _, _, ref = lsim((f, g[:, None], np.eye(2), np.zeros((2, 1))), U=u, T=t,
                     X0=np.array([u[0], 0.0]), interp=True)
    got = highpass_states(t, u, highpass_hz)
    assert np.max(np.abs(got - ref)) <= 1e-9 * np.max(np.abs(ref))
    uneven = np.sort(np.concatenate([t, t[:-1] + 0.3 * dt]))
    with pytest.raises(DataError, match="uniform time grid"):
        highpass_states(uneven, np.interp(uneven, t, u), highpass_hz)


def test_low_pass_state_follows_a_ramp_without_lag():
    """z0 is the type-2 low-pass: on a torque ramp it settles onto the ramp itself (the
    high-pass s^2 / (s^2 + 2 zeta w s + w^2) of a ramp is zero in steady state)."""
    from motionopt.optimize.surrogate import highpass_states

    t = np.arange(0.0, 20.0, 0.002)
    u = 100.0 + 50.0 * t
    z = highpass_states(t, u, 1.0)
    assert abs(z[-1, 0] - u[-1]) <= 1e-6 * u[-1]
