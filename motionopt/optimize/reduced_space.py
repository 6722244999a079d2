"""Reduced-space solution of the collocation NLP: Newton on the states, SQP on the design.

The collocation equations of :class:`~motionopt.optimize.collocation.MoveCollocation`
(Radau IIA on the plant, the surrogate's high-pass filter and the running sums) define
the collocated trajectory ``w(u)`` of every design ``u = (T, r, f, s, c, M, m)`` (the
family parameters and the surrogate's epigraph torques) uniquely: they are an implicit
Radau integration of a stable closed loop. So instead of handing IPOPT the whole
simultaneous NLP (states free, equations as constraints; it stalls on this model, see
the module docs of ``collocation``), the equations are solved at each design by Newton's
method with the exact sparse Jacobian (started as a chord iteration on the previous
design's LU while that contracts fast; on the case study a design still costs 3-4 LUs
on average, one of them at the solution for the sensitivities), and the design is
optimised by SLSQP with exact gradients from the implicit-function theorem,

    dw/du = -(dG/dw)^-1 dG/du,     dF/du = F_u + F_w dw/du,

one sparse LU per design and seven back-substitutions. Objective, path limits, end
conditions and epsilon bounds are the NLP's own rows (same scaling), so an optimum of
this reduced problem is a KKT point of the simultaneous one. Every iterate is a
consistent trajectory of the plant, which is what makes it robust where the
simultaneous solve is not.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import scipy.optimize as so
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from motionopt.errors import ParameterError, SolverError
from motionopt.optimize.collocation import (
    EQUATION_BLOCKS,
    CollocationSolution,
    MoveCollocation,
)
from motionopt.optimize.spec import ObjectiveSpec

__all__ = ["ReducedSpaceSolver", "StateSolveError"]

#: Newton tolerance on the scaled collocation residual (max norm).
_NEWTON_TOL = 1e-9
_NEWTON_MAX_ITER = 25
#: Where a fresh Newton step can no longer descend, a residual below this is rounding
#: error, not a failure (the equations' scaled terms are O(1e4) early in a solve).
_NEWTON_FLOOR = 1e-7
#: A chord step (an LU from an earlier point) that does not cut the residual by this
#: factor turns the solve into Newton (a new LU at every iterate); so does the
#: :data:`_CHORD_STEPS`-th chord step (a linear rate must not use up the iterations).
_CHORD_RATE = 0.25
_CHORD_STEPS = 6


#: Positions of the rise and fall fractions in the design ``u``.
_R, _F = 1, 2


class StateSolveError(SolverError):
    """The collocation equations have no solution found near a design."""


@dataclass
class _Point:
    x: np.ndarray
    f: float
    g: np.ndarray
    df: np.ndarray
    dg: np.ndarray


class _BufferedFunction:
    """A CasADi Function evaluated into preallocated arrays (no DM round trip).

    Outputs are the nonzeros of each output, copied.
    """

    def __init__(self, fun: ca.Function) -> None:
        self.fun = fun
        self._buf, self._run = fun.buffer()
        self._args = [np.zeros(fun.nnz_in(i)) for i in range(fun.n_in())]
        self._res = [np.zeros(fun.nnz_out(i)) for i in range(fun.n_out())]
        for i, a in enumerate(self._args):
            self._buf.set_arg(i, memoryview(a))
        for i, r in enumerate(self._res):
            self._buf.set_res(i, memoryview(r))

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        for buf, value in zip(self._args, args, strict=True):
            buf[:] = value
        self._run()
        return [r.copy() for r in self._res]


class _ColumnSplit:
    """Split the nonzeros of a CCS Jacobian into its state columns (sparse, for the LU)
    and its design columns (dense, for the sensitivities); both column sets ascending."""

    def __init__(self, sparsity: ca.Sparsity, iu: np.ndarray, iw: np.ndarray) -> None:
        if not (np.all(np.diff(iu) > 0) and np.all(np.diff(iw) > 0)):
            raise ParameterError("column split: design and state columns must be ascending")
        colind, rows = (np.asarray(v, dtype=np.int64) for v in sparsity.get_ccs())
        self.shape = (sparsity.size1(), sparsity.size2())
        col_of = np.repeat(np.arange(self.shape[1]), np.diff(colind))
        self._w = np.isin(col_of, iw)
        self._w_rows = rows[self._w]
        self._w_ptr = np.concatenate([[0], np.cumsum(np.diff(colind)[iw])])
        self._nw = len(iw)
        u_mask = np.isin(col_of, iu)
        self._u_idx = np.flatnonzero(u_mask)
        self._u_rows = rows[u_mask]
        self._u_cols = np.searchsorted(iu, col_of[u_mask])
        self._nu = len(iu)

    def states(self, nz: np.ndarray) -> sp.csc_matrix:
        """The state columns as a CSC matrix."""
        return sp.csc_matrix((nz[self._w], self._w_rows, self._w_ptr),
                             shape=(self.shape[0], self._nw))

    def design(self, nz: np.ndarray) -> np.ndarray:
        """The design columns as a dense matrix."""
        out = np.zeros((self.shape[0], self._nu))
        out[self._u_rows, self._u_cols] = nz[self._u_idx]
        return out


class ReducedSpaceSolver:
    """Solve a :class:`MoveCollocation` in the design space (see the module docs).

    Parameters
    ----------
    nlp : MoveCollocation
    """

    def __init__(self, nlp: MoveCollocation) -> None:
        self.nlp = nlp
        sl = nlp.variable_slices()
        n = sl[list(sl)[-1]].stop
        rng = np.arange(n)
        self.iu = np.concatenate([rng[sl["q"]], rng[sl["peak"]], rng[sl["trough"]]])
        self.iw = np.concatenate([rng[sl[k]] for k in ("z", "zf", "cum_j", "cum_o")])
        lbx, ubx, lbg, ubg = nlp.bounds
        names = np.empty(len(lbg), dtype=object)
        for name, a, b in nlp.blocks:
            names[a:b] = name
        is_eq = np.isin(names, list(EQUATION_BLOCKS))
        self.eq, self.ineq = np.flatnonzero(is_eq), np.flatnonzero(~is_eq)
        self.lbu, self.ubu = lbx[self.iu], ubx[self.iu]
        self._lo_all, self._hi_all = lbg[self.ineq], ubg[self.ineq]
        self._row_names = names[self.ineq]
        # One ">= 0" row per finite side of every inequality row.
        self._lo_rows = np.flatnonzero(np.isfinite(self._lo_all))
        self._hi_rows = np.flatnonzero(np.isfinite(self._hi_all))
        x = ca.SX.sym("x", n)
        p = ca.SX.sym("p", nlp.objective_and_constraints().size1_in(1))
        f, g = nlp.objective_and_constraints()(x, p)
        geq = g[self.eq.tolist()]
        jac_eq = ca.jacobian(geq, x)
        self._res = _BufferedFunction(ca.Function("res", [x, p], [geq]))
        self._jac = _BufferedFunction(ca.Function("res_jac", [x, p], [jac_eq]))
        self._jac_split = _ColumnSplit(jac_eq.sparsity(), self.iu, self.iw)
        gin = g[self.ineq.tolist()]
        jac_in = ca.jacobian(gin, x)
        self._outer = _BufferedFunction(
            ca.Function("outer", [x, p], [f, gin, ca.densify(ca.gradient(f, x)), jac_in]))
        self._outer_split = _ColumnSplit(jac_in.sparsity(), self.iu, self.iw)
        self._warm: np.ndarray | None = None
        self._dwdu: np.ndarray | None = None
        self._lu: Any = None
        self.factorizations = 0

    # ------------------------------------------------------------------ states

    def _factor(self, x: np.ndarray, pval: np.ndarray) -> tuple[Any, np.ndarray]:
        """LU of ``dG/dw`` at ``x`` and the dense ``dG/du``."""
        (nz,) = self._jac(x, pval)
        self.factorizations += 1
        return spla.splu(self._jac_split.states(nz)), self._jac_split.design(nz)

    def _residual(self, x: np.ndarray, pval: np.ndarray) -> np.ndarray:
        return self._res(x, pval)[0]

    def solve_states(self, u: np.ndarray, x_start: np.ndarray, pval: np.ndarray,
                     lu: Any = None) -> tuple[np.ndarray, Any, np.ndarray]:
        """The consistent flat point of design ``u``, by damped Newton from ``x_start``.

        Parameters
        ----------
        lu : SuperLU, optional
            Factors of ``dG/dw`` at a nearby point: the iteration starts as a chord
            method on them and turns to Newton once a step contracts too little or
            needs damping.

        Returns
        -------
        (ndarray, SuperLU, ndarray)
            The point, the LU factors of ``dG/dw`` there and ``dG/du`` there (the
            sensitivities' right-hand sides).

        Raises
        ------
        StateSolveError
            No convergence (a design far outside what the grid can represent).
        """
        x = x_start.copy()
        x[self.iu] = u
        r = self._residual(x, pval)
        history: list[float] = []
        # Chord steps while they contract fast and need no damping; after that, Newton
        # (a new LU at every iterate) for the rest of the solve: the chord is only a
        # shortcut near a solution, never a search far from one.
        newton, fresh = lu is None, False
        for _ in range(_NEWTON_MAX_ITER):
            history.append(float(np.max(np.abs(r))))
            if not np.all(np.isfinite(r)):
                break
            if history[-1] < _NEWTON_TOL:
                lu, dgdu = self._factor(x, pval)
                return x, lu, dgdu
            if (len(history) > 1 and history[-1] > _CHORD_RATE * history[-2]) or \
                    len(history) > _CHORD_STEPS:
                newton = True
            if newton and not fresh:
                lu, _ = self._factor(x, pval)
                fresh = True
            dw = lu.solve(-r)
            merit = float(r @ r)
            step = 1.0
            # Backtracking on the squared residual (Newton's direction descends it).
            while step > 1e-3:
                trial = x.copy()
                trial[self.iw] += step * dw
                rt = self._residual(trial, pval)
                if np.all(np.isfinite(rt)) and float(rt @ rt) <= (1.0 - 1e-4 * step) * merit:
                    break
                step *= 0.5
            else:
                if fresh and history[-1] < _NEWTON_FLOOR:
                    lu, dgdu = self._factor(x, pval)
                    return x, lu, dgdu
                if fresh:
                    break
                # A stale LU's direction need not descend: Newton from here.
                newton = True
                history.pop()
                continue
            newton = newton or step < 1.0
            x, r, fresh = trial, rt, False
        raise StateSolveError(
            f"collocation equations did not converge at design {np.round(u[:5], 6)} "
            f"(residual {', '.join(f'{v:.2g}' for v in history)})")

    def _states_with_continuation(self, u: np.ndarray, pval: np.ndarray
                                  ) -> tuple[np.ndarray, Any, np.ndarray]:
        base = self._warm
        u0 = base[self.iu].copy()
        lu0 = self._lu

        def predict(target: np.ndarray) -> np.ndarray:
            # Tangent predictor: the last point moved along dw/du.
            x = base.copy()
            if self._dwdu is not None:
                x[self.iw] += self._dwdu @ (target - u0)
            return x

        # Adaptive continuation from the last converged design: a step that fails is
        # halved, one that succeeds is doubled; the tangent predictor at every step.
        origin = u0.copy()
        done, frac, x = 0.0, 1.0, base
        while done < 1.0:
            frac = min(frac, 1.0 - done)
            target = origin + (done + frac) * (u - origin)
            try:
                x, lu, dgdu = self.solve_states(target, predict(target), pval, lu0)
            except StateSolveError as exc:
                frac *= 0.5
                if frac < 1.0 / 256.0:
                    return self._states_from_simulation(u, pval, exc)
                continue
            base, u0, done, lu0 = x, target, done + frac, lu
            frac *= 2.0
        return x, lu, dgdu

    def _states_from_simulation(self, u: np.ndarray, pval: np.ndarray,
                                failure: StateSolveError) -> tuple[np.ndarray, Any, np.ndarray]:
        """Newton from a simulation of ``u`` itself: the continuation from the last
        solved design failed (a fold or a saturation between the two)."""
        from motionopt.errors import SimulationError

        try:
            x0 = self.nlp.simulated_point(u[:5])
        except (ParameterError, SimulationError):
            raise failure from None
        try:
            return self.solve_states(u, x0, pval)
        except StateSolveError:
            raise failure from None

    # ------------------------------------------------------------------ design

    def _evaluate(self, u: np.ndarray, pval: np.ndarray) -> _Point:
        return self._point_at(*self._states_with_continuation(u, pval), pval)

    def _point_at(self, x: np.ndarray, lu: Any, dgdu: np.ndarray, pval: np.ndarray
                  ) -> _Point:
        """Objective, constraints and their design gradients at the solved point ``x``
        (``lu``, ``dgdu`` from :meth:`solve_states` there); it becomes the warm start."""
        f, gin, gf, jg = self._outer(x, pval)
        dwdu = -lu.solve(dgdu)
        self._warm, self._dwdu, self._lu = x, dwdu, lu
        dg = self._outer_split.design(jg) + self._outer_split.states(jg) @ dwdu
        df = gf[self.iu] + gf[self.iw] @ dwdu
        return _Point(x, float(f[0]), gin, df, dg)

    def _evaluate_in_family(self, u: np.ndarray, pval: np.ndarray) -> _Point:
        """:meth:`_evaluate`, extended linearly beyond ``r + f = 1/2``.

        SLSQP keeps its iterates inside its bounds, not inside a linear constraint once
        a linearised subproblem is inconsistent; a design with ``r + f > 1/2`` (a plateau
        of negative length) has no collocated trajectory. Such a design is evaluated at
        its projection onto the family's edge and extended to first order from there,
        so SLSQP sees continuous functions and the violated ``rise_plus_fall`` row
        (linear, so extended exactly) that steers it back.
        """
        excess = u[_R] + u[_F] - 0.5
        if excess <= 0.0:
            return self._evaluate(u, pval)
        # The nearest point of the edge. It may lie just outside the box (f < 0.01 when
        # r is at 0.5) but is a member of the family (f >= 0.005 > 0); moving only r
        # instead, to keep f in its box, stalls SLSQP on the time optimum (at f = 0.01).
        edge = u.copy()
        edge[_R] -= 0.5 * excess
        edge[_F] -= 0.5 * excess
        pt = self._evaluate(edge, pval)
        du = u - edge
        return _Point(pt.x, pt.f + float(pt.df @ du), pt.g + pt.dg @ du, pt.df, pt.dg)

    def tightened_bounds(self, backoff: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the inequality rows, each named group's limits
        moved inwards by its back-off fraction (of the limit's magnitude)."""
        unknown = set(backoff) - set(self._row_names)
        if unknown:
            raise ParameterError(f"backoff: unknown constraint groups {sorted(unknown)}")
        lo, hi = self._lo_all.copy(), self._hi_all.copy()
        for name, frac in backoff.items():
            if not (np.isfinite(frac) and 0.0 <= frac < 1.0):
                raise ParameterError(f"backoff[{name!r}] = {frac!r}: expected 0 <= value < 1")
            rows = self._row_names == name
            lo[rows] += frac * np.abs(lo[rows])
            hi[rows] -= frac * np.abs(hi[rows])
        return lo, hi

    def solve(self, spec: ObjectiveSpec, references: tuple[float, float, float],
              start: np.ndarray | CollocationSolution | None = None, *,
              backoff: dict[str, float] | None = None,
              max_iter: int = 100, tol: float = 1e-8) -> CollocationSolution:
        """Minimise the scalarised objective of ``spec`` over the design.

        Parameters
        ----------
        spec : ObjectiveSpec
        references : tuple of float
            ``(T_ref, JE_ref, D_ref)`` scales.
        start : ndarray, CollocationSolution or None
            A flat consistent point (e.g. a neighbouring front point's) or a solution;
            None: the fixed-design collocation of the NLP's guess.
        max_iter : int
            SLSQP iterations.
        backoff : dict, optional
            Constraint group -> fraction its limit is tightened by (the margin a
            verification by simulation asked for; see :meth:`tightened_bounds`).
        tol : float
            SLSQP's ``ftol`` on the scaled objective.

        Returns
        -------
        CollocationSolution
            ``success`` only when SLSQP converged to a point meeting every constraint
            (scaled violation <= 1e-6); otherwise its message and the binding limits.
        """
        nlp = self.nlp
        pval = nlp.parameter_vector(spec, references)
        lo_all, hi_all = self.tightened_bounds(backoff or {})
        lo, hi = lo_all[self._lo_rows], hi_all[self._hi_rows]
        t0 = time.perf_counter()
        x0 = (nlp.initial_point(start) if isinstance(start, CollocationSolution | None)
              else np.asarray(start, dtype=float).copy())
        x_start, lu, dgdu = self.solve_states(np.clip(x0[self.iu], self.lbu, self.ubu), x0,
                                              pval)
        # SLSQP's first call is at the start design: its point is the one just solved.
        start_point = self._point_at(x_start, lu, dgdu, pval)
        cache: dict[bytes, _Point] = {x_start[self.iu].tobytes(): start_point}

        def point(u: np.ndarray) -> _Point:
            key = np.asarray(u, dtype=float).tobytes()
            if key not in cache:
                cache.clear()
                cache[key] = self._evaluate_in_family(np.asarray(u, dtype=float), pval)
            return cache[key]

        def cons(u: np.ndarray) -> np.ndarray:
            g = point(u).g
            return np.concatenate([g[self._lo_rows] - lo, hi - g[self._hi_rows]])

        def cons_jac(u: np.ndarray) -> np.ndarray:
            dg = point(u).dg
            return np.vstack([dg[self._lo_rows], -dg[self._hi_rows]])

        status = "SLSQP not run"
        try:
            res = so.minimize(
                lambda u: point(u).f, self._warm[self.iu], jac=lambda u: point(u).df,
                method="SLSQP", bounds=list(zip(self.lbu, self.ubu, strict=True)),
                constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac}],
                options={"maxiter": max_iter, "ftol": tol},
            )
            u_opt, status, iters, converged = res.x, str(res.message), int(res.nit), res.success
        except StateSolveError as exc:
            u_opt, status, iters, converged = self._warm[self.iu], str(exc), -1, False
        best = point(u_opt)
        violation = float(np.max(-cons(u_opt), initial=0.0))
        ok = bool(converged and violation <= 1e-6)
        if not ok and violation > 1e-3:
            # SLSQP ended (converged or not) at a point it could not make feasible.
            status = (f"locally infeasible: {status} (constraints violated by "
                      f"{violation:.3g}, scaled)")
        elif converged and not ok:
            status = f"{status} (constraints violated by {violation:.3g}, scaled)"
        wall = time.perf_counter() - t0
        return nlp.solution_at(best.x, pval, spec, ok, status, iters, wall)
