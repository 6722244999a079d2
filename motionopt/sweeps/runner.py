"""Run a sweep on a local process pool or a Dask cluster, resumably.

The output folder holds ``points.csv`` (a row per finished point, appended and synced as
each point finishes) and ``sweep.json`` (problem, sweep, versions, the point list, the
run's state), written atomically. Rerunning the same command on the same folder
resumes: recorded points are skipped, a partial last line from a kill is dropped, and
only the missing points are computed. A folder holding a different sweep is refused,
and so is a folder another sweep is running in (:class:`~motionopt.sweeps.lock.SweepLock`).

Everything that can fail before the first point does so before any file is written:
both files and every point are validated, the design is sized
(:data:`motionopt.budget.MAX_SWEEP_POINTS`) and a Dask scheduler is connected to first.
A run that stops (an interrupt, a failed worker) says so in ``sweep.json`` ("interrupted"
or "failed", never "running") and keeps its finished points for the resume; one that
stops before recording any point in a folder it created removes the folder. Local
workers ignore SIGINT (the parent stops them), are terminated with the parent's
interrupt, and exit within a fraction of a second when the parent dies (``kill -9``
included), so that none is left holding the caller's terminal.
"""

from __future__ import annotations

import gc
import hashlib
import json
import multiprocessing
import os
import platform
import shutil
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from motionopt.errors import DataError, Interrupted, ParameterError, SimulationError
from motionopt.fileio import (
    atomic_write_text,
    data_input_max_bytes,
    dumps_json,
    immediate_writes,
    read_json_input,
    read_toml_input,
)
from motionopt.interrupts import deferred, raise_if_interrupted
from motionopt.problem import read_problem_data
from motionopt.sweeps.journal import (
    SweepTable,
    append_row,
    read_table,
    recover_table,
    start_table,
    table_header,
)
from motionopt.sweeps.lock import LOCK_NAME, SweepLock
from motionopt.sweeps.patch import point_problem
from motionopt.sweeps.points import PointTask, evaluate_point, metric_columns
from motionopt.sweeps.spec import SweepSpec, design_points, load_sweep

__all__ = ["SweepResult", "run_sweep", "prepare_tasks", "TABLE_NAME", "METADATA_NAME"]

TABLE_NAME = "points.csv"
METADATA_NAME = "sweep.json"
#: How long to wait for a Dask scheduler to answer [s].
DASK_CONNECT_TIMEOUT_S = 15.0


@dataclass(frozen=True)
class SweepResult:
    """Outcome of a sweep run (or resume).

    Attributes
    ----------
    success : bool
        True when every point is recorded (failed points count as recorded).
    status : str
        "complete", or "complete with N failed points".
    out_dir, table_path, metadata_path : Path
    n_points : int
        Points in the sweep.
    n_computed : int
        Points computed in this run.
    n_resumed : int
        Points found already recorded (skipped).
    n_failed : int
        Recorded points whose status is "failed" (all runs).
    elapsed_s : float
        Wall time of this run [s].
    points_per_s : float
        ``n_computed / elapsed_s`` [1/s] (NaN when nothing was computed).
    executor : str
        "process pool (N workers)" or "dask (ADDRESS)".
    table : SweepTable
        The table read back, sorted by point.
    """

    success: bool
    status: str
    out_dir: Path
    table_path: Path
    metadata_path: Path
    n_points: int
    n_computed: int
    n_resumed: int
    n_failed: int
    elapsed_s: float
    points_per_s: float
    executor: str
    table: SweepTable


def _versions() -> dict[str, str]:
    import casadi as ca
    import numpy as np
    import scipy

    from motionopt import __version__

    return {
        "motionopt": __version__,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "casadi": ca.__version__,
        "python": platform.python_version(),
    }


def _fingerprint(problem_data: dict, sweep_data: dict, points: list[dict]) -> str:
    """A hash of what decides the results, to refuse resuming a different sweep."""
    blob = json.dumps([problem_data, sweep_data, points], sort_keys=True, default=str)
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()


def prepare_tasks(
    problem_path: str | Path, sweep_path: str | Path, *, progress: bool = False
) -> tuple[SweepSpec, dict[str, Any], dict[str, Any], list[dict[str, Any]], list[PointTask]]:
    """Load both files, validate every point up front, and build the tasks.

    The sweep is sized when it is loaded (:func:`~motionopt.sweeps.spec.sweep_from_dict`
    refuses more than :data:`motionopt.budget.MAX_SWEEP_POINTS` points), before a point
    list is built; ``progress`` shows a bar over the validation of a large design.

    Returns
    -------
    (spec, problem_data, sweep_data, points, tasks)

    Raises
    ------
    ProblemFileError
        A malformed sweep or problem file, or a point whose patched problem is invalid
        (naming the sweep file, the varied field and the value).
    """
    problem_data = read_problem_data(problem_path)
    sweep_data = read_toml_input(sweep_path, what="sweep file")
    spec = load_sweep(sweep_path)
    points = design_points(spec)
    from tqdm import tqdm

    with tqdm(points, desc="validating points", unit="pt", file=sys.stderr, leave=False,
              disable=not progress or len(points) < 2000) as bar:
        for patch in bar:
            point_problem(problem_data, patch, str(problem_path), str(sweep_path))
    columns = metric_columns(spec.compute, spec.columns)
    tasks = [
        PointTask(
            index=i,
            problem_data=problem_data,
            problem_source=str(problem_path),
            sweep_source=str(sweep_path),
            patch=patch,
            compute=spec.compute,
            model=spec.model,
            function=spec.function,
            columns=columns,
        )
        for i, patch in enumerate(points)
    ]
    return spec, problem_data, sweep_data, points, tasks


def _open_journal(
    out: Path, header: tuple[str, ...], fingerprint: str, n_points: int
) -> set[int]:
    """Prepare the table for appending; return the points already recorded."""
    table_path = out / TABLE_NAME
    meta_path = out / METADATA_NAME
    if not table_path.exists():
        start_table(table_path, header)
        return set()
    if meta_path.exists():
        meta = read_json_input(meta_path, what="sweep metadata",
                               max_bytes=data_input_max_bytes())
        if not isinstance(meta, dict) or meta.get("fingerprint") != fingerprint:
            raise ParameterError(
                f"{out} holds results of a different sweep or problem "
                "(fingerprint differs): choose another --out"
            )
    recover_table(table_path)
    table = read_table(table_path)
    if table.columns != header:
        raise DataError(f"{table_path}: header {table.columns} is not this sweep's {header}")
    done = set(table.points)
    if len(done) != len(table.rows) or any(not 0 <= p < n_points for p in done):
        raise DataError(f"{table_path}: duplicate or unknown point indices")
    return done


def _write_metadata(
    out: Path,
    *,
    state: str,
    problem_path: str | Path,
    sweep_path: str | Path,
    problem_data: dict,
    sweep_data: dict,
    points: list[dict],
    fingerprint: str,
    spec: SweepSpec,
    header: tuple[str, ...],
    extra: dict[str, Any] | None = None,
) -> Path:
    meta = {
        "format": "motionopt sweep 1",
        "state": state,
        "problem_file": str(problem_path),
        "sweep_file": str(sweep_path),
        "name": spec.name,
        "compute": spec.compute,
        "model": spec.model,
        "design": spec.design,
        "parameters": list(spec.paths),
        "heatmap": list(spec.heatmap),
        "columns": list(header),
        "fingerprint": fingerprint,
        "versions": _versions(),
        "problem": problem_data,
        "sweep": sweep_data,
        "points": [{"point": i, **p} for i, p in enumerate(points)],
        **(extra or {}),
    }
    return atomic_write_text(out / METADATA_NAME, dumps_json(meta))


#: How often a local worker checks that its parent is alive [s].
PARENT_WATCH_INTERVAL_S = 0.2


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(PARENT_WATCH_INTERVAL_S)
        if os.getppid() != parent:
            # The parent died (kill -9 included): nobody will read this worker's result,
            # and it must not hold the caller's terminal or pipes for minutes.
            os._exit(1)


def _worker_init(parent: int) -> None:
    """Set up a local worker: SIGINT is the parent's to handle (it stops the workers),
    and the worker exits when its parent is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True,
                     name="motionopt-parent-watch").start()


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Terminate the pool's processes now (shutdown would wait for running points)."""
    terminate = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
        return
    # Python < 3.14 has no public way: the executor's process table.
    for proc in list(getattr(pool, "_processes", {}).values()):
        if proc.is_alive():
            proc.terminate()
    for proc in list(getattr(pool, "_processes", {}).values()):
        proc.join(timeout=5)


def _run_local(tasks: list[PointTask], workers: int) -> Iterator[dict[str, Any]]:
    # spawn: a clean interpreter per worker, the same on every platform, and no
    # fork of a process holding CasADi or BLAS threads.
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init,
                               initargs=(os.getpid(),))
    futures = []
    try:
        # The workers are spawned inside submit(): the parent writes each one its start-up
        # data through a pipe. An interrupt in the middle of that write leaves a child
        # reading a truncated pipe, which prints its own traceback after our one line:
        # hold the signal until every worker has its data (then it stops them all).
        with deferred():
            futures = [pool.submit(evaluate_point, t) for t in tasks]
        for fut in as_completed(futures):
            try:
                row = fut.result()
            except BrokenProcessPool as exc:
                raise SimulationError(
                    f"a sweep worker process died ({exc}); the points finished so far "
                    "are recorded: rerun the same command to resume"
                ) from None
            yield row
    except BaseException:
        with deferred(raise_at_end=False):
            for f in futures:
                f.cancel()
            _stop_workers(pool)
            pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _connect_dask(address: str) -> Any:
    try:
        from distributed import Client
    except ImportError:
        raise ParameterError(
            "--scheduler needs the optional Dask extra: pip install 'motionopt[dask]'"
        ) from None
    try:
        return Client(address, timeout=f"{DASK_CONNECT_TIMEOUT_S}s")
    except (OSError, TimeoutError) as exc:
        error = ParameterError(f"cannot reach the Dask scheduler at {address!r}: {exc}")
    except (ValueError, TypeError) as exc:  # not an address at all ("not a url")
        error = ParameterError(
            f"--scheduler {address!r}: expected a Dask scheduler address such as "
            f"tcp://127.0.0.1:8786 ({exc})"
        )
    # A Client whose construction failed is left in a reference cycle. Collected later,
    # inside another Client's start, its __del__ waits for the loop-runner lock that the
    # start holds: the process hangs (seen in the test suite, the second of two failed
    # connections). It is finalised here, where no lock is held.
    gc.collect()
    raise error from None


def _run_dask(tasks: list[PointTask], client: Any) -> Iterator[dict[str, Any]]:
    from distributed import as_completed as dask_completed

    try:
        # pure=False: a point is a computation to run, never a value to deduplicate.
        futures = client.map(evaluate_point, tasks, pure=False)
        for fut in dask_completed(futures):
            try:
                row = fut.result()
            except Exception as exc:  # the task itself never raises: the worker failed
                raise SimulationError(
                    f"a Dask worker failed: {type(exc).__name__}: {exc} (is motionopt "
                    "installed on every worker?); rerun the same command to resume"
                ) from None
            yield row
    finally:
        client.close()


def _reason(exc: BaseException) -> str:
    if isinstance(exc, Interrupted):
        return exc.signal_name
    if isinstance(exc, KeyboardInterrupt):
        return "SIGINT"
    return f"{type(exc).__name__}: {exc}"[:500]


def _progress(total: int, initial: int, enabled: bool) -> Any:
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=initial,
        file=sys.stderr,
        disable=not enabled,
        unit="pt",
        desc="sweep",
        dynamic_ncols=True,
    )


def run_sweep(
    problem_path: str | Path,
    sweep_path: str | Path,
    out_dir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> SweepResult:
    """Run (or resume) a sweep and record every point as it finishes.

    Parameters
    ----------
    problem_path, sweep_path : str or Path
        The problem file and the sweep file.
    out_dir : str or Path
        Result folder (created); rerun on the same folder to resume.
    workers : int, optional
        Local worker processes (default: the number of cores). Ignored with
        ``scheduler``.
    scheduler : str, optional
        Address of a running Dask distributed scheduler (e.g. ``tcp://127.0.0.1:8786``).
    progress : bool
        Show a tqdm progress bar with ETA on stderr.
    on_row : callable, optional
        Called with each finished row after it is on disk.

    Returns
    -------
    SweepResult

    Raises
    ------
    ProblemFileError
        Invalid problem or sweep file, or an invalid point.
    ParameterError
        A bad worker count, an unreachable scheduler, Dask missing, or an output folder
        that holds another sweep.
    """
    if workers is not None and workers < 1:
        raise ParameterError(f"workers = {workers}: expected an integer >= 1")
    spec, problem_data, sweep_data, points, tasks = prepare_tasks(
        problem_path, sweep_path, progress=progress)
    out = Path(out_dir)
    # Everything that can be refused is refused before the folder is touched.
    client = _connect_dask(scheduler) if scheduler else None
    try:
        # The journal is appended as points finish: its writes are never held back.
        with immediate_writes():
            new_folders = _create_folder(out)
        try:
            with immediate_writes(), SweepLock(out):
                return _run_locked(
                    out, new_folders, spec, problem_data, sweep_data, points, tasks,
                    workers=workers, scheduler=scheduler, client=client, progress=progress,
                    on_row=on_row, problem_path=problem_path, sweep_path=sweep_path,
                )
        except BaseException:
            # Stopped before a point was recorded in a folder this run created: nothing
            # of it is left (no header-only table, no "running" sweep.json).
            with deferred(raise_at_end=False):
                _remove_new_folder(out, new_folders)
            raise
    finally:
        if client is not None:
            client.close()


def _create_folder(out: Path) -> list[Path]:
    """Create ``out`` (and its parents); return the folders created, outermost first."""
    from motionopt.fileio import check_output_dir

    missing = []
    p = out
    while not os.path.lexists(p) and p.parent != p:
        missing.append(p)
        p = p.parent
    check_output_dir(out, create=True)
    return missing[::-1]


def _recorded(out: Path) -> int:
    """Complete data lines of the folder's table (0 when it has none)."""
    try:
        with open(out / TABLE_NAME, "rb") as fh:
            return max(fh.read().count(b"\n") - 1, 0)
    except OSError:
        return 0


def _remove_new_folder(out: Path, new_folders: list[Path]) -> None:
    """Remove a sweep folder this run created, if it recorded nothing (our files only)."""
    if not new_folders or _recorded(out) > 0:
        return
    ours = {TABLE_NAME, METADATA_NAME, LOCK_NAME}
    if out.is_dir() and all(p.name in ours or p.name.endswith(".tmp")
                            for p in out.iterdir()):
        shutil.rmtree(out, ignore_errors=True)
        for p in reversed(new_folders[:-1]):
            try:
                p.rmdir()
            except OSError:
                break


def _run_locked(
    out: Path, new_folders: list[Path], spec: SweepSpec, problem_data: dict,
    sweep_data: dict, points: list[dict], tasks: list[PointTask], *, workers: int | None,
    scheduler: str | None, client: Any, progress: bool,
    on_row: Callable[[dict[str, Any]], None] | None, problem_path: str | Path,
    sweep_path: str | Path,
) -> SweepResult:
    header = table_header(spec.paths, metric_columns(spec.compute, spec.columns))
    fingerprint = _fingerprint(problem_data, sweep_data, points)
    done = _open_journal(out, header, fingerprint, len(points))
    meta_kw = dict(
        problem_path=problem_path,
        sweep_path=sweep_path,
        problem_data=problem_data,
        sweep_data=sweep_data,
        points=points,
        fingerprint=fingerprint,
        spec=spec,
        header=header,
    )
    pending = [t for t in tasks if t.index not in done]
    n_workers = workers or os.cpu_count() or 1
    executor = f"dask ({scheduler})" if scheduler else f"process pool ({n_workers} workers)"
    start = time.perf_counter()
    rows: Iterable[dict[str, Any]] = ()
    bar = _progress(len(points), len(done), progress)
    n_computed = 0
    try:
        _write_metadata(out, state="running", **meta_kw)
        if pending:
            rows = (_run_dask(pending, client) if client is not None
                    else _run_local(pending, n_workers))
        for row in rows:
            raise_if_interrupted()  # a row after an interrupt may be the interrupt's
            append_row(out / TABLE_NAME, header, row)
            n_computed += 1
            bar.update(1)
            if on_row is not None:
                on_row(row)
    except BaseException as exc:
        with deferred(raise_at_end=False):
            bar.close()
            if isinstance(rows, Iterator):
                close = getattr(rows, "close", None)
                if close is not None:
                    close()  # stops the workers now, not at garbage collection
            recorded = len(done) + n_computed
            if recorded == 0 and new_folders:
                note = "no point was recorded; the folder it created is removed"
            else:
                state = "interrupted" if isinstance(exc, KeyboardInterrupt) else "failed"
                _write_metadata(out, state=state, extra={"stopped_by": _reason(exc)},
                                **meta_kw)
                note = (f"{recorded} of {len(points)} points recorded in {out / TABLE_NAME};"
                        " rerun the same command to resume")
            if isinstance(exc, Interrupted):
                exc.detail = note
        raise
    bar.close()
    elapsed = time.perf_counter() - start
    table = read_table(out / TABLE_NAME)
    n_failed = sum(1 for r in table.rows if r["status"] != "ok")
    complete = len(table.rows) == len(points)
    status = "complete" if n_failed == 0 else f"complete with {n_failed} failed points"
    if not complete:
        status = f"incomplete: {len(table.rows)} of {len(points)} points"
    rate = n_computed / elapsed if n_computed and elapsed > 0 else float("nan")
    _write_metadata(
        out,
        state="complete" if complete else "incomplete",
        extra={
            "last_run": {
                "executor": executor,
                "computed": n_computed,
                "resumed": len(done),
                "failed": n_failed,
                "elapsed_s": elapsed,
                "points_per_s": rate,
            }
        },
        **meta_kw,
    )
    return SweepResult(
        success=complete,
        status=status,
        out_dir=out,
        table_path=out / TABLE_NAME,
        metadata_path=out / METADATA_NAME,
        n_points=len(points),
        n_computed=n_computed,
        n_resumed=len(done),
        n_failed=n_failed,
        elapsed_s=elapsed,
        points_per_s=rate,
        executor=executor,
        table=table,
    )
