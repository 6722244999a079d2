"""Objective specifications and the Radau IIA coefficients."""

from __future__ import annotations

import math

import numpy as np
import pytest

from motionopt.errors import ParameterError
from motionopt.optimize.radau import differentiation_matrix, quadrature_weights, radau_scheme
from motionopt.optimize.spec import objective_spec


def test_single_objectives_have_unit_weights():
    assert objective_spec("time").weights == (1.0, 0.0, 0.0)
    assert objective_spec("damage", max_time_s=6.0).bounds() == (6.0, math.inf, math.inf)
    assert "T <= 6" in objective_spec("jerk", max_time_s=6.0).describe()


@pytest.mark.parametrize(
    "kwargs",
    [{"kind": "fast"}, {"kind": "weighted", "weights": (0.0, 0.0, 0.0)},
     {"kind": "weighted", "weights": (1.0, -1.0, 0.0)}, {"kind": "time", "max_damage": -1.0},
     {"kind": "time", "max_time_s": float("inf")}],
)
def test_bad_specs_raise(kwargs):
    kind = kwargs.pop("kind")
    with pytest.raises(ParameterError):
        objective_spec(kind, **kwargs)


def test_unmet_bounds_and_tightening():
    spec = objective_spec("time", max_jerk_energy=0.1, max_damage=0.02)
    assert spec.unmet_bounds(5.0, 0.1, 0.02) == {}
    assert spec.unmet_bounds(5.0, 0.1 * (1 + 1e-12), 0.02) == {}  # rounding, not excess
    over = spec.unmet_bounds(5.0, 0.103, float("nan"))
    assert over["max_jerk_energy"] == pytest.approx(0.03)
    assert over["max_damage"] == math.inf
    tight = spec.tightened({"max_damage": 0.05})
    assert tight.max_damage == pytest.approx(0.019)
    assert (tight.max_jerk_energy, tight.kind, tight.weights) == (0.1, "time", spec.weights)


@pytest.mark.parametrize("degree", [2, 3, 4, 5])
def test_radau_differentiates_polynomials_of_its_degree_exactly(degree):
    s = radau_scheme(degree)
    for k in range(degree + 1):
        x = s.tau**k
        dx = k * s.tau[1:] ** max(k - 1, 0) if k else np.zeros(degree)
        np.testing.assert_allclose(x @ s.c, dx, atol=1e-10)


@pytest.mark.parametrize("degree", [2, 3, 4])
def test_radau_quadrature_order(degree):
    s = radau_scheme(degree)
    for k in range(2 * degree - 1):  # exact up to degree 2d - 2
        assert np.dot(s.b, s.tau[1:] ** k) == pytest.approx(1.0 / (k + 1), abs=1e-12)
    assert s.tau[-1] == pytest.approx(1.0)  # stiffly accurate


def test_collocation_of_a_stiff_linear_ode_converges_to_the_exact_solution():
    # x' = -lam (x - cos t): with lam h >> 1 Radau stays stable (L-stable) and accurate.
    lam, t_end = 1000.0, 2.0
    for n, tol in ((20, 2e-3), (80, 2e-4)):
        s = radau_scheme(3)
        dm = differentiation_matrix(s, n)
        h = t_end / n
        t = np.concatenate([[0.0], (np.arange(n)[:, None] + s.tau[1:][None, :]).ravel() * h])
        # Linear system: X_all @ dm = h f(X) with X_0 = 1 fixed.
        a = dm[1:, :].T - np.diag(np.full(n * 3, -h * lam))
        rhs = -dm[0, :] * 1.0 + h * lam * np.cos(t[1:])
        x = np.linalg.solve(a, rhs)
        # Exact solution of the linear ODE.
        c = lam / (lam**2 + 1.0)
        exact = (lam * c * np.cos(t) + c * np.sin(t)
                 + (1.0 - lam * c) * np.exp(-lam * t))
        assert np.max(np.abs(x[-1] - exact[-1])) < tol
    assert quadrature_weights(s, 2).shape == (6,)


def test_bad_degree_raises():
    with pytest.raises(ParameterError):
        radau_scheme(0)
