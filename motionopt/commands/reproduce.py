"""``motionopt reproduce``: the main job — regenerate everything in ``results/``.

Stages run in order, each writing its own files atomically:

1. ``profiles``: Table I factors computed from the laws, Ruckig durations, Fig. 4/5.
2. ``compare``: the four laws and the Ruckig references on the full plant over the case
   study's duty cycle, jerk energy and fatigue damage (the paper's Fig. 9, Fig. 10,
   Table II).
3. ``pareto``: the case study's Pareto front of move duration, jerk energy and damage
   (free-form collocation optima, each verified on the full model), the laws at the
   paper's and at their shortest feasible duration, the Ruckig references and the
   family's time optimum; its own README.md with the comparison against the laws, and
   the browser explorer's data.
4. ``limits``: the largest v_max / a_max / j_max to give a drive's Ruckig generator for
   damage budgets of 10 % to 200 % of the constant-acceleration law's damage at the
   paper's duration, beside the free-form point-table optimum of each (contribution 3).
5. ``benchmarks``: the summary of the benchmark figures measured by ``motionopt bench``
   (the benchmarks themselves are not rerun: they take longer than the main job).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from motionopt.problem import Problem

DEFAULT_PROBLEM = Path("problems") / "vpr_gripper_arm.toml"

#: Files in the results folder that other commands write, as glob patterns relative to
#: it: the benchmarks' figures (``motionopt bench``) and the explorer's screenshot the
#: README shows (taken in a browser).
WRITTEN_ELSEWHERE: tuple[str, ...] = ("benchmarks/*.json", "explorer.png")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``reproduce`` command."""
    p = sub.add_parser(
        "reproduce",
        help="regenerate results/ (the main job)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--out", default="results", help="results folder (default: results)")
    p.add_argument(
        "--problem",
        default=str(DEFAULT_PROBLEM),
        help=f"case-study problem file (default: {DEFAULT_PROBLEM})",
    )
    p.add_argument(
        "--only",
        action="append",
        choices=[name for name, _ in _stage_names()],
        help="run only this stage (repeatable)",
    )
    p.set_defaults(func=run)


def _stage_names() -> list[tuple[str, str]]:
    return [
        ("profiles", "Table I and the profile figures"),
        ("compare", "the paper's comparison on the full plant"),
        ("pareto", "the Pareto front of the case study"),
        ("limits", "allowable limits for damage budgets"),
        ("benchmarks", "benchmark summary"),
    ]


def _stage_function(name: str) -> Callable[[Problem, Path], list[Path]]:
    if name == "profiles":
        return _profiles_stage
    if name == "compare":
        return _compare_stage
    if name == "pareto":
        from motionopt.commands.pareto import write_front

        return lambda problem, out: write_front(problem, out / problem.name / "pareto",
                                                progress=True)
    if name == "limits":
        return _limits_stage
    if name == "benchmarks":
        from motionopt.bench import write_benchmark_summary

        return lambda problem, out: write_benchmark_summary(out / "benchmarks")
    raise KeyError(name)


def _profiles_stage(problem: Problem, out: Path) -> list[Path]:
    from motionopt.plotting.profiles import write_profile_figures
    from motionopt.profiles.report import write_profile_results

    return write_profile_results(out / "profiles") + write_profile_figures(out / "profiles")


def _compare_stage(problem: Problem, out: Path) -> list[Path]:
    from motionopt.compare import problem_move_window, run_comparison, write_comparison_results
    from motionopt.plotting.compare import write_comparison_figures

    result = run_comparison(problem, progress=True)
    # The results README indexes the whole results folder: it goes into --out.
    written = write_comparison_results(problem, out / problem.name, result=result,
                                       readme_dir=out)
    return written + write_comparison_figures(result, out / problem.name,
                                              problem_move_window(problem))


#: Damage budgets of the limits stage, as fractions of the constant-acceleration law's.
LIMIT_BUDGET_FRACTIONS: tuple[float, ...] = (0.1, 0.25, 0.5, 1.0, 2.0)


def _limits_stage(problem: Problem, out: Path) -> list[Path]:
    from motionopt.commands.limits import write_limits_outputs
    from motionopt.optimize.api import reference_scales
    from motionopt.optimize.limits import allowable_limits, budgets_from
    from motionopt.optimize.window import move_case

    d_ref = reference_scales(problem, move_case(problem))[2]
    budgets = budgets_from(max_damage=[f * d_ref for f in LIMIT_BUDGET_FRACTIONS])
    res = allowable_limits(problem, budgets, generator="ruckig", progress=True)
    return write_limits_outputs(res, out / problem.name / "limits")


def run(args: argparse.Namespace) -> int:
    """Run the stages and report progress on stderr."""
    from motionopt.fileio import output_set
    from motionopt.problem import load_problem

    problem = load_problem(args.problem)
    out = Path(args.out)
    stages = [(n, d) for n, d in _stage_names() if not args.only or n in args.only]
    t_all = time.perf_counter()
    written_all: list[Path] = []
    for k, (name, desc) in enumerate(stages, start=1):
        print(f"[{k}/{len(stages)}] {name}: {desc} ...", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        with output_set():  # each stage publishes its files when it is done
            written = _stage_function(name)(problem, out)
        dt = time.perf_counter() - t0
        written_all += written
        print(
            f"[{k}/{len(stages)}] {name}: {len(written)} files in {dt:.1f} s",
            file=sys.stderr,
            flush=True,
        )
    print(f"reproduce: done in {time.perf_counter() - t_all:.1f} s -> {out}/", file=sys.stderr)
    if not args.only:
        left = unwritten_files(out, written_all)
        if left:
            # Reported, not deleted: --out may hold a user's own files.
            print(f"reproduce: {len(left)} files in {out}/ that no stage wrote (stale?): "
                  + ", ".join(str(p.relative_to(out)) for p in left), file=sys.stderr)
    return 0


def unwritten_files(out: Path, written: list[Path]) -> list[Path]:
    """The files under ``out`` that are neither in ``written`` nor written by another
    command (:data:`WRITTEN_ELSEWHERE`), sorted: what a full run left from earlier ones.

    Parameters
    ----------
    out : Path
        The results folder.
    written : list of Path
        The files the run wrote.

    Returns
    -------
    list of Path
    """
    if not out.is_dir():
        return []
    done = {p.resolve() for p in written}
    done |= {p.resolve() for pattern in WRITTEN_ELSEWHERE for p in out.glob(pattern)}
    return sorted(p for p in out.rglob("*") if p.is_file() and p.resolve() not in done)
