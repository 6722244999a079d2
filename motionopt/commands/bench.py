"""``motionopt bench``: run the performance benchmarks and summarise their figures."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from motionopt.errors import ParameterError


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``bench`` command."""
    p = sub.add_parser(
        "bench",
        help="run the benchmarks (ratios against baselines, same run)",
        description="Run tests/benchmarks with pytest -m bench (from a source checkout), "
        "then write results/benchmarks/README.md from the figures they record.",
    )
    p.add_argument("-k", dest="keyword", help="only benchmarks matching this pytest -k expression")
    p.add_argument("--out", default="results", help="results folder (default: results)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run pytest on the benchmark folder, then summarise."""
    from motionopt.bench import write_benchmark_summary

    bench_dir = Path("tests") / "benchmarks"
    if not bench_dir.is_dir():
        raise ParameterError(
            f"{bench_dir}: no such folder; run `motionopt bench` from a source checkout"
        )
    # -n 0: serially, on a machine otherwise idle (the suite's addopts spread tests over
    # every core, which would time each benchmark against its neighbours).
    cmd = [sys.executable, "-m", "pytest", str(bench_dir), "-m", "bench", "-q", "-s", "-n", "0"]
    cmd += ["--benchmark-enable"]
    if args.keyword:
        cmd += ["-k", args.keyword]
    rc = subprocess.call(cmd)
    write_benchmark_summary(Path(args.out) / "benchmarks")
    return rc
