"""Benchmark: the 100 s duty cycle in the full plant, our cvodes simulate vs solve_ivp.

Both integrate the same plant (the compiled ``ode`` Function and its Jacobian, plus
the interpreted reference), segment by segment between the same stop times, at the
same tolerances (rtol and the same per-state atol vector), and are sampled on the same
uniform grid; the baseline's time includes the same output evaluation. The machine is
shared and noisy: ratios are measured in one run, ours as the best of 3 runs before
and 3 after the baseline, scipy's fastest method as the best of 3 (one run of each
method picks it, two more runs of that method). Two baselines:

- ``plain``: scipy calls CasADi Functions the ordinary way, ``np.asarray(f(t, y, b))``
  (what the plant brief asks for);
- ``zero_copy``: the same Functions through CasADi's zero-copy buffers (about 45 us
  less Python overhead per call), the way our simulator calls CasADi.

Our simulator integrates the space vectors in a frame turning with the observed flux
(``integrate_model(frame="flux")``, the default; in rotor coordinates a loaded drive's
vectors turn at the slip frequency even at rest and cost cvodes ~160 steps/s). The
headline baselines integrate the model's own rotor coordinates, as the brief asks;
for the record two more figures: scipy (plain calls, its fastest method) in the same
flux frame, and our cvodes in rotor coordinates.

Accuracy: every run is compared with a tight cvodes run (rtol 1e-10, atol 1e-12);
torque agreement is stated relative to the rated torque of both motors.

Against the plant before issue 11 (commit ``BASELINE_COMMIT``: no brake sequence, no
friction contacts, a viscous brake, one integrator per brake segment): the real-time
factor of each simulator on its own case study (full model, the four laws' 100 s duty
cycles), and of ours on the baseline's case study written in the present keys (its
motors, no acceleration feedforward, torque kept on in the dwells), so that the ratio is
not only the new case study's physics; measured in the same run in fresh processes
taking turns (ours, the baseline, ours on the old case, ours, ...), the baseline's tree
extracted with ``git archive``. Figures go to
results/benchmarks/plant.json.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tarfile
import tempfile
import time
import tomllib
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from motionopt.fileio import atomic_write_text, dumps_json
from motionopt.plant.compiled import jit_enabled
from motionopt.plant.model import build_model
from motionopt.plant.schedule import (
    brake_release_windows,
    brake_sequence,
    move_windows_of,
    stop_times,
)
from motionopt.plant.simulate import (
    DEFAULT_RTOL,
    _compiled_function,
    _flux_frame_ode,
    _rotate_pairs,
    evaluate_outputs,
    integrate_model,
    simulate,
    space_vector_pairs,
)
from motionopt.plant.tolerance import DEFAULT_ATOL_FRACTION, absolute_tolerances
from motionopt.problem import load_problem, problem_from_dict, read_problem_data
from motionopt.profiles.duty import duty_cycle_from_problem

ROOT = Path(__file__).resolve().parents[2]
PROBLEM = ROOT / "problems" / "vpr_gripper_arm.toml"
RESULT = ROOT / "results" / "benchmarks" / "plant.json"
METHODS = ("LSODA", "BDF", "Radau")
CALLS = ("plain", "zero_copy")
#: The plant before issue 11 (the lead's inertia feedforward on top of the earlier plant).
BASELINE_COMMIT = "452b3df"
#: The four laws, by their names in both trees.
LAWS = ("constant_acceleration", "modified_trapezoidal", "modified_sinusoidal",
        "trigonometric_jerk")
#: Real-time factors of one simulator: each law's duty cycle, full model, one untimed run
#: (the model built, its compiled code loaded) then the best of three. Run in a fresh
#: process with the tree on sys.path: ``python -c PROBE ROOT PROBLEM`` where PROBLEM is a
#: TOML file or a JSON of patched problem data (:func:`problem_from_dict`).
_RTF_PROBE = """
import json, sys
root, source = sys.argv[1], sys.argv[2]
sys.path.insert(0, root)
from motionopt.problem import load_problem
from motionopt.plant.simulate import simulate
from motionopt.profiles.duty import duty_cycle_from_problem
if source.endswith(".json"):
    from motionopt.problem import problem_from_dict
    with open(source) as fh:
        p = problem_from_dict(json.load(fh), source)
else:
    p = load_problem(source)
out, sim, wall = {}, 0.0, 0.0
for law in sys.argv[3:]:
    tr = duty_cycle_from_problem(p, law)
    if not simulate(p, tr, model="full").success:
        raise SystemExit(f"{law}: simulation failed")
    best = min(simulate(p, tr, model="full").wall_time_s for _ in range(3))
    out[law] = tr.duration_s / best
    sim += tr.duration_s
    wall += best
out["all_laws"] = sim / wall
print(json.dumps(out))
"""
#: Keys of the baseline's case study the present parser no longer knows (the viscous
#: brake's slope: its successor, the contact's stiffness, keeps the present value; the
#: collocation's target interval, an optimiser setting the simulator never reads).
_BASELINE_ONLY_KEYS = {("plant", "brake", "engaged_damping_Nms_per_rad"),
                       ("optimize", "collocation_interval_s")}


def plant_functions(pm, trajectory, frame="rotor"):
    """f(t, x, b, e) and its dense Jacobian: the compiled ode (if any) and the reference."""
    ts = ca.SX.sym("t")
    reference = ca.Function("reference", [ts], [ca.vertcat(*trajectory.symbolic(ts)[:3])])
    if frame == "flux":
        fun = _flux_frame_ode(pm, space_vector_pairs(pm))
        ode = _compiled_function(fun) or fun
    else:
        ode = _compiled_function(pm.ode_drive) or pm.ode_drive
    t = ca.MX.sym("t")
    x = ca.MX.sym("x", ode.size1_in(0))
    b = ca.MX.sym("b")
    e = ca.MX.sym("e")
    rhs = ode(x, reference(t), b, e)
    f = ca.Function("f", [t, x, b, e], [rhs])
    jac = ca.Function("dfdx", [t, x, b, e], [ca.densify(ca.jacobian(rhs, x))])
    return f, jac


class ZeroCopy:
    """Call a ``(t, x, b, e) -> one dense output`` Function through CasADi's buffers."""

    def __init__(self, fun, sequence, shape):
        self.buf, self.run = fun.buffer()
        self.shape = shape
        self.sequence = sequence
        self.t = np.zeros(1)
        self.x = np.zeros(fun.nnz_in(1))
        self.b = np.zeros(1)
        self.e = np.zeros(1)
        for i, arr in enumerate((self.t, self.x, self.b, self.e)):
            self.buf.set_arg(i, memoryview(arr))

    def __call__(self, tt, y):
        out = np.empty(self.shape, order="F")
        self.t[0] = tt
        self.x[:] = y
        self.b[0] = self.sequence.brake.value(tt)
        self.e[0] = self.sequence.drive.value(tt)
        self.buf.set_res(0, memoryview(out.reshape(-1, order="F")))
        self.run()
        return out


def callbacks(f, jac, sequence, nx, calls):
    if calls == "zero_copy":
        return ZeroCopy(f, sequence, (nx,)), ZeroCopy(jac, sequence, (nx, nx))

    def signals(tt):
        return float(sequence.brake.value(tt)), float(sequence.drive.value(tt))

    return (lambda tt, y: np.asarray(f(tt, y, *signals(tt))).ravel(),
            lambda tt, y: np.asarray(jac(tt, y, *signals(tt))))


def scipy_simulate(pm, trajectory, x0, releases, dt, method, calls, rtol, atol, frame="rotor"):
    """The same closed loop with scipy.integrate.solve_ivp, between the same stop times
    (the reference's breakpoints and the brake sequence's ramp ends)."""
    f, jac = plant_functions(pm, trajectory, frame)
    sequence = brake_sequence(releases, pm.plant.brake)
    pairs = space_vector_pairs(pm) if frame == "flux" else []
    if pairs:  # the frame angle, with the tolerance integrate_model gives it
        i = pairs[0][0]
        atol = np.append(atol, atol[i] / pm.plant.control.rated_flux_Wb)
        x0 = np.append(x0, 0.0)
    nz = x0.size
    t0 = trajectory.t_start_s
    tf = t0 + trajectory.duration_s
    n = int(np.floor((tf - t0) / dt + 1e-9))
    grid = t0 + dt * np.arange(0, n + 1)
    stops = stop_times(t0, tf, np.concatenate([trajectory.breakpoints(),
                                               sequence.breakpoints()]), [])
    edges = np.concatenate([[t0], stops, [tf]])
    out = [x0[:, None]]
    xk = x0
    rhs, jacobian = callbacks(f, jac, sequence, nz, calls)
    for a, e in zip(edges[:-1], edges[1:], strict=True):
        t_eval = grid[(grid > a) & (grid <= e)]
        sol = solve_ivp(
            rhs,
            (a, e),
            xk,
            method=method,
            t_eval=np.concatenate([t_eval, [e]]) if t_eval.size == 0 or t_eval[-1] < e else t_eval,
            jac=jacobian,
            rtol=rtol,
            atol=atol,
        )
        if not sol.success:
            raise RuntimeError(f"{method} failed at {a}: {sol.message}")
        keep = np.isin(sol.t, t_eval)
        out.append(sol.y[:, keep])
        xk = sol.y[:, -1]
    xs = np.hstack(out)
    if pairs:
        xs = _rotate_pairs(xs[:-1].T.copy(), xs[-1], pairs).T
    return grid, xs


def sequence_signals(pm, releases, t):
    """The brake's engagement and the drive's torque enable at ``t``."""
    seq = brake_sequence(releases, pm.plant.brake)
    return seq.brake.value(t), seq.drive.value(t)


def old_case_on_present_keys(baseline_problem: Path) -> dict:
    """The present case study with every value the baseline's file gives (its 2 x 100 HP
    motors, their assumed slip and flux, current limit, flux clamp, fatigue and optimiser
    limits) and the new features at their off settings: no acceleration feedforward (the
    baseline's default) and the drive holding the load in the dwells. The brake stays the
    present spring-applied contact (the baseline's viscous brake has no counterpart)."""
    with baseline_problem.open("rb") as fh:
        old = tomllib.load(fh)
    data = read_problem_data(PROBLEM)

    def overlay(dst: dict, src: dict, path: tuple[str, ...] = ()) -> None:
        for key, value in src.items():
            if path + (key,) in _BASELINE_ONLY_KEYS:
                continue
            if isinstance(value, dict):
                overlay(dst.setdefault(key, {}), value, path + (key,))
            else:
                dst[key] = value

    overlay(data, old)
    data["plant"]["control"]["acceleration_feedforward_gain"] = 0.0
    data["plant"]["brake"]["torque_off_in_dwells"] = False
    problem_from_dict(data, "old case on present keys")  # refuse it here, not in a probe
    return data


def _spread(values: list[float]) -> dict:
    return {"median": float(np.median(values)), "min": float(np.min(values)),
            "max": float(np.max(values))}


def baseline_comparison(rounds: int = 8) -> dict:
    """Real-time factors of ours and of ``BASELINE_COMMIT``, each on its own case study,
    and of ours on the baseline's case study in the present keys
    (:func:`old_case_on_present_keys`) and on ours with the acceleration feedforward off,
    in fresh processes taking turns (ours, the baseline, ours on the old case, ours
    without feedforward, ours, ...); the ratios round by round."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    loads = []

    def probe(root: Path, source: Path) -> dict:
        loads.append(os.getloadavg()[0])
        out = subprocess.run([sys.executable, "-c", _RTF_PROBE, str(root), str(source), *LAWS],
                             env=env, capture_output=True, text=True, check=True)
        return json.loads(out.stdout.strip().splitlines()[-1])

    with tempfile.TemporaryDirectory() as tmp:
        archive = Path(tmp) / "baseline.tar"
        with archive.open("wb") as fh:
            subprocess.run(["git", "-C", str(ROOT), "archive", BASELINE_COMMIT], stdout=fh,
                           check=True)
        tree = Path(tmp) / "baseline"
        with tarfile.open(archive) as tar:
            tar.extractall(tree, filter="data")
        base_problem = tree / "problems" / PROBLEM.name
        old_case = Path(tmp) / "old_case.json"
        old_case.write_text(json.dumps(old_case_on_present_keys(base_problem)))
        # Our case study without the acceleration feedforward: how much of the gap is the
        # feedforward's torque steps (the constant-acceleration law's), not the plant.
        no_ff = Path(tmp) / "no_feedforward.json"
        data = read_problem_data(PROBLEM)
        data["plant"]["control"]["acceleration_feedforward_gain"] = 0.0
        no_ff.write_text(json.dumps(data))
        runs = {"ours": [], "baseline": [], "ours_on_old_case": [], "ours_no_feedforward": []}
        for _ in range(rounds):
            runs["ours"].append(probe(ROOT, PROBLEM))
            runs["baseline"].append(probe(tree, base_problem))
            runs["ours_on_old_case"].append(probe(ROOT, old_case))
            runs["ours_no_feedforward"].append(probe(ROOT, no_ff))
    keys = (*LAWS, "all_laws")
    figures = {
        "baseline_commit": BASELINE_COMMIT,
        "method": f"{rounds} rounds, each four fresh processes in turn (ours on our case "
                  "study, the baseline on its own, ours on the baseline's case study in the "
                  "present keys, ours on our case study with the acceleration feedforward "
                  "off); a process times each law's 100 s duty cycle, full model, "
                  "as the best of 3 simulate() wall times after one untimed run; all_laws = "
                  "the four cycles' simulated time over their summed best wall times; "
                  "ratios taken round by round. The baseline's tree from git archive, run "
                  "with the same interpreter and packages",
        "old_case": "the present file with the baseline file's values (2 x 100 HP motors, "
                    "rated slip 0.013, rated flux 0.90 Wb, 380 A, min flux 0.5, fatigue and "
                    "optimiser limits), acceleration feedforward 0, torque kept on in the "
                    "dwells; the brake is the present contact model (stiffness 1e6 N m/rad)",
        "load_average_1min": _spread(loads),
        "realtime_factor_all_laws": {name: _spread([r["all_laws"] for r in rs])
                                     for name, rs in runs.items()},
        "realtime_factor_median": {name: {k: float(np.median([r[k] for r in rs])) for k in LAWS}
                                   for name, rs in runs.items()},
        "realtime_factor_runs": {name: [r["all_laws"] for r in rs] for name, rs in runs.items()},
    }
    for name in ("ours", "ours_on_old_case", "ours_no_feedforward"):
        figures[f"ratio_{name}_over_baseline"] = {
            k: _spread([a[k] / b[k] for a, b in zip(runs[name], runs["baseline"], strict=True)])
            for k in keys
        }
    return figures


def torque_errors(signals, reference, rated):
    """Max |difference| of the gearbox and electromagnetic torques, fraction of rated."""
    n = min(signals["torque_em_Nm"].size, reference["torque_em_Nm"].size)
    return {
        "torque_gearbox": float(np.max(np.abs(signals["torque_gearbox_input_Nm"][:n]
                                              - reference["torque_gearbox_input_Nm"][:n])) / rated),
        "torque_em": float(np.max(np.abs(signals["torque_em_Nm"][:n]
                                         - reference["torque_em_Nm"][:n])) / rated),
    }


@pytest.mark.bench
def test_bench_plant_full_duty_cycle():
    problem = load_problem(PROBLEM)
    trajectory = duty_cycle_from_problem(problem)
    dt = problem.metrics.sample_time_s
    rated = problem.plant.rated_torque_Nm
    pm = build_model(problem.plant, "full")
    atol = absolute_tolerances(pm)
    # Cold run: builds (and caches) the model and its compiled code.
    t_cold = time.perf_counter()
    first = simulate(problem, trajectory, model="full")
    cold = time.perf_counter() - t_cold
    assert first.success, first.status

    releases = brake_release_windows(move_windows_of(trajectory), problem.plant.brake)
    x0 = pm.initial_state(float(trajectory.sample([0.0]).position[0]),
                          float(sequence_signals(pm, releases, [0.0])[1][0]))

    def our_round():
        res = simulate(problem, trajectory, model="full")
        assert res.success, res.status
        start = time.perf_counter()
        run = integrate_model(pm, trajectory, x0, releases, dt)
        integ = time.perf_counter() - start
        assert run.success
        reduced = simulate(problem, trajectory, model="reduced").wall_time_s
        return res, integ, reduced

    rounds = [our_round() for _ in range(3)]

    # Tight reference for the accuracy of every run.
    tight = integrate_model(pm, trajectory, x0, releases, dt, rtol=1e-10, atol=1e-12)
    assert tight.success
    t_ref = np.concatenate([[0.0], tight.t[tight.keep]])
    x_ref = np.hstack([x0[:, None], tight.x[:, tight.keep]])
    ref_sig = evaluate_outputs(pm, trajectory, t_ref, x_ref, *sequence_signals(pm, releases, t_ref))

    def baseline_run(method, calls):
        start = time.perf_counter()
        grid, xs = scipy_simulate(pm, trajectory, x0, releases, dt, method, calls,
                                  DEFAULT_RTOL, atol)
        integration[calls][method].append(time.perf_counter() - start)
        sig = evaluate_outputs(pm, trajectory, grid, xs, *sequence_signals(pm, releases, grid))
        return time.perf_counter() - start, sig

    baseline = {}
    fastest = {}
    integration = {c: {m: [] for m in METHODS} for c in CALLS}
    for calls in CALLS:
        baseline[calls] = {}
        for method in METHODS:
            try:
                wall, sig = baseline_run(method, calls)
            except RuntimeError as exc:
                baseline[calls][method] = {"success": False, "error": str(exc)[:200]}
                continue
            baseline[calls][method] = {"success": True, "wall_time_s": [wall],
                                       "error_vs_tight_fraction_of_rated":
                                       torque_errors(sig, ref_sig, rated)}
            if calls not in fastest or wall < fastest[calls][1]:
                fastest[calls] = (method, wall, sig)
        assert calls in fastest, baseline[calls]
        method = fastest[calls][0]
        for _ in range(2):
            wall, _sig = baseline_run(method, calls)
            baseline[calls][method]["wall_time_s"].append(wall)
        fastest[calls] = (method, min(baseline[calls][method]["wall_time_s"]), fastest[calls][2])

    # For the record: scipy's fastest method in our flux frame, our cvodes in rotor
    # coordinates (integration only).
    flux_walls = []
    for _ in range(3):
        start = time.perf_counter()
        grid, xs = scipy_simulate(pm, trajectory, x0, releases, dt, fastest["plain"][0],
                                  "plain", DEFAULT_RTOL, atol, frame="flux")
        evaluate_outputs(pm, trajectory, grid, xs, *sequence_signals(pm, releases, grid))
        flux_walls.append(time.perf_counter() - start)
    rotor_walls = []
    for _ in range(3):
        start = time.perf_counter()
        assert integrate_model(pm, trajectory, x0, releases, dt, frame="rotor").success
        rotor_walls.append(time.perf_counter() - start)

    rounds += [our_round() for _ in range(3)]
    ours = min(r[0].wall_time_s for r in rounds)
    ours_integration = min(r[1] for r in rounds)
    reduced = min(r[2] for r in rounds)
    res = rounds[-1][0]
    agree = torque_errors(fastest["plain"][2], res.signals, rated)
    figures = {
        "case": f"vpr_gripper_arm full duty cycle, full model ({pm.nx} states), constant "
                "acceleration",
        "simulated_s": res.duration_s,
        "samples": int(res.t.size),
        "rtol": DEFAULT_RTOL,
        "atol": f"per state: {DEFAULT_ATOL_FRACTION:g} x error scale (motionopt.plant.tolerance)",
        "atol_vector": dict(zip(pm.state_names, map(float, atol), strict=True)),
        "simulate_wall_s_best_of_6": ours,
        "simulate_wall_s_all": [r[0].wall_time_s for r in rounds],
        "simulate_wall_s_cold": cold,
        "integration_only_wall_s": ours_integration,
        "reduced_model_wall_s_best_of_6": reduced,
        "realtime_factor_full": res.duration_s / ours,
        "realtime_factor_reduced": res.duration_s / reduced,
        "scipy": baseline,
        "scipy_fastest": {c: {"method": m, "wall_s_best_of_3": w}
                          for c, (m, w, _) in fastest.items()},
        "speedup_vs_scipy": fastest["plain"][1] / ours,
        "speedup_vs_scipy_zero_copy": fastest["zero_copy"][1] / ours,
        "speedup_integration_only_vs_scipy": {
            c: min(integration[c][m]) / ours_integration for c, (m, _w, _s) in fastest.items()
        },
        "scipy_plain_fastest_in_flux_frame_wall_s_best_of_3": min(flux_walls),
        "speedup_vs_scipy_both_in_flux_frame": min(flux_walls) / ours,
        "integration_only_rotor_frame_wall_s_best_of_3": min(rotor_walls),
        "integration_frame": "flux (space vectors in the observed-flux frame)",
        "speedup_note": "end to end: scipy integration + the same output evaluation vs "
        "simulate() (integration, outputs, summary); 'plain' calls CasADi from Python "
        "the ordinary way, 'zero_copy' through its buffers",
        "ours_error_vs_tight_fraction_of_rated": torque_errors(res.signals, ref_sig, rated),
        "agreement_with_scipy_plain_fastest_fraction_of_rated": agree,
        "rated_torque_Nm": rated,
        "compiled_with_gcc": jit_enabled(),
        "load_average_1min": os.getloadavg()[0],
        # Measured by test_bench_plant_vs_baseline (kept when this test runs alone).
        "vs_baseline": _recorded().get("vs_baseline"),
        "targets": {"realtime_factor": 200.0, "speedup_vs_scipy": 20.0, "torque_agreement": 0.01},
    }
    atomic_write_text(RESULT, dumps_json(figures) + "\n")
    print(dumps_json(figures))
    assert agree["torque_gearbox"] < 0.01 and agree["torque_em"] < 0.01


def _recorded() -> dict:
    """The figures plant.json holds now (empty if none)."""
    return json.loads(RESULT.read_text()) if RESULT.exists() else {}


@pytest.mark.bench
def test_bench_plant_vs_baseline():
    """Real-time factors against ``BASELINE_COMMIT`` (:func:`baseline_comparison`), into
    plant.json's ``vs_baseline``. A probe whose simulation fails fails the test; the ratio
    itself is recorded, not asserted (one noisy round on a shared machine is no verdict)."""
    figures = baseline_comparison()
    head = subprocess.run(["git", "-C", str(ROOT), "describe", "--always", "--dirty"],
                          capture_output=True, text=True, check=True).stdout.strip()
    figures = {"ours_commit": head,
               "measured_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), **figures}
    atomic_write_text(RESULT, dumps_json({**_recorded(), "vs_baseline": figures}) + "\n")
    print(dumps_json(figures))
