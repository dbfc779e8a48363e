"""Runs and the run store: live reports, stop, atomic storage, interrupted runs, bad settings."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from nao_workbench.optim.basis import BasisError
from nao_workbench.optim.jobs import start_stored_run
from nao_workbench.optim.run import OptimizationRun, RunConfig, RunConfigError
from nao_workbench.optim.store import RunStore, StoreError
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.joints import JOINT_NAMES
from nao_workbench.sim.model import load_model
from nao_workbench.sim.motion import Motion
from nao_workbench.workbench.cli import main as cli


def lift_motion(frames: int = 100) -> Motion:
    """A right-leg lift without weight shift (falls when replayed directly)."""
    stand = load_model().key_qpos[1][7:]
    t = np.arange(frames) / 50
    a = np.tile(stand, (frames, 1))
    s = np.clip(2 * t - 0.3, 0, 1)
    a[:, JOINT_NAMES.index("RHipPitch")] -= 0.8 * s
    a[:, JOINT_NAMES.index("RKneePitch")] += 1.0 * s
    return Motion(a, name="lift", source="synthetic", torso=np.zeros((frames, 2)))


SMALL = dict(popsize=8, budget_evals=24, num_params=4)


@pytest.mark.slow
def test_run_reports_every_generation_and_improves():
    reports, starts = [], []
    run = OptimizationRun(lift_motion(), RunConfig(**SMALL))
    res = run.run(reports.append, starts.append)
    assert [(r.generation, r.evaluations) for r in starts] == [(0, 0)]  # the live curve's first point, heard first
    assert starts[0].best >= reports[0].best and [r.generation for r in run.history()] == [1, 2, 3]
    assert [r.generation for r in reports] == [1, 2, 3]
    assert [r.evaluations for r in reports] == [8, 16, 24]
    assert all(r.best <= r.mean for r in reports)
    assert res.captured_fallen and res.initial_fallen
    assert res.best_error < res.initial_error
    assert res.best_motion.num_frames == 100 and res.best_replay.batch_size == 1
    assert res.evaluations == 24 and not res.stopped


@pytest.mark.slow
def test_runs_are_reproducible_by_seed():
    a = OptimizationRun(lift_motion(), RunConfig(**SMALL, seed=4)).run()
    b = OptimizationRun(lift_motion(), RunConfig(**SMALL, seed=4)).run()
    assert np.array_equal(a.best_params, b.best_params) and a.best_error == b.best_error


@pytest.mark.slow
def test_stop_keeps_best_so_far():
    run = OptimizationRun(lift_motion(), RunConfig(popsize=8, budget_evals=8000, num_params=4))
    seen = []

    def on_gen(g):
        seen.append(g)
        if g.generation == 2:
            threading.Thread(target=run.stop).start()

    res = run.run(on_gen)
    assert res.stopped and res.evaluations < 8000
    assert res.evaluations == seen[-1].evaluations
    assert res.best_error == min(g.best for g in seen)


@pytest.mark.slow
def test_store_round_trip_labels_and_threads(tmp_path):
    store = RunStore(tmp_path)
    job = start_stored_run(store, lift_motion(), RunConfig(**SMALL))
    errors = []

    def reader():
        s = RunStore(tmp_path)
        for _ in range(20):
            try:
                s.list_runs()
                s.generations(job.run_id)
            except Exception as e:  # pragma: no cover - must not happen
                errors.append(e)
            time.sleep(0.01)

    readers = [threading.Thread(target=reader) for _ in range(3)]
    for t in readers:
        t.start()
    res = job.execute()
    for t in readers:
        t.join()
    assert not errors
    rec = store.get_run(job.run_id)
    assert rec.status == "finished" and rec.evaluations == 24 and rec.best_error == pytest.approx(res.best_error)
    assert len(store.generations(job.run_id)) == 3
    best = store.load_motion(job.run_id)
    assert np.allclose(best.angles, res.best_motion.angles)
    store.set_label(job.run_id, "success", "clean lift")
    again = RunStore(tmp_path).get_run(job.run_id)
    assert again.label == "success" and again.note == "clean lift"
    with pytest.raises(StoreError, match="valid labels: success, failure"):
        store.set_label(job.run_id, "great")
    with pytest.raises(StoreError, match="no run"):
        store.get_run("nope")


@pytest.mark.slow
def test_killed_process_leaves_store_readable_and_run_marked_interrupted(tmp_path):
    lift_motion().save(tmp_path / "lift.npz")
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "nao_workbench.workbench.cli",
            "optimize",
            str(tmp_path / "lift.npz"),
            "--params",
            "4",
            "--popsize",
            "8",
            "--budget",
            "100000",
            "--store",
            str(tmp_path / "store"),
            "--json",
        ],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    db = tmp_path / "store" / "runs.sqlite"
    deadline = time.time() + 60
    while time.time() < deadline:
        if db.exists():
            try:
                n = sqlite3.connect(db).execute("SELECT COUNT(*) FROM generations").fetchone()[0]
            except sqlite3.Error:
                n = 0
            if n >= 2:
                break
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    store = RunStore(tmp_path / "store")  # reopening finds the dead run
    (rec,) = store.list_runs()
    assert rec.status == "interrupted"
    assert len(store.generations(rec.id)) >= 2
    assert store.load_motion(rec.id, "source").num_frames == 100


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(num_params=0), "num_params"),
        (dict(num_params=500), "num_params"),
        (dict(algorithm="ga"), "valid algorithms: cmaes, xnes, pso"),
        (dict(basis="fourier"), "valid bases"),
        (dict(budget_evals=0), "budget_evals"),
        (dict(budget_evals=10, budget_sim_time=5.0), "give one budget"),
        (dict(popsize=1), "popsize"),
        (dict(sigma0=-1.0), "sigma0"),
        (dict(joints=("LWrist",)), "choose among"),
        (dict(algorithm="pso", options={"adaptation_sampling": True}), "unknown pso option"),
    ],
)
def test_bad_settings_fail_before_simulation(kwargs, message):
    with pytest.raises((RunConfigError, BasisError, WorkbenchError), match=message):
        RunConfig(**kwargs)


def test_motion_shorter_than_basis_is_refused():
    short = Motion(np.zeros((5, 22)), name="short")
    with pytest.raises(WorkbenchError, match="needs at least 8"):
        OptimizationRun(short, RunConfig(num_params=8))


@pytest.mark.slow
def test_cli_optimize_json_and_runs(tmp_path, capsys):
    lift_motion().save(tmp_path / "lift.npz")
    rc = cli(
        [
            "optimize",
            str(tmp_path / "lift.npz"),
            "--params",
            "4",
            "--popsize",
            "8",
            "--budget",
            "16",
            "--store",
            str(tmp_path / "s"),
            "--json",
        ]
    )
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("run_id", "evals", "best_error", "torso_error", "joint_error", "fallen", "wall_s"):
        assert key in out
    assert out["evals"] == 16
    assert cli(["runs", "--store", str(tmp_path / "s"), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows[0]["id"] == out["run_id"]


def test_cli_bad_input_is_one_line(tmp_path, capsys):
    assert cli(["optimize", str(tmp_path / "missing.bvh"), "--store", str(tmp_path / "s")]) == 2
    assert "no such file" in capsys.readouterr().err
    lift_motion().save(tmp_path / "lift.npz")
    assert cli(["optimize", str(tmp_path / "lift.npz"), "--params", "99", "--store", str(tmp_path / "s")]) == 2
    assert "num_params" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(os, "setpriority") or sys.platform != "linux", reason="per-thread nice is Linux's")
def test_a_run_in_a_thread_can_give_way_to_the_server(tmp_path):
    """The web app runs optimisations at a lower CPU priority than its own threads (nice 10)."""
    job = start_stored_run(RunStore(tmp_path), lift_motion(), RunConfig(**SMALL))
    seen: list[int] = []
    done = threading.Event()
    job.execute_in_thread(
        lambda g: seen.append(os.getpriority(os.PRIO_PROCESS, threading.get_native_id())),
        lambda res, err: done.set(),
        nice=7,
    )
    assert done.wait(120)
    assert seen and set(seen) == {os.getpriority(os.PRIO_PROCESS, 0) + 7}
    assert os.getpriority(os.PRIO_PROCESS, threading.get_native_id()) == os.getpriority(os.PRIO_PROCESS, 0)
