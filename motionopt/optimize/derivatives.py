"""Exact derivatives of a collocation NLP from its per-point function, compiled.

A collocation NLP is nonlinear in two ways: one function ``phi`` of each collocation
point's own variables (the model's right-hand side and outputs, the same Function at
every point), and a cheap *outer* part that combines the points' outputs ``O`` with the
other variables (the collocation equations ``D Z - h phi``, the epigraph, the
quadratures, the objective). CasADi's exact Hessian of the whole SX graph treats the
``n`` copies of ``phi`` as one expression of ~2.4e6 instructions, interpreted on every
call and generated afresh (seconds) for every NLP.

Here the derivatives are assembled by the chain rule instead. With the outer Lagrangian
``Lambda(x, O) = lam_f f(x, O) + lam_g' g(x, O)``, ``O_k = phi(v_k(x))`` and ``v_k``
linear in ``x``::

    grad^2 L = d^2/dx^2 Lambda(x, O + J (v(x) - v(xb)))  +  sum_k A_k' H_k A_k,
    H_k = grad^2_v (mu_k' phi)(v_k),   mu = dLambda/dO,   J_k = dphi/dv (v_k),

both at ``x = xb`` (the first term: the outer's own Hessian, its cross terms with the
points' Jacobians and their Gauss-Newton product; exact because ``O + J (v - vb)`` is
linear in ``x``). ``phi``'s Jacobian and ``mu``-weighted Hessian are one small Function
each, mapped over the points and compiled (:mod:`motionopt.plant.compiled`; the
interpreted Functions without a compiler). The outer part is differentiated
symbolically once; it is small. The constraint Jacobian and the gradient follow in the
same way at first order.

Measured on the case study (195 points, 16 differentiated inputs a point): the points'
Hessians take 1.8 ms compiled against 17 ms interpreted, their Jacobians 0.75 ms
against 5.2 ms.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca

from motionopt.plant.compiled import compiled_many

__all__ = ["PointSeparableNlp", "derivative_functions"]


@dataclass(frozen=True)
class PointSeparableNlp:
    """An NLP written as an outer SX expression of the points' outputs.

    Attributes
    ----------
    x, p : casadi.SX
        Decision variables and parameters (symbols, column vectors).
    o : casadi.SX
        Symbols of the points' outputs, ``(n_o, n_pts)``: column ``k`` stands for
        ``point(v[:, k], c[:, k])``.
    f, g : casadi.SX
        Objective and constraints as expressions of ``x``, ``p`` and ``o``.
    v : casadi.SX
        The points' differentiated inputs, ``(n_v, n_pts)``, each an expression of
        ``x`` that is linear (affine) in it.
    c : casadi.DM
        The points' constant inputs, ``(n_c, n_pts)``.
    point : casadi.Function
        ``(v_k, c_k) -> o_k``, SX.
    """

    x: Any
    p: Any
    o: Any
    f: Any
    g: Any
    v: Any
    c: Any
    point: ca.Function


def derivative_functions(nlp: PointSeparableNlp, *, name: str = "nlp") -> dict[str, ca.Function]:
    """``hess_lag``, ``jac_g`` and ``grad_f`` Functions for :func:`casadi.nlpsol`.

    Parameters
    ----------
    nlp : PointSeparableNlp
    name : str
        Prefix of the compiled Functions' names (C identifiers).

    Returns
    -------
    dict
        ``{"hess_lag": (x, p, lam_f, lam_g) -> triu Hessian of the Lagrangian,
        "jac_g": (x, p) -> (g, dg/dx), "grad_f": (x, p) -> (f, df/dx)}``, exact.
    """
    x, p, o, v = nlp.x, nlp.p, nlp.o, nlp.v
    n_o, n_pts = o.shape
    n_v, n_c = v.shape[0], nlp.c.shape[0]

    # The point's derivatives: outputs with Jacobian, and the mu-weighted Hessian.
    vs, cs, mu_s = ca.SX.sym("v", n_v), ca.SX.sym("c", n_c), ca.SX.sym("mu", n_o)
    o_pt = nlp.point(vs, cs)
    jac_pt = ca.jacobian(o_pt, vs)
    hess_pt = ca.triu(ca.hessian(ca.dot(mu_s, o_pt), vs)[0])
    sp_j, sp_h = jac_pt.sparsity(), hess_pt.sparsity()
    pj = ca.Function(f"{name}_point_jac", [vs, cs], [o_pt, _nonzeros(jac_pt)])
    ph = ca.Function(f"{name}_point_hess", [vs, cs, mu_s], [_nonzeros(hess_pt)])
    pj_map, ph_map = compiled_many([pj.map(n_pts, "serial"), ph.map(n_pts, "serial")])

    # The outer part, with the points' outputs linearised about xb.
    xb = ca.SX.sym("xb", x.shape[0])
    jn = ca.SX.sym("jn", sp_j.nnz(), n_pts)
    hn = ca.SX.sym("hn", sp_h.nnz(), n_pts)
    dv = v - ca.substitute(v, x, xb)
    cols, quad = [], 0
    for k in range(n_pts):
        cols.append(o[:, k] + ca.mtimes(ca.SX(sp_j, jn[:, k]), dv[:, k]))
        h_up = ca.SX(sp_h, hn[:, k])
        h_k = h_up + h_up.T - ca.diag(ca.diag(h_up))
        quad += 0.5 * ca.bilin(h_k, dv[:, k], dv[:, k])
    o_lin = ca.horzcat(*cols)
    f_lin, g_lin = (ca.substitute([e], [o], [o_lin])[0] for e in (nlp.f, nlp.g))
    lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", nlp.g.shape[0])
    lag = lam_f * f_lin + ca.dot(lam_g, g_lin) + quad
    hess = ca.triu(ca.hessian(lag, x)[0])
    jac_g, grad_f = ca.jacobian(g_lin, x), ca.gradient(f_lin, x)
    at = ca.substitute([hess, jac_g, grad_f], [xb], [x])
    lam_outer = lam_f * nlp.f + ca.dot(lam_g, nlp.g)
    outer = {
        "hess": ca.Function(f"{name}_outer_hess", [x, p, lam_f, lam_g, o, jn, hn], [at[0]]),
        "mu": ca.Function(f"{name}_outer_mu", [x, p, lam_f, lam_g, o],
                          [ca.gradient(lam_outer, o)]),
        "jac_g": ca.Function(f"{name}_outer_jac_g", [x, p, o, jn], [nlp.g, at[1]]),
        "grad_f": ca.Function(f"{name}_outer_grad_f", [x, p, o, jn], [nlp.f, at[2]]),
    }
    inputs = ca.Function(f"{name}_point_inputs", [x], [v])

    # The nlpsol Functions, MX: the points' maps between the outer's pieces.
    xm, pm = ca.MX.sym("x", x.shape[0]), ca.MX.sym("p", p.shape[0])
    lfm, lgm = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", nlp.g.shape[0])
    vm, cm = inputs(xm), ca.DM(nlp.c)
    om, jm = pj_map(vm, cm)
    mum = outer["mu"](xm, pm, lfm, lgm, om)
    hm = ph_map(vm, cm, mum)
    return {
        "hess_lag": ca.Function("nlp_hess_l", [xm, pm, lfm, lgm],
                                [outer["hess"](xm, pm, lfm, lgm, om, jm, hm)],
                                ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]),
        "jac_g": ca.Function("nlp_jac_g", [xm, pm], list(outer["jac_g"](xm, pm, om, jm)),
                             ["x", "p"], ["g", "jac_g_x"]),
        "grad_f": ca.Function("nlp_grad_f", [xm, pm], list(outer["grad_f"](xm, pm, om, jm)),
                              ["x", "p"], ["f", "grad_f_x"]),
    }


def _nonzeros(m: Any) -> Any:
    """The structural non-zeros of an SX matrix as a column (column-major order, that of
    ``casadi.SX(sparsity, nonzeros)``)."""
    return ca.vertcat(*m.nonzeros()) if m.nnz() else ca.SX(0, 1)
