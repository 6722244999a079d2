"""Interrupts are interrupts: SIGINT or SIGTERM at any point of a command stops it, removes
what it had not published, prints one line and exits 130 or 143, never a verdict.

The subprocess tests start real processes and signal them at a hypothesis-drawn moment
between shortly after start and after the run would have ended. A signal in the first
moments may meet the interpreter's own start-up, before motionopt runs (Python's default
then ends the process; nothing is written): that outcome is accepted as such.
The in-process tests send SIGINT while CasADi integrates, where the interrupt used to
become a failed simulation and, in ``optimize``, a false "infeasible".
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from motionopt import interrupts
from motionopt.errors import Interrupted, SolverError

ROOT = Path(__file__).resolve().parents[2]
SIGNALS = st.sampled_from([signal.SIGINT, signal.SIGTERM])
EXIT = {signal.SIGINT: 130, signal.SIGTERM: 143}
#: Words of a verdict or a crash that an interrupted run must not print.
NOT_AFTER_INTERRUPT = ("Traceback", "infeasible", "error:", "FAILED", "not verified")


def _check_interrupted(res: subprocess.CompletedProcess, signum: int) -> bool:
    """True if the run was interrupted (and then did it right), False if it finished."""
    if res.returncode in (0, 1):
        return False
    if res.returncode == -signum and "motionopt/cli.py" not in res.stderr:
        # The signal arrived while the interpreter was starting (importing the package),
        # before motionopt's main() ran: no handler exists yet, Python's default ends
        # the process. The caller checks the files: all of the old run's. (After main()
        # returns, motionopt's entry ignores signals: a finished run exits with its own
        # code.)
        return True
    assert res.returncode == EXIT[signum], (res.returncode, res.stderr[-2000:])
    assert res.stdout == "", res.stdout[:500]  # no verdict, no JSON document
    lines = [ln for ln in res.stderr.replace("\r", "\n").splitlines() if ln.strip()]
    said = [ln for ln in lines if "interrupted" in ln]
    assert len(said) == 1 and lines[-1] == said[0], lines[-5:]
    assert said[0].startswith("motionopt") and signal.Signals(signum).name in said[0]
    for word in NOT_AFTER_INTERRUPT:
        assert word not in res.stderr, res.stderr[-2000:]
    return True


def _files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in root.rglob("*") if p.is_file()}


@pytest.fixture(scope="module")
def old_simulation(tmp_path_factory, small_problem, tools) -> Path:
    """A finished simulate run (the Ruckig profile) to be overwritten."""
    out = tmp_path_factory.mktemp("old") / "sim"
    res = tools.cli("simulate", small_problem, "--profile", "ruckig", "--model", "reduced",
                    "--json", "--out", out)
    assert res.returncode == 0, res.stderr
    return out


@settings(max_examples=4, deadline=None)
@given(signum=SIGNALS, delay=st.floats(0.3, 2.5))
def test_simulate(signum, delay, old_simulation, small_problem, tools, tmp_path_factory):
    """Into a folder holding an older run: interrupted, the old set stays whole;
    finished, the new set is whole. Never a mix, never a temporary file."""
    import shutil

    out = tmp_path_factory.mktemp("sim") / "sim"
    shutil.copytree(old_simulation, out)
    old = _files(out)
    res = tools.run_and_signal(["simulate", small_problem, "--profile", "modified_trapezoidal",
                                "--model", "reduced", "--json", "--out", out], delay, signum)
    new = _files(out)
    finished = not _check_interrupted(res, signum)
    if finished:
        assert res.returncode == 0, res.stderr
    if new != old or finished:  # published: the whole new set, nothing of the old
        assert res.returncode == 0, res.returncode  # never "interrupted" then
        assert set(new) == set(old)
        assert json.loads(new["summary.json"])["profile"] == "modified_trapezoidal"
        assert all(new[k] != old[k] for k in old)  # every file is the new run's
    assert not tools.leftover_temp_files(out.parent)


#: Runs ``motionopt ARGS`` (the console entry) and sends the process a real SIGTERM at
#: the moment matplotlib.ft2font, initialising, creates its first enum through Python's
#: ``enum`` (touching ``argv[1]`` to show that the moment came).
_SIGNAL_INSIDE_FT2FONT_INIT = """
import enum, os, signal, sys
from pathlib import Path

original, fired = enum.EnumType.__call__, Path(sys.argv[1])

def call(cls, *args, **kw):
    if kw.get("module") == "matplotlib.ft2font":
        enum.EnumType.__call__ = original
        fired.touch()
        os.kill(os.getpid(), signal.SIGTERM)
    return original(cls, *args, **kw)

enum.EnumType.__call__ = call
from motionopt.cli import entry
sys.argv = ["motionopt", *sys.argv[2:]]
entry()
"""


def test_a_signal_while_matplotlib_initialises_is_an_interrupt(small_problem, tmp_path):
    """A signal inside the initialisation of matplotlib's extension modules is one line
    and exit 143 (:mod:`motionopt.plotting` holds it until they are initialised).

    Without the hold, the interrupt cut ft2font's enum binding and the process aborted
    at exit, after the "interrupted" line: "Fatal Python error: PyThreadState_Get ...
    finalizing", exit -6 (once in CI, at a random moment of ``test_simulate``)."""
    script, fired, out = tmp_path / "run.py", tmp_path / "fired", tmp_path / "sim"
    script.write_text(_SIGNAL_INSIDE_FT2FONT_INIT, encoding="utf-8")
    res = subprocess.run(
        [sys.executable, str(script), str(fired), "simulate", str(small_problem),
         "--profile", "modified_trapezoidal", "--model", "reduced", "--out", str(out)],
        capture_output=True, text=True, timeout=300)
    # If matplotlib stops creating ft2font's enums this way, this test no longer probes
    # the moment it is about: it must fail, not pass.
    assert fired.exists(), ("the signal was never sent: ft2font no longer creates its "
                            f"enums through enum's functional API ({res.stderr[-500:]})")
    assert _check_interrupted(res, signal.SIGTERM)
    assert not out.exists()


@pytest.mark.parametrize("method", [
    # The black box: CasADi integrations in the loop. The collocation: the NLP's build,
    # IPOPT (stopped by its iteration callback) and the full-model verification.
    ["--method", "blackbox", "--model", "reduced", "--max-evaluations", "40"],
    ["--method", "collocation"],
], ids=["blackbox", "collocation"])
@settings(max_examples=3, deadline=None)
@given(signum=SIGNALS, delay=st.floats(0.5, 6.0))
def test_optimize(method, signum, delay, small_problem, tools, tmp_path_factory):
    """Never "infeasible" (exit 2), never a verdict after an interrupt."""
    out = tmp_path_factory.mktemp("opt") / "opt"
    res = tools.run_and_signal(["optimize", small_problem, *method, "--objective", "jerk",
                                "--max-time", "5.9", "--json", "--out", out], delay, signum)
    if _check_interrupted(res, signum):
        assert not out.exists()
    else:
        assert res.returncode in (0, 1), res.stderr[-2000:]
    assert not tools.leftover_temp_files(out.parent)


@settings(max_examples=4, deadline=None)
@given(signum=SIGNALS, delay=st.floats(0.3, 3.0))
def test_export(signum, delay, small_problem, tools, tmp_path_factory):
    """A 300 k-row point table (the read-back takes a while): no file, no hidden temp."""
    folder = tmp_path_factory.mktemp("exp")
    out = folder / "move.csv"
    res = tools.run_and_signal(["export", small_problem, "--profile", "modified_trapezoidal",
                                "--format", "csv", "--cycle-time", "1.6e-5", "--json", "--out",
                                out], delay, signum)
    if _check_interrupted(res, signum):
        assert list(folder.iterdir()) == []
    else:
        assert res.returncode == 0 and out.is_file(), res.stderr[-2000:]
        assert [p.name for p in folder.iterdir()] == ["move.csv"]


SWEEP = """
[sweep]
name = "interrupted"
design = "grid"
compute = "simulate"
model = "reduced"
[[parameters]]
path = "plant.payload.mass_kg"
start = 3000.0
stop = 9000.0
num = 12
"""


@settings(max_examples=2, deadline=None)
@given(signum=SIGNALS, delay=st.floats(0.5, 4.0))
def test_sweep(signum, delay, small_problem, tools, tmp_path_factory):
    """A sweep keeps its finished points (for the resume) and says it was interrupted;
    its workers stop with it; the rerun completes the table, every point once."""
    folder = tmp_path_factory.mktemp("sweep")
    spec = folder / "s.toml"
    spec.write_text(SWEEP)
    out = folder / "out"
    args = ["sweep", small_problem, spec, "--out", out, "--workers", "2", "--no-plots",
            "--no-progress"]
    res = tools.run_and_signal(args, delay, signum)
    if _check_interrupted(res, signum):
        # Either before the folder existed (validating), or after its first point
        # (recorded, resumable), or in between (the folder it created is removed).
        if out.exists():
            meta = json.loads((out / "sweep.json").read_text())
            assert meta["state"] == "interrupted", meta["state"]
            assert "rerun the same command to resume" in res.stderr
        rerun = tools.cli(*args)
        assert rerun.returncode == 0, rerun.stderr[-2000:]
    else:
        assert res.returncode == 0, res.stderr[-2000:]
    lines = (out / "points.csv").read_text().splitlines()
    points = sorted(int(ln.split(",")[0]) for ln in lines[1:])
    assert points == list(range(12))
    assert json.loads((out / "sweep.json").read_text())["state"] == "complete"


def _children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (Linux /proc)."""
    kids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                kids.append(int(d.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_a_killed_sweep_takes_its_workers_with_it(small_problem, tools, tmp_path):
    """kill -9 of the sweep: the workers (and so the caller's pipes) are gone within
    seconds (they held stdout for minutes before)."""
    spec = tmp_path / "s.toml"
    spec.write_text(SWEEP)
    proc = subprocess.Popen([sys.executable, "-m", "motionopt", "sweep", str(small_problem),
                             str(spec), "--out", str(tmp_path / "out"), "--workers", "2",
                             "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    table = tmp_path / "out" / "points.csv"
    deadline = time.monotonic() + 60
    # Wait for a recorded point: the workers are then running.
    while time.monotonic() < deadline and not (
            table.exists() and table.read_text().count("\n") >= 2):
        time.sleep(0.05)
    workers = _children(proc.pid)
    assert workers, "the sweep started no worker"
    proc.kill()
    start = time.monotonic()
    proc.communicate(timeout=30)  # returns when every holder of the pipes is gone
    closed = time.monotonic() - start
    while any(_alive(w) for w in workers) and time.monotonic() - start < 10:
        time.sleep(0.05)
    assert not [w for w in workers if _alive(w)]
    assert closed < 10.0, closed


# --------------------------------------------------------------------- in-process


@pytest.fixture
def handlers():
    """Install the CLI's interrupt handlers for the test, restore them after."""
    restore = interrupts.install()
    yield
    restore()
    interrupts.reset()


def _sigint_after(delay_s: float) -> threading.Timer:
    timer = threading.Timer(delay_s, os.kill, args=(os.getpid(), signal.SIGINT))
    timer.start()
    return timer


@pytest.mark.parametrize("delay", [0.15, 0.4, 0.65, 0.9])
def test_sigint_inside_cvodes_raises_interrupted(handlers, delay):
    """The lowest level: cvodes turns Ctrl-C into "rhs failed"; simulate raises the
    interrupt instead of returning a failed run."""
    from motionopt.plant.simulate import simulate
    from motionopt.problem import load_problem
    from motionopt.profiles.duty import duty_cycle_from_problem

    problem = load_problem(ROOT / "problems" / "vpr_gripper_arm.toml")
    cycle = duty_cycle_from_problem(problem)
    simulate(problem, cycle, model="reduced", sample_time_s=0.01)  # warm: model built
    timer = _sigint_after(delay)
    try:
        with pytest.raises(Interrupted) as info:
            for _ in range(60):  # most of each run's time is spent inside cvodes
                res = simulate(problem, cycle, model="reduced")
                assert res.success, res.status  # the old bug: a failed run
    finally:
        timer.cancel()
    assert info.value.signum == signal.SIGINT


def test_sigint_in_the_black_box_is_not_a_verdict(handlers, small_problem):
    """optimize_move with SIGINT during its integrations raises the interrupt, never a
    SolverError ("infeasible: no evaluated design meets every limit")."""
    from motionopt.optimize.api import optimize_move
    from motionopt.problem import load_problem

    problem = load_problem(small_problem)
    # Warm: everything the search imports lazily is imported before the signal is armed.
    # A signal that cut an import (scipy.signal's, on a loaded machine) left that module
    # half-initialised for every later test in this process (measured: a NameError
    # inside scipy.signal in a later collocation test).
    with contextlib.suppress(SolverError):  # 7 simulations need not find a design
        optimize_move(problem, objective="jerk", max_time_s=5.9, method="blackbox",
                      model="reduced", max_evaluations=7)
    timer = _sigint_after(1.0)
    try:
        with pytest.raises(Interrupted):
            optimize_move(problem, objective="jerk", max_time_s=5.9, method="blackbox",
                          model="reduced", max_evaluations=200)
    finally:
        timer.cancel()


def test_a_swallowed_interrupt_is_still_reported(handlers, tmp_path, capsys, monkeypatch):
    """A library that turns the interrupt into its own error (or into a result): the CLI
    still reports the interrupt, exit 130, and publishes nothing."""
    from motionopt.cli import main

    def swallowing_work(*args, **kwargs):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)
        except KeyboardInterrupt:
            raise RuntimeError("rhs failed: KeyboardInterrupt") from None

    monkeypatch.setattr("motionopt.profiles.report.profile_comparison", swallowing_work)
    plot = tmp_path / "p.png"
    assert main(["profiles", "--plot", str(plot)]) == 130
    assert capsys.readouterr().err.strip() == "motionopt profiles: interrupted (SIGINT)"
    assert not list(tmp_path.iterdir())


def test_a_ctrl_c_before_the_handlers_exist_is_one_line(capsys, monkeypatch):
    """SIGINT while main() still imports what its handlers need (before it installs
    them: Python's own KeyboardInterrupt): the program prints one line and exits 130,
    no traceback. (Seen in CI: a subprocess test's signal landed in that window.)"""
    from motionopt import cli

    def imports_interrupted(argv=None):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "main", imports_interrupted)
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        with pytest.raises(SystemExit) as info:
            try:
                cli.entry()
            except KeyboardInterrupt:  # what it did: a traceback (and here, pytest's stop)
                pytest.fail("the KeyboardInterrupt escaped entry()")
    finally:
        for s, h in old.items():  # entry() ignores both once the run is over
            signal.signal(s, h)
    assert info.value.code == 130
    assert capsys.readouterr().err.strip() == "motionopt: interrupted (SIGINT)"


def test_deferred_holds_a_signal_until_the_block_ends(handlers):
    done = []
    with pytest.raises(Interrupted):
        with interrupts.deferred():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.05)
            done.append(True)  # not cut short
    assert done == [True]


def test_a_signal_after_the_run_is_complete_does_not_make_it_interrupted(tmp_path, capsys,
                                                                         monkeypatch):
    """A signal that lands while (or just after) a finished run's files are renamed into
    place comes too late to stop it: the run exits with its own code, the files are the
    new ones. (Found by test_simulate: exit 130 with the new set published.)"""
    from motionopt.cli import main
    from motionopt.fileio import OutputSet

    publish = OutputSet.commit

    def publish_then_signal(self):
        publish(self)
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)  # the handler runs here

    monkeypatch.setattr(OutputSet, "commit", publish_then_signal)
    plot = tmp_path / "p.png"
    assert main(["profiles", "--plot", str(plot)]) == 0
    assert plot.stat().st_size > 0
    assert "interrupted" not in capsys.readouterr().err
    assert interrupts.pending() is None  # nor does it stop what this process does next
    interrupts.raise_if_interrupted()
    # Nor is a hold left over (it was -1 once: a later deferred() block held nothing).
    assert interrupts._state["defer"] == 0 and interrupts._state["held"] is None
