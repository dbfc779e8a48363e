"""Experiment grids: spec validation, local and Ray execution into one store, resuming, lost workers, reports."""

from __future__ import annotations

import json
import os
import sqlite3
import sys
from pathlib import Path

import numpy as np
import pytest

from nao_workbench.optim.experiments.grid import GridSpecError, expand_grid, load_grid, parse_grid
from nao_workbench.optim.experiments.grid_runner import execute_task, run_grid
from nao_workbench.optim.experiments.report import COLUMNS, write_report
from nao_workbench.optim.experiments.robustness import assess_run
from nao_workbench.optim.store import RunStore
from nao_workbench.sim.joints import JOINT_NAMES
from nao_workbench.sim.model import load_model
from nao_workbench.sim.motion import Motion
from nao_workbench.workbench.cli import main as cli

ALGOS = ["cmaes", "xnes", "pso"]


def _motion(name: str, joint: str, amount: float, frames: int = 50) -> Motion:
    stand = load_model().key_qpos[1][7:]
    s = np.clip(np.arange(frames) / frames * 2 - 0.3, 0, 1)
    a = np.tile(stand, (frames, 1))
    a[:, JOINT_NAMES.index(joint)] += amount * s
    return Motion(a, name=name, source="synthetic", torso=np.zeros((frames, 2)))


@pytest.fixture(scope="module")
def spec_path(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("grid")
    _motion("lean", "LHipPitch", -0.4).save(d / "lean.npz")
    _motion("squat", "RKneePitch", 0.5).save(d / "squat.npz")
    p = d / "grid.toml"
    p.write_text(
        # the grid machinery, not the method, is tested here: the paper's one replay per candidate keeps it quick
        'name = "t"\nbases = ["sigmoid"]\nnum_params = [4]\nalgorithms = ["cmaes", "xnes", "pso"]\nseeds = [1, 2]\n'
        'methods = ["paper"]\npopsize = 6\n[budget]\nevals = 12\n'
        '[[motions]]\npath = "lean.npz"\nname = "lean"\n[[motions]]\npath = "squat.npz"\nname = "squat"\nstart = 0.0\nend = 0.98\n'
    )
    return p


@pytest.fixture(scope="module")
def local_store(spec_path, tmp_path_factory):
    store = RunStore(tmp_path_factory.mktemp("store-local"))
    summary = run_grid(load_grid(spec_path), store, workers=2)
    return store, summary


GOOD = {
    "bases": ["sigmoid"],
    "num_params": [4],
    "algorithms": ["cmaes"],
    "seeds": [1],
    "budget": {"evals": 10},
    "motions": [{"path": "lean.npz"}],
}


@pytest.mark.parametrize(
    "change, message",
    [
        ({"motions": [{"path": "lean.npz"}, {"path": "x.bvh"}]}, "grid.toml: motions[1].path: no such file 'x.bvh'"),
        ({"algorithms": []}, "grid.toml: algorithms: is empty"),
        ({"algorithms": ["cmaes", "nes"]}, "grid.toml: algorithms[1]: 'nes' is unknown; valid: cmaes, xnes, pso"),
        ({"budget": {"evals": -5}}, "grid.toml: budget.evals: must be an integer within 1..10000000, got -5"),
        ({"budget": {"sim_time": -1.0}}, "grid.toml: budget.sim_time: must be a positive number"),
        ({"budget": {"evals": 10, "sim_time": 5.0}}, "grid.toml: budget: give exactly one of evals"),
        ({"seeds": [1, "2"]}, "grid.toml: seeds[1]: must be an integer within 0..9223372036854775807, got '2'"),
        ({"popsize": 2.5}, "grid.toml: popsize: must be an integer within 2..1000, got 2.5"),
        ({"colour": "red"}, "grid.toml: colour: unknown key; valid keys:"),
        (
            {"motions": [{"path": "lean.npz", "strat": 1.0}]},
            "grid.toml: motions[0].strat: unknown key; valid keys: end, evals, joint_map, name, path, start",
        ),
        ({"budget": {"evals": 10, "time": 3}}, "grid.toml: budget.time: unknown key"),
        ({"options": {"xnes": {"adaptation": True}}}, "grid.toml: options.xnes.adaptation: unknown key"),
        ({"robust": {"replays": 0}}, "grid.toml: robust: robust replays must be an integer within 1..64"),
        ({"robust": {"replays": 2, "perturbation": {"push": 3}}}, "grid.toml: robust.perturbation.push: unknown key"),
        ({"num_params": [0]}, "grid.toml: num_params[0]: must be an integer within 1..30, got 0"),
        ({"bases": "sigmoid"}, "grid.toml: bases: must be a list, got str"),
        (
            {"motions": [{"path": "lean.npz", "start": 2.0, "end": 1.0}]},
            "grid.toml: motions[0].end: must be after start",
        ),
    ],
)
def test_bad_specs_name_the_field(spec_path, change, message):
    with pytest.raises(GridSpecError) as e:
        parse_grid({**GOOD, **change}, file="grid.toml", base_dir=spec_path.parent)
    assert message in str(e.value)


def test_bad_spec_fails_before_anything_runs(spec_path, tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        spec_path.read_text()
        .replace('path = "lean.npz"', f'path = "{spec_path.parent}/nope.bvh"')
        .replace("evals = 12", "evals = -1")
    )
    store = tmp_path / "store"
    assert cli(["grid", str(bad), "--store", str(store)]) == 2
    err = capsys.readouterr().err
    assert "bad.toml: motions[0].path: no such file" in err and "bad.toml: budget.evals" in err
    assert not store.exists()
    # a segment too short for N is found when the motions load, still before any run
    short = spec_path.parent / "short.toml"
    short.write_text(spec_path.read_text().replace('path = "lean.npz"', 'path = "lean.npz"\nend = 0.04'))
    assert cli(["grid", str(short), "--store", str(store)]) == 2
    assert "short.toml: motions[0]:" in capsys.readouterr().err and not store.exists()


def test_expand_is_deterministic(spec_path):
    a, b = expand_grid(load_grid(spec_path)), expand_grid(load_grid(spec_path))
    assert len(a) == 12 and [t.key for t in a] == [t.key for t in b] and len({t.key for t in a}) == 12


@pytest.mark.slow
def test_local_grid_completes_and_resumes(spec_path, local_store):
    store, s = local_store
    assert (s.total, s.skipped, s.ran, s.failed, s.backend) == (12, 0, 12, (), "local")
    runs = store.list_runs(status="finished")
    assert len(runs) == 12 and all(r.evaluations == 12 for r in runs)
    assert sorted({(r.motion_name, r.variant) for r in runs}) == sorted(
        (m, a) for m in ("lean", "squat") for a in ALGOS
    )
    again = run_grid(load_grid(spec_path), store, workers=2)
    assert (again.skipped, again.ran) == (12, 0) and again.run_ids == s.run_ids
    # an interrupted run (its driver died) runs again; the finished ones are skipped
    victim = s.run_ids[sorted(s.run_ids)[0]]
    with sqlite3.connect(store.db_path) as c:
        c.execute("UPDATE runs SET status='interrupted' WHERE id=?", (victim,))
    third = run_grid(load_grid(spec_path), store, workers=2)
    assert (third.skipped, third.ran, third.failed) == (11, 1, ())
    assert third.run_ids[sorted(s.run_ids)[0]] != victim
    assert len(store.list_runs(status="finished")) == 12


@pytest.mark.slow
def test_grid_cli_json(spec_path, local_store, capsys):
    store, _ = local_store
    assert cli(["grid", str(spec_path), "--store", str(store.root), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["total"] == 12 and out["skipped"] == 12 and out["ran"] == 0


@pytest.mark.slow
def test_report_has_every_column_and_plot(local_store, tmp_path, capsys):
    store, s = local_store
    ids = list(s.run_ids.values())
    store.set_label(ids[0], "success")
    store.set_label(ids[1], "failure")
    assess_run(store, ids[0], trials=6, seed=1)
    assert cli(["report", "--store", str(store.root), "-o", str(tmp_path / "rep")]) == 0
    rep = tmp_path / "rep"
    md = (rep / "summary.md").read_text()
    for col in (
        "evals",
        "min. err.",
        "avg. err.",
        "stddev",
        "torso err.",
        "joint err.",
        "| success |",
        "fall-only",
        "kept",
        "stand-still",
        "baselines",
        "labels",
        "robust",
        "paper: evals",
    ):
        assert col in md
    rows = (rep / "table.csv").read_text().splitlines()
    assert tuple(rows[0].split(",")) == COLUMNS and len(rows) == 1 + 6
    data = json.loads((rep / "summary.json").read_text())["rows"]
    assert all(r["runs"] == 2 for r in data)
    assert sum(r["labelled"] for r in data) == 2 and sum(r["assessed"] for r in data) == 1
    for motion in ("lean", "squat"):
        for ext in ("png", "svg"):
            f = rep / f"curves-{motion}-sigmoid-N4.{ext}"
            assert f.stat().st_size > 1000 and f.name in md
    assert (rep / "curves-lean-sigmoid-N4.png").read_bytes()[:4] == b"\x89PNG"


# ---------------------------------------------------------------- Ray
def crash_once(task):
    """Kill this worker process on the first attempt at one task (a marker file remembers the attempt)."""
    marker = Path(os.environ["GRID_TEST_MARKER"])
    if (
        task.config.seed == 2
        and task.config.algorithm == "xnes"
        and task.motion_label == "lean"
        and not marker.exists()
    ):
        marker.write_text(str(os.getpid()))
        os._exit(1)
    return execute_task(task)


@pytest.fixture(scope="module")
def ray_local(tmp_path_factory):
    ray = pytest.importorskip("ray")
    marker = tmp_path_factory.mktemp("marker") / "crashed"
    from ray import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        runtime_env={"env_vars": {"GRID_TEST_MARKER": str(marker)}},
    )
    yield marker
    ray.shutdown()


@pytest.mark.slow
def test_ray_grid_with_a_lost_worker_matches_local(spec_path, local_store, ray_local, tmp_path):
    """The xNES part of the grid on Ray (4 runs, one of whose workers dies once): the same keys and results as the
    local grid's."""
    spec = spec_path.parent / "grid-xnes.toml"
    spec.write_text(spec_path.read_text().replace('algorithms = ["cmaes", "xnes", "pso"]', 'algorithms = ["xnes"]'))
    store = RunStore(tmp_path / "store-ray")
    s = run_grid(load_grid(spec), store, ray="local", executor=crash_once)
    assert ray_local.exists(), "the crashing task never ran"
    assert (s.total, s.ran, s.failed, s.backend) == (4, 4, (), "ray")
    ray_runs = {r.id: r for r in store.list_runs(status="finished")}
    assert len(ray_runs) == 4
    lstore, ls = local_store
    for key, rid in s.run_ids.items():  # same keys, same physics (one thread per run): same results
        assert ray_runs[rid].best_error == pytest.approx(lstore.get_run(ls.run_ids[key]).best_error, rel=1e-9)
    again = run_grid(load_grid(spec), store, ray="local")
    assert (again.skipped, again.ran) == (4, 0)


@pytest.mark.slow
def test_robust_grid_runs_and_reports_its_setting(spec_path, tmp_path, capsys):
    spec = spec_path.parent / "robust.toml"
    spec.write_text(
        'bases = ["sigmoid"]\nnum_params = [4]\nalgorithms = ["cmaes"]\nseeds = [1]\npopsize = 6\n'
        '[budget]\nsim_time = 48.0\n[robust]\nreplays = 2\n[[motions]]\npath = "lean.npz"\n'
    )
    assert cli(["grid", str(spec), "--dry-run"]) == 0
    assert "1 runs" in capsys.readouterr().out
    store = RunStore(tmp_path / "store")
    s = run_grid(load_grid(spec), store, workers=1)
    assert s.ran == 1 and not s.failed
    (run,) = store.list_runs(status="finished")
    # 48 simulated s at 2 x 2 s per evaluation: 12 evaluations (two generations of 6)
    assert run.evaluations == 12
    write_report(store, tmp_path / "rep")
    assert "| lean | cmaes | K=2 |" in (tmp_path / "rep" / "summary.md").read_text()


@pytest.mark.slow
def test_a_stopped_grid_driver_ends_its_runs_at_once(tmp_path):
    """SIGTERM to ``nao-workbench grid`` stops it without waiting for the run in flight (it could not
    finish: 10^6 evaluations) and marks that run interrupted (failed), so a resume runs it again."""
    import contextlib
    import signal
    import subprocess
    import time

    _motion("lean", "LHipPitch", -0.4).save(tmp_path / "lean.npz")
    spec = tmp_path / "long.toml"
    spec.write_text(
        'name = "long"\nbases = ["sigmoid"]\nnum_params = [4]\nalgorithms = ["cmaes"]\nseeds = [1]\n'
        'popsize = 6\n[budget]\nevals = 1000000\n[[motions]]\npath = "lean.npz"\nname = "lean"\n'
    )
    store_dir = tmp_path / "store"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "nao_workbench.workbench.cli",
            "grid",
            str(spec),
            "--store",
            str(store_dir),
            "--workers",
            "1",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        end = time.monotonic() + 120
        while time.monotonic() < end:  # wait for the run to be in flight (its generations are not stored until it ends)
            if (store_dir / "runs.sqlite").exists():
                with contextlib.closing(sqlite3.connect(store_dir / "runs.sqlite")) as con:
                    try:
                        running = con.execute("SELECT count(*) FROM runs WHERE status='running'").fetchone()[0]
                    except sqlite3.OperationalError:  # the file exists before the driver has made its tables
                        running = 0
                if running:
                    break
            time.sleep(0.2)
        else:
            raise AssertionError("the grid's run never started")
        time.sleep(2.0)  # the worker is simulating
        proc.send_signal(signal.SIGTERM)
        _out, err = proc.communicate(timeout=60)  # before: waited for the run, i.e. forever here
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # the driver and any worker left behind
        if proc.returncode is None:
            proc.communicate()
    assert proc.returncode == 130, err
    assert "interrupted" in err
    store = RunStore(store_dir)
    try:
        (rec,) = store.list_runs()
        assert rec.status == "failed" and rec.error.startswith("interrupted"), (rec.status, rec.error)
    finally:
        store.close()
