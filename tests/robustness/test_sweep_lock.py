"""One sweep at a time per folder: a second is refused at once naming the first; the lock
dies with its owner, so a crashed sweep resumes; a sweep that cannot start leaves no
files (bad or unreachable scheduler)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from motionopt.cli import main
from motionopt.errors import OutputError
from motionopt.sweeps.lock import LOCK_NAME, SweepLock

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "problems" / "vpr_gripper_arm.toml"

SLOW = """
[sweep]
name = "slow"
design = "grid"
compute = "python"
function = "standin_points:slow_point"
columns = ["mass_kg", "weight_N"]
[[parameters]]
path = "plant.payload.mass_kg"
start = 3000.0
stop = 9000.0
num = 12
"""


@pytest.fixture
def slow_sweep(tmp_path) -> tuple[Path, dict[str, str]]:
    """A 12-point stand-in sweep (tests/sweep/standin_points.py, 0.25 s a point on one
    worker) and the environment its workers import the stand-in with."""
    spec = tmp_path / "slow.toml"
    spec.write_text(SLOW)
    standins = ROOT / "tests" / "sweep"
    env = {**os.environ, "MOTIONOPT_TEST_SLEEP_S": "0.25", "PYTHONPATH": os.pathsep.join(
        p for p in (str(standins), os.environ.get("PYTHONPATH", "")) if p)}
    return spec, env


def _start(spec: Path, out: Path, env: dict[str, str]) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "motionopt", "sweep", str(CASE), str(spec),
                             "--out", str(out), "--workers", "1", "--no-plots", "--no-progress",
                             "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)


def _wait_for_points(out: Path, n: int, timeout: float = 60.0) -> None:
    table = out / "points.csv"
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if table.exists() and table.read_text().count("\n") >= n + 1:
            return
        time.sleep(0.05)
    raise AssertionError(f"{table}: fewer than {n} points after {timeout} s")


def _points(out: Path) -> list[int]:
    lines = (out / "points.csv").read_text().splitlines()[1:]
    return [int(ln.split(",")[0]) for ln in lines]


def test_two_concurrent_sweeps_into_one_folder(tmp_path, slow_sweep):
    spec, env = slow_sweep
    out = tmp_path / "out"
    first = _start(spec, out, env)
    try:
        _wait_for_points(out, 1)
        start = time.monotonic()
        second = subprocess.run([sys.executable, "-m", "motionopt", "sweep", str(CASE),
                                 str(spec), "--out", str(out), "--workers", "1", "--no-plots"],
                                capture_output=True, text=True, env=env, timeout=60)
        refused_after = time.monotonic() - start
    finally:
        out_first, err_first = first.communicate(timeout=120)
    assert second.returncode == 2, second.stderr
    lines = second.stderr.strip().splitlines()
    assert len(lines) == 1 and f"PID {first.pid}" in lines[0] and "another sweep" in lines[0]
    assert refused_after < 15.0  # at once: no point computed by the second
    assert first.returncode == 0, err_first
    assert sorted(_points(out)) == list(range(12))  # every point exactly once
    assert json.loads(out_first)["computed"] == 12
    assert not (out / LOCK_NAME).exists()
    again = subprocess.run([sys.executable, "-m", "motionopt", "sweep", str(CASE), str(spec),
                            "--out", str(out), "--no-plots", "--json"], capture_output=True,
                           text=True, env=env, timeout=60)
    assert again.returncode == 0 and json.loads(again.stdout)["resumed"] == 12


def test_a_crashed_sweep_leaves_a_stale_lock_that_the_resume_takes(tmp_path, slow_sweep):
    spec, env = slow_sweep
    out = tmp_path / "out"
    first = _start(spec, out, env)
    _wait_for_points(out, 2)
    first.send_signal(signal.SIGKILL)
    first.communicate(timeout=60)
    assert (out / LOCK_NAME).exists()  # left behind, held by nobody
    owner = json.loads((out / LOCK_NAME).read_text())
    assert owner["pid"] == first.pid
    done = len(_points(out))
    res = subprocess.run([sys.executable, "-m", "motionopt", "sweep", str(CASE), str(spec),
                          "--out", str(out), "--workers", "1", "--no-plots", "--json"],
                         capture_output=True, text=True, env=env, timeout=120)
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["resumed"] == done and summary["computed"] == 12 - done
    assert sorted(_points(out)) == list(range(12))


def test_the_lock_in_process(tmp_path):
    with SweepLock(tmp_path) as lock:
        assert json.loads(lock.path.read_text())["pid"] == os.getpid()
        # Another process holding the folder: refused at once, naming it.
        code = ("import sys\nfrom motionopt.sweeps.lock import SweepLock\n"
                f"SweepLock({str(tmp_path)!r}).__enter__()\n")
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             timeout=60)
        assert res.returncode != 0 and "another sweep is running" in res.stderr
        assert f"PID {os.getpid()}" in res.stderr
    assert not (tmp_path / LOCK_NAME).exists()
    # A lock file naming a dead process, held by nobody: taken over.
    (tmp_path / LOCK_NAME).write_text(json.dumps({"pid": 2**22 + 12345, "host": "x"}))
    with SweepLock(tmp_path):
        pass


def test_flock_missing_falls_back_to_the_pid(tmp_path, monkeypatch):
    """Where flock is not supported, a live PID on this host holds the folder."""
    import socket

    monkeypatch.setattr("motionopt.sweeps.lock.fcntl", None)
    (tmp_path / LOCK_NAME).write_text(json.dumps(
        {"pid": os.getppid(), "host": socket.gethostname(), "started": time.time()}))
    with pytest.raises(OutputError, match=f"PID {os.getppid()}"):
        SweepLock(tmp_path).__enter__()
    (tmp_path / LOCK_NAME).write_text(json.dumps({"pid": 2**22 + 12345,
                                                  "host": socket.gethostname()}))
    with SweepLock(tmp_path):
        pass


@pytest.mark.parametrize("scheduler, words", [
    ("not a url", "expected a Dask scheduler address"),
    ("tcp://127.0.0.1:{port}", "cannot reach the Dask scheduler"),
])
def test_a_sweep_that_cannot_start_leaves_no_files(tmp_path, capsys, monkeypatch, scheduler,
                                                   words):
    pytest.importorskip("distributed")
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.setattr("motionopt.sweeps.runner.DASK_CONNECT_TIMEOUT_S", 1.0)
    out = tmp_path / "out"
    code = main(["sweep", str(CASE), str(ROOT / "problems" / "vpr_sweep.toml"), "--out",
                 str(out), "--scheduler", scheduler.format(port=port), "--no-progress"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err
    assert not out.exists()  # no header-only points.csv, no sweep.json saying "running"


def test_a_failed_dask_connection_leaves_no_client_to_be_collected_later(monkeypatch):
    """A Client whose construction failed is finalised at once: left to a later garbage
    collection, one that ran inside the next Client's start hung the process (its
    __del__ waited for the loop-runner lock that start held)."""
    pytest.importorskip("distributed")
    import gc
    import socket

    from distributed import Client

    from motionopt.errors import ParameterError
    from motionopt.sweeps.runner import _connect_dask

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.setattr("motionopt.sweeps.runner.DASK_CONNECT_TIMEOUT_S", 1.0)
    gc.collect()
    before = sum(isinstance(o, Client) for o in gc.get_objects())
    for address in ("not a url", f"tcp://127.0.0.1:{port}"):
        with pytest.raises(ParameterError):
            _connect_dask(address)
        assert sum(isinstance(o, Client) for o in gc.get_objects()) == before, address
