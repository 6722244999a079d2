"""The friction regularisation does not decide the results.

The motors', the gearbox's and the guides' Coulomb friction are smoothed over a speed
(velocity, torque) width; below it a smoothed Coulomb friction is a viscous damper of
``F_c / width``, which near standstill can dominate the ring-down. At the plant's
widths the results must be those of the friction, not of the widths: halving or
doubling every width changes the residual vibration at the end of a move (what the
end-of-move verdict compares with its limit) and the move's fatigue damage by < 1 %.

Both machines pass since the gear friction sticks (``Smoothing.gear_stiction``, the
Karnopp-type stick term of :func:`motionopt.plant.drivetrain.gear_loss`). Without it a
stopped, loaded gearbox crept through the regularisation's damper, releasing the torque
static friction holds with the time constant ``C / (width k)`` (2.6 s on the small test
hoist, 0.65 s in the case study); the small hoist's friction band is of the size of its
load cycles, so the end of the move's last half cycle moved with the width and its
damage by 6-9 % (measured 2026-12-24; that dependence was the regularisation's, not the
integrator's: with rtol 1e-7 and 1e-8 the damage at each width moved by < 0.05 %).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from motionopt.metrics.fatigue import evaluate_fatigue
from motionopt.plant.drivetrain import PLANT_SMOOTHING, wire_stiffness
from motionopt.plant.model import build_model
from motionopt.plant.simulate import evaluate_outputs, space_vector_pairs
from motionopt.profiles.laws import LAW_NAMES

from .conftest import integrate_one_move

FACTORS = (0.5, 2.0)


def scaled_smoothing(factor: float):
    s = PLANT_SMOOTHING
    return dataclasses.replace(s, speed_rad_s=factor * s.speed_rad_s,
                               velocity_m_s=factor * s.velocity_m_s,
                               torque_Nm=factor * s.torque_Nm)


def oscillation_energy(plant, x, wire_e, v):
    """``1/2 m v^2 + 1/2 k_w (e - e_static)^2`` of the wire-payload mode [J]."""
    k_w = wire_stiffness(plant, plant.wire.paid_out_length_m(x))
    p = plant.payload
    e_s = p.mass_kg * p.gravity_m_s2 / (plant.wire.falls * k_w)
    return 0.5 * p.mass_kg * v**2 + 0.5 * k_w * (wire_e - e_s) ** 2


def run(problem, law, factor, kind="reduced"):
    """One move of the problem's duty cycle and its ring-down, at scaled widths:
    (residual vibration energy at t = T [J], at T + 0.3 s [J], Miner damage [-])."""
    move = problem.duty_cycle.moves[0]
    pm = build_model(problem.plant, kind, scaled_smoothing(factor))
    cycle, raw = integrate_one_move(problem, law, pm, 2.0)
    assert kind == "reduced" or space_vector_pairs(pm)
    t = raw.t[raw.keep]
    s = evaluate_outputs(pm, cycle, t, raw.x[:, raw.keep], raw.brake[raw.keep],
                         raw.drive[raw.keep])
    energies = []
    for t_end in (0.5 + move.duration_s, 0.8 + move.duration_s):
        k = int(np.searchsorted(t, t_end))
        energies.append(float(oscillation_energy(problem.plant, s["position_m"][k],
                                                 s["state_wire_e"][k], s["velocity_m_s"][k])))
    damage = evaluate_fatigue(problem, s["torque_gearbox_input_Nm"]).damage_miner
    return energies[0], energies[1], damage


def energy_scale(problem) -> float:
    """What a change of the residual energy is measured against [J]: its limit (the
    verdict compares the energy with it) or, without one, the kinetic energy of the
    payload at 1 cm/s."""
    if problem.optimize is not None:
        return problem.optimize.residual_vibration_energy_J
    return 0.5 * problem.plant.payload.mass_kg * 0.01**2


@pytest.mark.parametrize("law", LAW_NAMES)
def test_results_do_not_depend_on_the_smoothing_width(machine, law):
    problem, _ = machine
    base = run(problem, law, 1.0)
    scale = energy_scale(problem)
    for factor in FACTORS:
        other = run(problem, law, factor)
        for e_base, e_other in zip(base[:2], other[:2], strict=True):
            assert abs(e_other - e_base) < 0.01 * max(e_base, scale), (factor, e_base, e_other)
            assert (e_other <= scale) == (e_base <= scale)  # the verdict itself


@pytest.mark.parametrize("law", LAW_NAMES)
def test_damage_does_not_depend_on_the_smoothing_width(machine, law):
    problem, _ = machine
    base = run(problem, law, 1.0)
    for factor in FACTORS:
        assert run(problem, law, factor)[2] == pytest.approx(base[2], rel=0.01), factor


def test_full_model_agrees(problem):
    # The same on the full model for the law with the most residual vibration.
    base = run(problem, "constant_acceleration", 1.0, "full")
    for factor in FACTORS:
        other = run(problem, "constant_acceleration", factor, "full")
        assert other[1] == pytest.approx(base[1], rel=0.01)
        assert other[2] == pytest.approx(base[2], rel=0.01)
