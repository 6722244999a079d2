"""The assembled derivatives equal CasADi's own automatic differentiation of the NLP.

:mod:`motionopt.optimize.derivatives` builds IPOPT's Hessian of the Lagrangian, the
constraint Jacobian and the gradient by the chain rule from one point function's
derivatives (compiled) and a symbolic outer part. The oracle is CasADi's exact AD of
the same NLP written as one SX graph, at random points, multipliers and parameters.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from motionopt.optimize.api import reference_scales
from motionopt.optimize.collocation import MoveNLP
from motionopt.optimize.derivatives import PointSeparableNlp, derivative_functions
from motionopt.optimize.window import move_case


def _oracle(x, p, f, g):
    """CasADi's derivatives of the NLP ``(x, p, f, g)`` (SX)."""
    lam_f, lam_g = ca.SX.sym("lf"), ca.SX.sym("lg", g.shape[0])
    hess = ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, g), x)[0])
    return {"hess_lag": ca.Function("h", [x, p, lam_f, lam_g], [hess]),
            "jac_g": ca.Function("j", [x, p], [g, ca.jacobian(g, x)]),
            "grad_f": ca.Function("g", [x, p], [f, ca.gradient(f, x)])}


def _compare(ours, oracle, n_x, n_p, n_g, rng, x_of=None, trials=3):
    for _ in range(trials):
        x = rng.normal(size=n_x) if x_of is None else x_of(rng)
        p, lam_f, lam_g = rng.random(n_p), rng.random() + 0.5, rng.normal(size=n_g)
        h1 = ca.densify(ours["hess_lag"](x, p, lam_f, lam_g)).full()
        h2 = ca.densify(oracle["hess_lag"](x, p, lam_f, lam_g)).full()
        assert np.abs(h1 - h2).max() <= 1e-10 * max(np.abs(h2).max(), 1.0)
        assert np.abs(h2).max() > 0.0
        for key in ("jac_g", "grad_f"):
            v1, d1 = (ca.densify(a).full() for a in ours[key](x, p))
            v2, d2 = (ca.densify(a).full() for a in oracle[key](x, p))
            np.testing.assert_allclose(v1, v2, rtol=1e-12, atol=1e-12)
            assert np.abs(d1 - d2).max() <= 1e-10 * max(np.abs(d2).max(), 1.0)


def _toy(n_pts=5):
    """A point-separable NLP with every kind of coupling the collocation NLP has: a
    variable shared by all points (like the duration) multiplying their outputs, a
    variable spread over several points (like an interval's jerk), an affine, scaled
    map from ``x`` to the points' inputs, outputs squared and outputs inside a
    nonlinear function of ``x``, and a constant input that changes an output."""
    n_x = 1 + 2 * n_pts + 2
    x = ca.SX.sym("x", n_x)
    p = ca.SX.sym("p", 2)
    shared, spread = x[0], x[-2:]
    z = ca.reshape(x[1:1 + 2 * n_pts], 2, n_pts)
    v = ca.vertcat(1.5 * z + 0.2, ca.repmat(ca.horzcat(spread[0], spread[1]), 1,
                                             n_pts)[:, :n_pts] * 3.0)
    c = ca.DM(np.arange(n_pts) % 2).T
    vs, cs = ca.SX.sym("v", 3), ca.SX.sym("c")
    point = ca.Function("toy_point", [vs, cs], [ca.vertcat(
        ca.sin(vs[0]) * vs[1] + cs * vs[2] ** 2, ca.exp(0.3 * vs[1]) - vs[2],
        vs[0] * vs[1] * vs[2])])
    o = ca.SX.sym("o", 3, n_pts)
    g = ca.vertcat(ca.vec(z[:, 1:] - z[:, :-1] - shared * o[:2, 1:]),
                   ca.vec(o[2, :] ** 2 + ca.cos(shared) * o[0, :]))
    f = p[0] * shared ** 2 + p[1] * ca.sumsqr(o) + ca.sum2(ca.tanh(o[1, :] * x[1]))
    sub = ca.substitute([f, g], [o], [ca.horzcat(*[point(v[:, k], c[:, k])
                                                    for k in range(n_pts)])])
    sep = PointSeparableNlp(x=x, p=p, o=o, f=f, g=g, v=v, c=c, point=point)
    return sep, sub[0], sub[1]


@pytest.mark.parametrize("jit", ["0", "1"])
def test_a_toy_nlp(monkeypatch, jit):
    monkeypatch.setenv("MOTIONOPT_JIT", jit)
    sep, f, g = _toy()
    ours = derivative_functions(sep, name="toy")
    _compare(ours, _oracle(sep.x, sep.p, f, g), sep.x.shape[0], 2, g.shape[0],
             np.random.default_rng(3))


@pytest.mark.parametrize("pieces, split", [(0, 1), (2, 3)])
def test_the_move_nlp_of_the_second_machine(second_machine, pieces, split):
    # Also on a mesh refined at the ends (its intervals of unequal length and several
    # intervals to one reference jerk).
    problem = dataclasses.replace(
        second_machine, optimize=dataclasses.replace(
            second_machine.optimize, intervals=6, end_refinement_pieces=pieces,
            end_refinement_split=split))
    case = move_case(problem, 0)
    nlp = MoveNLP(problem, case, reference_scales(problem, case))
    x, p, f, g = (nlp._nlp[k] for k in "xpfg")
    ours = derivative_functions(nlp._separable, name="test_move")

    def x_of(rng):
        # Near the scaled states' O(1) range, durations positive.
        v = 0.3 * rng.normal(size=x.shape[0])
        lo, hi = nlp._layout["T"]
        v[lo:hi] = 1.0 + 0.2 * rng.random()
        return v

    _compare(ours, _oracle(x, p, f, g), x.shape[0], p.shape[0], g.shape[0],
             np.random.default_rng(4), x_of=x_of, trials=2)
