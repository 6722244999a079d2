"""``motionopt optimize``: one optimum of a move of the problem, verified by simulation."""

from __future__ import annotations

import argparse
import sys
from typing import Any

__all__ = ["register", "run"]


def register(sub: Any) -> None:
    """Add the ``optimize`` parser."""
    p = sub.add_parser(
        "optimize",
        help="optimise one move: cycle time, jerk energy, fatigue damage",
        description=(
            "Find the best member of the motion family (blend, cruise and ramp shape, "
            "limits) for one move of the problem's duty cycle, subject to the drive's "
            "limits and the end-of-move residuals, and verify it by a full simulation "
            "with exact rainflow and jerk-energy metrics."
        ),
    )
    p.add_argument("problem", help="problem file (TOML) with an [optimize] section")
    p.add_argument("--objective", default="time",
                   choices=("time", "jerk", "damage", "weighted"),
                   help="what to minimise (default: time)")
    p.add_argument("--weights", type=float, nargs=3, default=(1.0, 1.0, 1.0),
                   metavar=("W_TIME", "W_JERK", "W_DAMAGE"),
                   help="weights of the weighted objective (each objective is normalised "
                   "by the constant-acceleration law's value)")
    p.add_argument("--max-jerk-energy", type=float, default=None,
                   help="upper bound on the normalised jerk energy")
    p.add_argument("--max-damage", type=float, default=None,
                   help="upper bound on the Miner damage (rated-cycle equivalents)")
    p.add_argument("--max-time", type=float, default=None, help="upper bound on T [s]")
    p.add_argument("--model", default="full", choices=("full", "reduced"),
                   help="plant model used inside the optimiser (verification: full)")
    p.add_argument("--method", default="blackbox", choices=("blackbox", "collocation"),
                   help="search method: blackbox (COBYLA, simulation in the loop) or collocation "
                        "(Radau, solved in the design space; on the full model started "
                        "from the reduced model's optimum)")
    p.add_argument("--move", type=int, default=0, help="which move of the duty cycle (0-based)")
    p.add_argument("--max-evaluations", type=int, default=200,
                   help="simulation budget of the black-box search")
    p.add_argument("--json", action="store_true", help="print only the result as JSON")
    p.add_argument("--out", default=None, help="folder for optimum.json")
    p.set_defaults(func=run)


def _optimize(args: argparse.Namespace, problem: Any) -> Any:
    from motionopt.optimize.api import optimize_move

    return optimize_move(
        problem,
        objective=args.objective,
        weights=tuple(args.weights),
        max_time_s=args.max_time,
        max_jerk_energy=args.max_jerk_energy,
        max_damage=args.max_damage,
        model=args.model,
        method=args.method,
        move_index=args.move,
        max_evaluations=args.max_evaluations,
    )


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    from pathlib import Path

    from motionopt.errors import SolverError
    from motionopt.fileio import atomic_write_text, dumps_json
    from motionopt.problem import load_problem

    problem = load_problem(args.problem)
    try:
        result = _optimize(args, problem)
    except SolverError as exc:
        if args.json:
            # The document the caller parses, saying what failed; the error line and
            # exit code 2 follow from the CLI's handler.
            print(dumps_json({"success": False, "status": str(exc), "verified": False,
                              "cycle_time_s": None, "jerk_energy_normalized": None,
                              "damage_normalized": None, "damage_surrogate": None}))
        raise
    doc = result.as_dict()
    reasons = result.unverified_reasons()
    if reasons:
        # Not a result to keep: said on stderr, nothing written.
        print(f"motionopt optimize: not verified by the full-model simulation "
              f"({', '.join(reasons)}){'; no file written' if args.out else ''}",
              file=sys.stderr)
    elif args.out is not None:
        path = atomic_write_text(Path(args.out) / "optimum.json", dumps_json(doc) + "\n")
        print(f"wrote {path}", file=sys.stderr)
    if args.json:
        print(dumps_json(doc))
    else:
        v = result.verification
        print(f"{result.spec_text}: {result.status}")
        print(f"  design   {result.params}")
        print(f"  limits   v_max {v.v_max_m_s:.3f} m/s, a_max {v.a_max_m_s2:.3f} m/s^2, "
              f"j_max {v.j_max_m_s3:.2f} m/s^3")
        print(f"  verified ({v.model} model): T {v.cycle_time_s:.3f} s, JE "
              f"{v.jerk_energy_normalized:.4f}, DTN {v.damage_normalized:.5f}, "
              f"D_miner {v.damage_miner:.5f}, surrogate {v.damage_surrogate:.5f}, "
              f"feasible {v.feasible}")
        if reasons:
            print(f"  NOT VERIFIED: {', '.join(reasons)}")
    return 0 if result.verified else 1
