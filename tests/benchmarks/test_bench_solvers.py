"""Benchmark: the move NLP under IPOPT (MUMPS) and under fatrop, in one run.

Run with ``pytest -m bench tests/benchmarks/test_bench_solvers.py`` (or ``motionopt
bench``); the figures go to ``results/benchmarks/solvers.json``.

Why: an IPOPT iteration of the move NLP costs 25-30 ms, most of it MUMPS's sparse LDL^T
of a KKT matrix without dense structure, and that cost is what keeps a cold time
optimum and a warm front point above their speed targets (README, "How long, and how
good"). fatrop (bundled with CasADi) factorises an optimal-control problem's KKT stage
by stage (a Riccati recursion); it needs the NLP's variables and constraints in stage
order. This benchmark reorders the same NLP so (each collocation interval a stage:
state = the interval's start point, the counted torque there and copies of T, peak and
trough; controls = the interval's points, torques and jerk), solves the cold time
optimum from the same start with both solvers, and records iterations, wall time and
fatrop's time per search direction. It measures a design question; it is not a
product path.
"""

from __future__ import annotations

import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from motionopt.fileio import atomic_write_text, dumps_json
from motionopt.optimize.api import law_guesses, move_case, move_nlp
from motionopt.optimize.collocation import _NZ, REGULARISATION
from motionopt.optimize.derivatives import PointSeparableNlp, derivative_functions
from motionopt.optimize.spec import objective_spec
from motionopt.problem import load_problem

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "results" / "benchmarks" / "solvers.json"
#: Iterations either solver may take (IPOPT's cold limit in the product).
MAX_ITER = 300


def _staged(nlp):
    """The move NLP in fatrop's stage order.

    Returns ``(PointSeparableNlp, nlp dict, structure, src, gmap)``: ``src[i]`` is the
    original variable the stage-ordered variable ``i`` copies, ``gmap[j]`` the original
    constraint row of row ``j`` (-1: a gap-closing row, 0 = 0 at a feasible point).
    """
    sep, lay = nlp._separable, nlp._layout
    n_move, n_int, deg = nlp.n_move, nlp.n_int, nlp.scheme.degree
    n_x = sep.x.shape[0]

    def i_z(r, c):
        return lay["Z"][0] + r + _NZ * c

    def i_tq(c):
        return lay["torque"][0] + c

    i_pk, i_tr = lay["peak"][0], lay["trough"][0]
    y, src, state_of, canon, nx, nu = [], [], [], {}, [], []

    def new(name, orig):
        y.append(ca.SX.sym(name))
        src.append(orig)
        return y[-1]

    for k in range(n_int + 1):
        n0, st = len(y), {}
        if k > 0:  # the interval's start: the previous interval's last point
            c = k * deg - 1
            for r in range(_NZ):
                st[i_z(r, c)] = new(f"xz{k}_{r}", i_z(r, c))
            st[i_tq(c)] = new(f"xtq{k}", i_tq(c))
        i_t = lay["T"][0] + min(k, n_move - 1)
        st["T"] = st[i_t] = new(f"xT{k}", i_t)
        st[i_pk], st[i_tr] = new(f"xpk{k}", i_pk), new(f"xtr{k}", i_tr)
        nx.append(len(y) - n0)
        n1 = len(y)
        if k < n_int:
            for c in range(k * deg, (k + 1) * deg):
                for r in range(_NZ):
                    canon[i_z(r, c)] = new(f"z{c}_{r}", i_z(r, c))
            if k < n_move:
                canon[lay["jerk"][0] + k] = new(f"j{k}", lay["jerk"][0] + k)
            for c in range(k * deg, (k + 1) * deg):
                canon[i_tq(c)] = new(f"tq{c}", i_tq(c))
        nu.append(len(y) - n1)
        state_of.append(st)
    for k in range(n_move):
        canon[lay["T"][0] + k] = state_of[k][lay["T"][0] + k]
    canon[i_pk], canon[i_tr] = state_of[n_int - 1][i_pk], state_of[n_int - 1][i_tr]
    assert len(canon) == n_x
    orig = ca.vertcat(*[sep.x[i] for i in range(n_x)])

    def local(expr, stage):
        """``expr`` of the original variables in those of ``stage`` (None: canonical)."""
        m = dict(canon)
        if stage is not None:
            m |= {k: v for k, v in state_of[stage].items() if k != "T"}
        return ca.substitute(expr, orig, ca.vertcat(*[m[i] for i in range(n_x)]))

    def stage_of_column(j):
        for key, per in (("Z", _NZ * deg), ("torque", deg), ("jerk", 1), ("T", 1)):
            a, e = lay[key]
            if a <= j < e:
                return (j - a) // per
        return 0

    jac = ca.jacobian(nlp._nlp["g"], sep.x).sparsity().T
    colind, row = jac.colind(), jac.row()
    skip = range(*nlp._blocks["equal_steps"])  # now the T copies' gap-closing rows
    rows = [[] for _ in range(n_int + 1)]
    for r in range(sep.g.shape[0]):
        if r not in skip:
            rows[max([stage_of_column(j) for j in row[colind[r]:colind[r + 1]]] + [0])].append(r)
    g, gmap, ng = [], [], []
    for k in range(n_int + 1):
        if k < n_int:
            st = state_of[k]
            for key, v in state_of[k + 1].items():
                if key == "T":
                    continue
                if key in (i_pk, i_tr):
                    prev = st[key]
                elif lay["T"][0] <= key < lay["T"][1]:
                    prev = st["T"]
                else:
                    prev = canon[key]
                g.append(v - prev)
                gmap.append(-1)
        if rows[k]:
            g.append(local(sep.g[rows[k]], k))
            gmap += rows[k]
        ng.append(len(rows[k]))
    Y, G = ca.vertcat(*y), ca.vertcat(*g)
    f, v = local(sep.f, None), local(sep.v, None)
    staged = PointSeparableNlp(x=Y, p=sep.p, o=sep.o, f=f, g=G, v=v, c=sep.c,
                               point=sep.point)
    fx, gx = ca.substitute([f, G], [sep.o], [sep.point.map(nlp.n_pts)(v, sep.c)])
    structure = {"N": n_int, "nx": nx, "nu": nu, "ng": ng}
    return staged, {"x": Y, "p": sep.p, "f": fx, "g": gx}, structure, np.array(src), \
        np.array(gmap)


def _fatrop_functions(staged):
    """The assembled derivatives in the form fatrop's interface asks for (its
    ``nlp_grad_f`` without f, an ``nlp_hess_l`` with the Lagrangian's gradient and the
    full symmetric Hessian)."""
    d = derivative_functions(staged, name="staged")
    n_x, n_g = staged.x.shape[0], staged.g.shape[0]
    x, p = ca.MX.sym("x", n_x), ca.MX.sym("p", staged.p.shape[0])
    lf, lg = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", n_g)
    _, jg = d["jac_g"](x, p)
    _, gf = d["grad_f"](x, p)
    hu = d["hess_lag"](x, p, lf, lg)
    return {
        "nlp_hess_l": ca.Function("nlp_hess_l", [x, p, lf, lg],
                                  [lf * gf + ca.mtimes(jg.T, lg),
                                   hu + hu.T - ca.diag(ca.diag(hu))],
                                  ["x", "p", "lam_f", "lam_g"],
                                  ["grad_gamma_x", "hess_gamma_x_x"]),
        "nlp_jac_g": d["jac_g"],
        "nlp_grad_f": ca.Function("nlp_grad_f", [x, p], [gf], ["x", "p"], ["grad_f_x"]),
    }


@pytest.mark.bench
def test_ipopt_against_fatrop_on_the_cold_time_optimum():
    problem = load_problem(ROOT / "problems" / "vpr_gripper_arm.toml")
    case = move_case(problem)
    nlp = move_nlp(problem)
    nlp.prepare(warm=False)
    spec = objective_spec("time")
    start = law_guesses(problem, case, nlp.n_move, 1.2 * case.reference_duration_s)[0][1]

    t0 = time.perf_counter()
    staged, staged_nlp, structure, src, gmap = _staged(nlp)
    fatrop = ca.nlpsol("move_fatrop", "fatrop", staged_nlp, {
        "structure_detection": "manual", **structure, "print_time": False,
        "cache": _fatrop_functions(staged),
        "fatrop": {"tol": 1e-6, "max_iter": MAX_ITER, "print_level": 0}})
    build = time.perf_counter() - t0

    lbx, ubx, lbg, ubg = nlp.bounds(spec)
    x0 = np.clip(nlp.initial_point(start), lbx, ubx)
    inside = gmap >= 0
    t0 = time.perf_counter()
    res = fatrop(x0=x0[src], p=[*spec.weights, REGULARISATION], lbx=lbx[src], ubx=ubx[src],
                 lbg=np.where(inside, lbg[np.maximum(gmap, 0)], 0.0),
                 ubg=np.where(inside, ubg[np.maximum(gmap, 0)], 0.0))
    wall = time.perf_counter() - t0
    stats = fatrop.stats()
    its = int(stats["iter_count"])
    t_first = float(np.asarray(res["x"]).ravel()[list(src).index(nlp._layout["T"][0])])

    ipopt = nlp.solve(spec, start)
    figures = {
        "problem": problem.name,
        "objective": "min time, cold start from the first law guess, no back-off",
        "stages": {"N": structure["N"], "nx_max": max(structure["nx"]),
                   "nu_max": max(structure["nu"]), "ng_max": max(structure["ng"])},
        "ipopt": {"status": ipopt.status, "iterations": ipopt.iterations,
                  "wall_time_s": ipopt.solve_time_s,
                  "move_duration_s": ipopt.move_duration_s,
                  "per_iteration_s": ipopt.solve_time_s / max(ipopt.iterations, 1)},
        "fatrop": {"return_status": str(stats.get("return_status")),
                   "success": bool(stats.get("success")), "iterations": its,
                   "wall_time_s": wall, "build_s": build,
                   "move_duration_s": t_first * nlp.t_scale,
                   "search_direction_s_per_iteration":
                       float(stats["fatrop"]["compute_sd_time"]) / max(its, 1),
                   "per_iteration_s": wall / max(its, 1)},
    }
    figures["fatrop_over_ipopt_per_iteration"] = (figures["fatrop"]["per_iteration_s"]
                                                  / figures["ipopt"]["per_iteration_s"])
    atomic_write_text(RESULTS, dumps_json(figures) + "\n")
    assert ipopt.success
