"""League runs in the run store: listed by ``runs``, reported by robot by ``report``, run by grids (real MuJoCo on the
Booster T1 / K1).

Fast: a real run written to the store's ``league/`` is listed and reported beside its baselines; a damaged folder is
named and does not hide the others; a run whose process is gone reads as interrupted; the default folder name is
safe and a finished run is not overwritten without ``--force``; grid specs with league robots are validated.
``slow``: a grid of the leg lift on the K1 runs into league folders, is listed and reported, and resumes.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys

import pytest
from league_support import slow_squat

from nao_workbench.optim.experiments.grid import GridSpecError, parse_grid
from nao_workbench.optim.experiments.league_grid import expand_league_grid
from nao_workbench.optim.league.listing import default_run_name, league_dir, list_league_runs, read_league_run
from nao_workbench.optim.league.problem import LeagueProblemCfg
from nao_workbench.optim.league.result import RESULT_JSON
from nao_workbench.optim.league.run import LeagueRunCfg, run_league
from nao_workbench.sim.pd_replay import PDReplayEngine
from nao_workbench.workbench.cli import main

LEG_LIFT = ("cmu/CMU_13_29.bvh", 22.9, 24.75)


@pytest.fixture(scope="module")
def squat_store(tmp_path_factory):
    """A run store whose ``league/`` holds one real T1 run of the slow squat (it passes at its start)."""
    root = tmp_path_factory.mktemp("store")
    engine = PDReplayEngine("booster-t1", nthread=2)
    cfg = LeagueRunCfg(problem=LeagueProblemCfg(worlds=2), evals=8, popsize=4, seed=3)
    folder = league_dir(root) / default_run_name("slow squat", "booster-t1", 3)
    result = run_league(slow_squat("booster-t1"), cfg, out=folder, engine=engine, name="slow squat")
    engine.close()
    return root, folder, result


def test_a_league_run_is_listed_and_reported_by_robot(squat_store, tmp_path, capsys):
    root, folder, result = squat_store
    assert folder.name == "slow_squat-booster-t1-s3"  # a safe folder name, whatever the motion's name
    rec = read_league_run(folder)
    assert (rec.motion_name, rec.robot, rec.seed, rec.status) == ("slow squat", "booster-t1", 3, "done")
    assert rec.success is True and rec.margin == result.verdict.margin_share and rec.first_success_evals == 0
    passing = tuple(k for k, v in result.baselines.items() if v.success)
    assert rec.baselines_passing == passing and "captured" in passing  # the squat as captured passes too
    assert "stand_still" not in passing and rec.server_stands is None  # not played on the server
    # runs: the league run beside the store's (empty) Nao runs, in the table and in --json
    assert main(["runs", "--store", str(root)]) == 0
    out = capsys.readouterr().out
    assert "slow_squat-booster-t1-s3" in out and "booster-t1" in out and "league run" in out
    assert main(["runs", "--store", str(root), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [(r["kind"], r["robot"], r["success"]) for r in rows] == [("league", "booster-t1", True)]
    # report: the league section, grouped by robot, with the baselines beside the result
    report = tmp_path / "report"
    assert main(["report", "--store", str(root), "-o", str(report)]) == 0
    md = (report / "summary.md").read_text()
    assert "## League robots (RCSSServerMJ)" in md and "### booster-t1" in md
    line = next(ln for ln in md.splitlines() if ln.startswith("| slow squat |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[1:3] == ["1", "1/1"] and cells[6] == "0 / " + f"{result.first_success['wall_s']:.0f}"
    assert cells[7] == ", ".join(sorted(passing)) and cells[8] == "-"  # the baselines beside it; not played
    assert cells[-1] == "sigmoid 8, cmaes" and "booster-t1: 1 of 1 runs pass, on 1 of 1 motions." in md
    js = json.loads((report / "summary.json").read_text())
    assert js["rows"] == [] and js["league"][0]["successes"] == 1 and js["league"][0]["seeds"] == [3]
    assert (report / "league.csv").read_text().splitlines()[0].startswith("robot,motion,runs,successes,margin")
    # --robot picks a league robot; another robot has nothing to report; an unknown one lists both kinds
    assert main(["report", "--store", str(root), "-o", str(report), "--robot", "booster-t1"]) == 0
    assert main(["report", "--store", str(root), "-o", str(report), "--robot", "booster-k1"]) == 2
    assert "no finished runs on robot booster-k1" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["report", "--store", str(root), "-o", str(report), "--robot", "booster-t2"])
    assert "or a league robot: booster-t1, booster-k1" in capsys.readouterr().err


def test_a_damaged_or_orphaned_run_is_named_and_hides_nothing(squat_store, tmp_path):
    root, folder, _ = squat_store
    other = tmp_path / "more"
    (other / "broken").mkdir(parents=True)
    (other / "broken" / RESULT_JSON).write_text('{"format": "nao-workbench-league-result", "cfg": {"seed": "x"')
    (other / "not-a-run").mkdir()  # no result.json: skipped, not an error
    # a run left "running" by a process that is gone (this host, a pid that has exited) reads as interrupted
    meta = json.loads((folder / RESULT_JSON).read_text())
    gone = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True, check=True
    )
    meta.update(status="running", pid=int(gone.stdout), host=socket.gethostname())
    (other / "orphan").mkdir()
    (other / "orphan" / RESULT_JSON).write_text(json.dumps(meta))
    meta.update(pid=os.getpid())
    (other / "alive").mkdir()
    (other / "alive" / RESULT_JSON).write_text(json.dumps(meta))
    records, problems = list_league_runs(league_dir(root), other, tmp_path / "missing")
    assert {r.id: r.status for r in records} == {
        "slow_squat-booster-t1-s3": "done",
        "orphan": "interrupted",
        "alive": "running",
    }
    assert len(problems) == 1 and "broken" in problems[0] and "cannot read it" in problems[0]


def test_run_names_are_safe_and_a_finished_run_is_kept(mocap_dir, squat_store, capsys):
    assert default_run_name("../a b/c", "booster-k1", 2, 1.5, None) == "a_b_c-1.5-end-booster-k1-s2"
    assert default_run_name("leg", "booster-t1", 1, 22.9, 24.75) == "leg-22.9-24.75-booster-t1-s1"
    _, folder, _ = squat_store
    path, start, end = LEG_LIFT
    argv = ["league", "optimize", str(mocap_dir / path), "--robot", "booster-k1", "--start", str(start)]
    argv += ["--end", str(end), "--out", str(folder)]
    before = (folder / RESULT_JSON).read_bytes()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "holds a league run already" in err and "--force" in err
    assert (folder / RESULT_JSON).read_bytes() == before


def _spec(mocap_dir, **extra) -> dict:
    path, start, end = LEG_LIFT
    doc = {
        "name": "k1 lift",
        "motions": [{"path": str(mocap_dir / path), "name": "leg", "start": start, "end": end}],
        "bases": ["sigmoid"],
        "num_params": [8],
        "algorithms": ["cmaes"],
        "seeds": [1],
        "popsize": 4,
        "budget": {"evals": 4},
        "robots": ["booster-k1"],
    }
    doc.update(extra)
    return doc


def test_grid_specs_with_league_robots_are_checked(mocap_dir, tmp_path):
    spec = parse_grid(_spec(mocap_dir, robots=["simspark", "booster-k1"]), file="g.toml")
    assert spec.nao_robots == ("simspark",) and spec.league_robots == ("booster-k1",) and spec.size == 2
    with pytest.raises(GridSpecError, match=r"robots\[0\].*or a league robot: booster-t1, booster-k1"):
        parse_grid(_spec(mocap_dir, robots=["booster-t2"]), file="g.toml")
    with pytest.raises(GridSpecError, match="budget.sim_time: league robots"):
        parse_grid(_spec(mocap_dir, budget={"sim_time": 100.0}), file="g.toml")
    nao_file = tmp_path / "m.npz"
    assert main(["map", str(mocap_dir / LEG_LIFT[0]), "--start", "22.9", "--end", "24.75", "-o", str(nao_file)]) == 0
    bad = parse_grid(_spec(mocap_dir, motions=[{"path": str(nao_file), "name": "m"}]), file="g.toml")
    with pytest.raises(GridSpecError, match=r"g.toml: motions\[0\] \(m\) on booster-k1: a Nao motion file"):
        expand_league_grid(bad)


@pytest.mark.slow
def test_a_grid_on_the_k1_runs_into_league_folders_and_resumes(mocap_dir, tmp_path, capsys):
    spec = tmp_path / "grid.toml"
    doc = _spec(mocap_dir)
    lines = [f"{k} = {json.dumps(v)}" for k, v in doc.items() if k not in ("motions", "budget")]
    lines += ["[budget]", "evals = 4", "[[motions]]"]
    lines += [f"{k} = {json.dumps(v)}" for k, v in doc["motions"][0].items()]
    spec.write_text("\n".join(lines) + "\n")
    store = tmp_path / "store"
    assert main(["grid", str(spec), "--store", str(store), "--dry-run"]) == 0
    assert "booster-k1 (league)" in capsys.readouterr().out
    assert main(["grid", str(spec), "--store", str(store), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["league"]["ran"] == 1 and not out["league"]["failed"] and out["league"]["evaluations"] == 4
    assert out["ran"] == 0  # no Nao robot in the spec
    (folder,) = (league_dir(store) / "k1_lift").iterdir()
    rec = read_league_run(folder)
    assert folder.name.startswith("leg-booster-k1-sigmoid8-cmaes-s1-")
    assert (rec.motion_name, rec.robot, rec.status, rec.evals) == ("leg", "booster-k1", "done", 4)
    meta = json.loads((folder / RESULT_JSON).read_text())
    assert meta["cfg"]["stop_at_success"] is False and meta["cfg"]["popsize"] == 4  # the spec's settings
    assert not rec.success and rec.baselines_passing == ()  # 4 evaluations do not stabilise the lift
    # a second call finds it done; the report lists it under the K1
    assert main(["grid", str(spec), "--store", str(store), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["league"]["skipped"] == 1
    assert main(["report", "--store", str(store), "-o", str(tmp_path / "report")]) == 0
    md = (tmp_path / "report" / "summary.md").read_text()
    assert "### booster-k1" in md and "| leg | 1 | 0/1 |" in md
