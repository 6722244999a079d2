"""Outputs are safe: ``--out`` is a missing path, a regular file or a folder, never a
symbolic link, FIFO or device, checked before the work; nothing lands outside it; a
run publishes its files as one set."""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from motionopt.cli import main
from motionopt.errors import MotionOptError, ProblemFileError
from motionopt.fileio import atomic_write_text, output_set, staged_path

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "problems" / "vpr_gripper_arm.toml"
SWEEP = ROOT / "problems" / "vpr_sweep.toml"


class WorkRan(MotionOptError):
    """Raised by the stand-in for a command's work: the output check let it start."""


def _work(*args, **kwargs):
    raise WorkRan("the work started")


#: command -> (argv before --out, the option, "file" or "dir", the work function).
COMMANDS = {
    "export": (["export", str(CASE), "--profile", "modified_trapezoidal", "--format", "csv",
                "--cycle-time", "0.01"], "--out", "file", "motionopt.export.export_profile"),
    "profiles": (["profiles"], "--plot", "file", "motionopt.profiles.report.profile_comparison"),
    "simulate": (["simulate", str(CASE), "--profile", "ruckig"], "--out", "dir",
                 "motionopt.plant.simulate.simulate"),
    "compare": (["compare", str(CASE)], "--out", "dir", "motionopt.compare.run_comparison"),
    "optimize": (["optimize", str(CASE)], "--out", "dir", "motionopt.optimize.api.optimize_move"),
    # The front's computation is the work (the writer comes after it: patched there,
    # each accepted --out cost the test a whole front, ~70 s).
    "pareto": (["pareto", str(CASE)], "--out", "dir", "motionopt.optimize.pareto.pareto_front"),
    "limits": (["limits", str(CASE), "--max-damage", "0.01"], "--out", "dir",
               "motionopt.optimize.limits.allowable_limits"),
    "sweep": (["sweep", str(CASE), str(SWEEP)], "--out", "dir",
              "motionopt.sweeps.runner.run_sweep"),
}

TARGETS = ["missing", "missing_deep", "regular_file", "folder", "symlink_to_file",
           "symlink_to_folder", "dangling_symlink", "fifo", "char_device", "under_a_file"]


def _make(kind: str, tmp: Path) -> Path:
    p = tmp / "target"
    if kind == "missing_deep":
        return tmp / "a" / "b" / "target"
    if kind == "regular_file":
        p.write_text("old")
    elif kind == "folder":
        p.mkdir()
    elif kind == "symlink_to_file":
        (tmp / "real").write_text("old")
        p.symlink_to(tmp / "real")
    elif kind == "symlink_to_folder":
        (tmp / "real").mkdir()
        p.symlink_to(tmp / "real")
    elif kind == "dangling_symlink":
        p.symlink_to(tmp / "nowhere")
    elif kind == "fifo":
        os.mkfifo(p)
    elif kind == "char_device":
        return Path("/dev/null")
    elif kind == "under_a_file":
        (tmp / "blocker").write_text("x")
        return tmp / "blocker" / "target"
    return p


def _snapshot(tmp: Path) -> dict[str, tuple[int, str]]:
    out = {}
    for p in [tmp, *tmp.rglob("*")]:
        st_ = os.lstat(p)
        link = os.readlink(p) if stat.S_ISLNK(st_.st_mode) else ""
        out[str(p.relative_to(tmp))] = (stat.S_IFMT(st_.st_mode), link)
    return out


def _accepted(kind: str, out_kind: str) -> bool:
    if kind in ("missing", "missing_deep"):
        return True
    return kind == ("regular_file" if out_kind == "file" else "folder")


@settings(max_examples=120, deadline=None)
@given(command=st.sampled_from(sorted(COMMANDS)), kind=st.sampled_from(TARGETS))
def test_out_is_checked_before_the_work(command, kind):
    argv, option, out_kind, work = COMMANDS[command]
    with tempfile.TemporaryDirectory() as tmp_name, pytest.MonkeyPatch.context() as mp:
        tmp = Path(tmp_name)
        target = _make(kind, tmp)
        before = _snapshot(tmp)
        dev = os.lstat("/dev/null").st_mode
        mp.setattr(work, _work)
        with pytest.MonkeyPatch.context() as cap:
            import io
            import sys

            err = io.StringIO()
            cap.setattr(sys, "stderr", err)
            code = main([*argv, option, str(target)])
        lines = err.getvalue().strip().splitlines()
        line = [ln for ln in lines if ln.startswith("motionopt")]
        assert code == 2 and len(line) == 1 and lines[-1] == line[0], lines
        if _accepted(kind, out_kind):
            assert "the work started" in line[0], line
        else:
            assert "the work started" not in line[0], line
            assert option in line[0] and str(target) in line[0], line
        # Nothing was created or replaced: a refused path, and an accepted one whose
        # run wrote nothing (its folders are removed again).
        assert _snapshot(tmp) == before
        assert os.lstat("/dev/null").st_mode == dev


def test_compare_writes_nothing_outside_its_folder(tmp_path, small_problem):
    """The README went one folder above DIR (reproduce's results/README.md); now DIR."""
    out = tmp_path / "deep" / "cmp"
    assert main(["compare", str(small_problem), "--model", "reduced", "--no-sensitivity",
                 "--json", "--out", str(out)]) == 0
    outside = [p for p in tmp_path.rglob("*") if p.is_file() and out not in p.parents]
    assert not outside, outside
    assert (out / "README.md").is_file() and (out / "comparison.csv").is_file()
    assert "[./](./): this comparison" in (out / "README.md").read_text()


def test_simulate_writes_only_into_its_out_folder(tmp_path, small_problem, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = ["simulate", str(small_problem), "--profile", "ruckig", "--model", "reduced",
            "--json"]
    assert main(args) == 0  # without --out: nothing at all
    assert not any(tmp_path.rglob("*"))
    assert main([*args, "--out", "run"]) == 0
    files = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if p.is_file())
    assert files == [f"run/{n}" for n in ("simulation.png", "summary.json", "timeseries.csv")]


@settings(max_examples=150, deadline=None)
@given(name=st.one_of(
    st.text(min_size=1, max_size=120),
    st.sampled_from(["/etc/evil", "../up", "a/b", ".hidden", "-dash", ".", "..", "C:\\x",
                     "ok_name-1.2", "x" * 100, "x" * 101]),
))
def test_problem_names_are_single_folder_names(name):
    """A name becomes results/<name>/: a path in it (absolute, .., a separator) or a
    hidden or option-like name is refused; what is accepted is one plain component."""
    import copy

    from motionopt.problem import problem_from_dict, read_problem_data

    data = copy.deepcopy(read_problem_data(CASE))
    data["problem"]["name"] = name
    try:
        problem = problem_from_dict(data, "f.toml")
    except ProblemFileError as exc:
        assert exc.field == "problem.name"
        return
    p = Path(problem.name)
    assert p.name == name and not p.is_absolute() and name not in (".", "..")
    assert not name.startswith((".", "-")) and len(name) <= 100
    assert all(c.isascii() and (c.isalnum() or c in "._-") for c in name)


def test_an_output_set_publishes_all_or_nothing(tmp_path):
    a, b = tmp_path / "a.txt", tmp_path / "new" / "b.txt"
    atomic_write_text(a, "old a")
    with pytest.raises(RuntimeError), output_set():
        atomic_write_text(a, "new a")
        atomic_write_text(b, "new b")
        assert a.read_text() == "old a" and not b.exists()  # held back
        assert staged_path(a).read_text() == "new a"
        raise RuntimeError("the run failed")
    assert a.read_text() == "old a"
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a.txt"]  # no temp, no new/
    with output_set():
        atomic_write_text(a, "new a")
        atomic_write_text(b, "new b")
    assert a.read_text() == "new a" and b.read_text() == "new b"
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a.txt", "b.txt", "new"]


def test_an_interrupt_while_writing_keeps_the_old_run(tmp_path, small_problem, monkeypatch,
                                                      capsys):
    """The issue's case: SIGINT in simulate left a new CSV beside an older run's summary
    and figure. The interrupt here arrives while the figure is drawn, after the CSV."""
    out = tmp_path / "sim"
    args = ["simulate", str(small_problem), "--model", "reduced", "--json", "--out", str(out)]
    assert main([*args, "--profile", "ruckig"]) == 0
    old = {p.name: p.read_bytes() for p in out.iterdir()}
    assert set(old) == {"timeseries.csv", "simulation.png", "summary.json"}

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr("motionopt.plotting.simulation.plot_simulation", interrupted)
    capsys.readouterr()
    assert main([*args, "--profile", "modified_trapezoidal"]) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1].endswith("interrupted (SIGINT)")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == old  # no temp files either


def test_a_full_reproduce_names_the_files_no_stage_wrote(tmp_path, monkeypatch, capsys):
    """A file an earlier run left in the results folder is reported (not deleted); the
    stages' own files and those other commands write there (the benchmark figures, the
    explorer's screenshot) are not."""
    from motionopt.commands import reproduce

    def stage(problem, out):
        (out / "a").mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "a" / "fresh.csv", "x\n")
        return [out / "a" / "fresh.csv"]

    monkeypatch.setattr(reproduce, "_stage_function", lambda name: stage)
    out = tmp_path / "results"
    (out / "benchmarks").mkdir(parents=True)
    for name in ("benchmarks/plant.json", "explorer.png", "a/old_figure.png", "stray.txt"):
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_text("kept")
    assert main(["reproduce", "--out", str(out), "--problem", str(CASE)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].endswith("files in " + str(out) + "/ that no stage wrote (stale?): "
                            "a/old_figure.png, stray.txt"), err[-1]
    assert err[-1].startswith("reproduce: 2 ")
    assert (out / "a" / "old_figure.png").read_text() == "kept"
    # Nothing to report when the folder holds only what was written.
    for name in ("a/old_figure.png", "stray.txt"):
        (out / name).unlink()
    assert main(["reproduce", "--out", str(out), "--problem", str(CASE)]) == 0
    assert "stale" not in capsys.readouterr().err
    # A partial run (--only) does not judge the rest of the folder.
    (out / "stray.txt").write_text("kept")
    assert main(["reproduce", "--out", str(out), "--problem", str(CASE), "--only",
                 "profiles"]) == 0
    assert "stale" not in capsys.readouterr().err
