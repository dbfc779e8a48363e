"""One way to ask for a run (issue 22): the request, its command line and its defaults, the same from
the command line, the web app's settings, a grid spec and ``RunConfig()``."""

from __future__ import annotations

import dataclasses
from dataclasses import replace

import numpy as np
import pytest

from nao_workbench.optim.experiments.grid import parse_grid
from nao_workbench.optim.methods import DEFAULT_METHOD, get_method, method_of
from nao_workbench.optim.request import RunRequest, parse_command_line, request_of_run
from nao_workbench.optim.run import RunConfig
from nao_workbench.optim.settings import RUN_SETTINGS, RunConfigError, robot_setting
from nao_workbench.optim.store import RunStore
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.motion import Motion
from nao_workbench.workbench.state import RunSettings

# A value other than the default for every field of a request (each is changed alone, then all at once).
CHANGED = {
    "start": 0.25,
    "end": 3.125,
    "units": "cm",
    "joint_map": "rig map.toml",
    "smooth_hz": 6.0,
    "ankles": "zero",
    "shared_hip_yaw_pitch": True,
    "method": "paper",
    "robot": "nao-h25",
    "basis": "polynomial",
    "num_params": 5,
    "algorithm": "pso",
    "popsize": 12,
    "sigma0": 0.1 / 3,
    "budget_evals": 777,
    "seed": 42,
    "arms": True,
    "store": "/tmp/a store",
    "budget_sim_time": 30.5,
}


@pytest.mark.parametrize("name", sorted(CHANGED))
def test_every_setting_round_trips_through_the_command_line(name):
    r = RunRequest("demo:kick", **{name: CHANGED[name]})
    assert parse_command_line(r.argv()) == r
    assert parse_command_line(r.argv()).config() == r.config()


def test_all_settings_at_once_and_xnes_adaptation_round_trip():
    every = {k: v for k, v in CHANGED.items() if k != "budget_sim_time"}
    r = RunRequest("/data/my capture.bvh", **every)
    assert parse_command_line(r.argv()) == r
    x = RunRequest("demo:kick", algorithm="xnes", adaptation_sampling=False, budget_sim_time=12.0)
    assert parse_command_line(x.argv()) == x and x.config().options == {"adaptation_sampling": False}
    assert "'/data/my capture.bvh'" in r.command_line()  # quoted for the shell


@pytest.mark.parametrize(
    "changes",
    [
        {"robot": "nao-h25:hulks"},
        {"robot": "nao-h25:derived"},
        {"robot": "nao-h25", "all_servo_variants": True},
        {
            **{k: v for k, v in CHANGED.items() if k != "budget_sim_time"},
            "robot": "nao-h25:hulks",
            "all_servo_variants": True,
        },
    ],
)
def test_servo_variants_round_trip_through_the_command_line(changes):
    r = RunRequest("demo:kick", **changes)
    assert parse_command_line(r.argv()) == r
    assert parse_command_line(r.argv()).config() == r.config()
    assert r.config().all_servo_variants is bool(changes.get("all_servo_variants"))
    assert ("--all-servo-variants" in r.argv()) is bool(changes.get("all_servo_variants"))


def test_one_budget_rule():
    assert RunRequest("demo:kick").config().budget_evals == RUN_SETTINGS["budget_evals"].default
    assert RunRequest("demo:kick", budget_sim_time=60.0).config().budget_evals is None
    with pytest.raises(RunConfigError, match="give one budget"):
        RunRequest("demo:kick", budget_evals=100, budget_sim_time=60.0).config()
    with pytest.raises(RunConfigError, match="give one budget"):
        RunConfig(budget_evals=100, budget_sim_time=60.0)
    with pytest.raises(RunConfigError, match="give one budget"):
        parse_command_line(["demo:kick", "--budget", "10", "--sim-time", "5"]).config()
    web = RunSettings(values={**RunSettings().values, "budget_sim_time": 60.0})
    assert web.config().budget_sim_time == 60.0 and web.config().budget_evals is None
    with pytest.raises(RunConfigError, match="give one budget: Budget \\(evaluations\\)"):
        RunSettings(values={**RunSettings().values, "budget_sim_time": 60.0, "budget_evals": 10}).config()
    with pytest.raises(WorkbenchError, match="give exactly one of evals"):
        parse_grid(
            {
                "bases": ["sigmoid"],
                "num_params": [4],
                "algorithms": ["cmaes"],
                "seeds": [1],
                "budget": {"evals": 10, "sim_time": 5.0},
                "motions": [{"path": __file__}],
            },
            file="g.toml",
        )


def test_the_front_ends_agree_on_the_default_method_and_mapping(tmp_path):
    grid = parse_grid(
        {
            "bases": ["sigmoid"],
            "num_params": [4],
            "algorithms": ["cmaes"],
            "seeds": [1],
            "budget": {"evals": 10},
            "motions": [{"path": __file__}],
        },
        file="g.toml",
    )
    cli = parse_command_line(["demo:kick"])
    web = RunSettings()
    assert grid.methods == (DEFAULT_METHOD,) == ("ours",)
    assert method_of(RunConfig()) == method_of(cli.config()) == method_of(web.config()) == DEFAULT_METHOD
    # the front ends end a run at its first success; a RunConfig made in Python (a grid's, a bench's) spends its budget
    assert replace(RunConfig(), stop_at_success=True) == cli.config() == web.config()
    assert cli.sole_parallel is get_method(DEFAULT_METHOD).sole_parallel is True
    assert parse_command_line(["demo:kick", "--method", "paper"]).mapping().sole_parallel is False
    assert parse_command_line(["demo:kick", "--method", "paper", "--ankles", "sole-parallel"]).mapping().sole_parallel
    assert parse_command_line(["demo:kick", "--sole-parallel"]).ankles == "sole-parallel"  # the older flag still reads


def test_bad_requests_name_the_field():
    with pytest.raises(WorkbenchError, match="valid methods: paper, ours"):
        RunRequest("demo:kick", method="best")
    with pytest.raises(RunConfigError, match="ankles 'flat' is unknown; valid: sole-parallel, zero"):
        RunRequest("demo:kick", ankles="flat")  # type: ignore[arg-type]
    with pytest.raises(RunConfigError, match="xnes algorithm only"):
        RunRequest("demo:kick", adaptation_sampling=True)
    with pytest.raises(RunConfigError, match="num_params"):
        RunRequest("demo:kick", num_params=0).config()


def test_a_stored_run_repeats_as_its_request(tmp_path):
    store = RunStore(tmp_path / "store")
    motion = Motion(
        np.zeros((60, 22)),
        name="demo:kick",
        source="demo:kick",
        meta={"mapping": {"options": {"sole_parallel": False}}},
    )
    asked = RunRequest(
        "demo:kick",
        start=0.5,
        end=1.5,
        method="paper",
        algorithm="xnes",
        adaptation_sampling=True,
        budget_evals=40,
        seed=3,
        arms=True,
    )
    rid = store.create_run(motion, asked.config(), segment={"start": 0.5, "end": 1.5})
    again = request_of_run(store.get_run(rid), motion.meta)
    assert again == asked
    assert parse_command_line(again.argv()) == asked
    ours = dataclasses.replace(asked, method="ours", ankles="zero")  # ankles other than the method's are said
    rid2 = store.create_run(motion, ours.config(), segment={"start": 0.5, "end": 1.5})
    assert request_of_run(store.get_run(rid2), motion.meta) == ours


def test_a_booster_robot_on_a_nao_command_names_the_league_command():
    with pytest.raises(ValueError, match="nao-workbench league optimize CAPTURE --robot booster-k1"):
        robot_setting("booster-k1")
