"""``motionopt limits``: largest allowable speed and acceleration limits for a budget."""

from __future__ import annotations

import argparse
import sys
from typing import Any

__all__ = ["register", "run"]


def register(sub: Any) -> None:
    """Add the ``limits`` parser."""
    p = sub.add_parser(
        "limits",
        help="largest allowable v_max / a_max (and shortest T) for damage or JE budgets",
        description=(
            "The paper's contribution 3: for each budget of fatigue damage (Miner sum of "
            "the move, rated-cycle equivalents) or of normalised jerk energy, the "
            "shortest verified move within it and its peak velocity and acceleration, "
            "the largest limits to give the drive."
        ),
    )
    p.add_argument("problem", help="problem file (TOML) with an [optimize] section")
    group = p.add_mutually_exclusive_group(required=True)
    group.add_argument("--max-damage", type=float, nargs="+", metavar="D",
                       help="damage budgets (Miner sum of the move)")
    group.add_argument("--max-jerk-energy", type=float, nargs="+", metavar="JE",
                       help="jerk-energy budgets (normalised)")
    p.add_argument("--model", default="full", choices=("full", "reduced"),
                   help="plant model inside the search (verification: full)")
    p.add_argument("--method", default="blackbox", choices=("blackbox", "collocation"))
    p.add_argument("--move", type=int, default=0, help="which move of the duty cycle")
    p.add_argument("--max-evaluations", type=int, default=200,
                   help="simulation budget of each black-box search")
    p.add_argument("--json", action="store_true", help="print only the result as JSON")
    p.add_argument("--out", default=None, help="folder for limits.csv and limits.png")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the command; returns 0 when every budget is met, 1 otherwise."""
    from motionopt.fileio import dumps_json
    from motionopt.optimize.limits import LIMIT_COLUMNS, allowable_limits, write_limits_results
    from motionopt.problem import load_problem

    problem = load_problem(args.problem)
    kind, budgets = (("damage", args.max_damage) if args.max_damage is not None
                     else ("jerk_energy", args.max_jerk_energy))
    result = allowable_limits(problem, kind, budgets, model=args.model, method=args.method,
                              move_index=args.move, max_evaluations=args.max_evaluations,
                              progress=not args.json)
    table = [dict(zip(LIMIT_COLUMNS, r.values(kind), strict=True)) for r in result.rows]
    if args.out is not None:
        written = write_limits_results(result, args.out)
        for path in written:
            print(f"wrote {path}", file=sys.stderr)
        if not written:
            print(f"motionopt limits: no budget met ({result.status}); no file written",
                  file=sys.stderr)
    if args.json:
        print(dumps_json({"success": result.success, "status": result.status,
                          "budget_kind": kind, "rows": table}))
    else:
        print(f"{kind} budget -> shortest T, largest v_max, a_max ({result.status})")
        for row in table:
            print(f"  {row['budget']:.4g}: T {row['cycle_time_s']:.3f} s, v_max "
                  f"{row['v_max_m_s']:.3f} m/s, a_max {row['a_max_m_s2']:.3f} m/s^2"
                  f"{'' if row['verified'] else '  (' + row['status'] + ')'}")
    return 0 if result.success else 1
