"""Perturbed replays, robustness assessments and robust (mean over K perturbed replays) optimisation."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from nao_workbench.optim.experiments.robust_problem import RobustSpec, make_run
from nao_workbench.optim.experiments.robustness import assess_motion, stored_assessments
from nao_workbench.optim.jobs import start_stored_run
from nao_workbench.optim.methods import apply_method
from nao_workbench.optim.problem import StabilisationProblem
from nao_workbench.optim.run import OptimizationRun, RunConfig, robust_perturbations
from nao_workbench.optim.store import RunStore
from nao_workbench.sim.joints import JOINT_NAMES
from nao_workbench.sim.model import load_model
from nao_workbench.sim.motion import Motion
from nao_workbench.sim.perturb import PerturbationConfig, Perturbations, PerturbedReplayEngine, sample_perturbations
from nao_workbench.sim.rollout import ReplayEngine
from nao_workbench.workbench.cli import main as cli

STAND = load_model().key_qpos[1][7:]
NBODY = load_model().nbody


def lean(frames: int = 50) -> Motion:
    a = np.tile(STAND, (frames, 1))
    a[:, JOINT_NAMES.index("LHipPitch")] -= 0.4 * np.clip(np.arange(frames) / 25 - 0.3, 0, 1)
    return Motion(a, name="lean", source="synthetic", torso=np.zeros((frames, 2)))


@pytest.fixture(scope="module")
def engine() -> PerturbedReplayEngine:
    return PerturbedReplayEngine(nthread=1)


def test_no_perturbation_is_the_nominal_replay(engine):
    t = np.repeat(lean().angles[None], 3, axis=0)
    t[1, 20:, 2] += 0.2
    nominal = ReplayEngine(nthread=1).replay(t)
    r = engine.replay_perturbed(t, Perturbations.none(3, NBODY))
    np.testing.assert_array_equal(r.qpos, nominal.qpos)
    np.testing.assert_array_equal(r.fallen, nominal.fallen)


def test_each_simulation_gets_its_own_perturbation_in_one_call(engine):
    p = Perturbations.none(5, NBODY)
    p.push_force[1] = (150.0, 0.0, 0.0)  # a hard shove for 0.1 s knocks it over
    p.push_start[1] = 10
    p.mass[2, 1:] = 1.1
    p.extra_delay[3] = 1
    p.friction[4] = 0.3
    p.joint_offset[4, JOINT_NAMES.index("LKneePitch")] = 0.05
    r = engine.replay_perturbed(np.repeat(lean().angles[None], 5, axis=0), p)
    assert r.fallen.tolist() == [False, True, False, False, False]
    for i in (2, 3, 4):
        assert np.abs(r.qpos[i] - r.qpos[0]).max() > 1e-4, f"simulation {i} was not perturbed"
    # the per-simulation model values reached the shards' batches (sims 0-2 and 3-4 on two workers)
    shards = [ids for ids in np.array_split(np.arange(5), min(engine.workers, 5)) if len(ids)]
    where = {int(sim): (k, j) for k, ids in enumerate(shards) for j, sim in enumerate(ids)}
    (k2, j2), (k4, j4) = where[2], where[4]
    b2, b4 = engine._pbatches[(k2, len(shards[k2]))], engine._pbatches[(k4, len(shards[k4]))]
    assert b2.expanded("body_mass")[j2, 1] == pytest.approx(1.1 * load_model().body_mass[1])
    assert b4.expanded("geom_friction")[j4, 0, 0] == pytest.approx(0.3 * load_model().geom_friction[0, 0])


def test_sampling_ranges_and_validation():
    cfg = PerturbationConfig(friction=(0.5, 1.5), mass=0.2, joint_offset=0.05, extra_delay=1, push_force=10.0)
    p = sample_perturbations(cfg, 200, 50, NBODY, np.random.default_rng(0))
    assert p.friction.min() >= 0.5 and p.friction.max() <= 1.5
    assert np.all(np.abs(p.mass - 1) <= 0.2) and np.all(p.mass[:, 0] == 1)
    assert np.abs(p.joint_offset).max() <= 0.05 and set(p.extra_delay.tolist()) == {0, 1}
    assert np.linalg.norm(p.push_force, axis=1).max() <= 10.0 and p.push_start.max() < 50
    for bad in (dict(friction=(0.0, 1.0)), dict(mass=1.5), dict(extra_delay=3), dict(push_force=-1.0)):
        with pytest.raises(ValueError):
            PerturbationConfig(**bad)


def test_robust_problem_batches_p_times_k_with_common_perturbations():
    engine = PerturbedReplayEngine(nthread=1)
    sets = robust_perturbations(4, 50, NBODY, seed=3)
    assert sets.size == 4 and sets.friction[0] == 1.0 and not sets.joint_offset[0].any()  # the nominal world first
    plain = StabilisationProblem(lean(), RunConfig(num_params=4).spec, engine=engine, early_stop=True, fall_check=1.0)
    prob = StabilisationProblem(
        lean(), RunConfig(num_params=4).spec, engine=engine, early_stop=True, fall_check=1.0, perturbations=sets
    )
    x = np.repeat(prob.x0()[None], 3, axis=0)
    ev = prob.evaluate(x)
    assert ev.terms.total.shape == (3,) and ev.replay.batch_size == 3 and ev.terms.fallen_share.shape == (3,)
    assert np.all(ev.terms.total == ev.terms.total[0])  # same candidate, same K worlds
    assert prob.episode_time == pytest.approx(4 * plain.episode_time)
    again = prob.evaluate(x[:1])  # fixed sets: the objective is deterministic
    assert again.terms.total[0] == ev.terms.total[0]
    # the returned replay is the nominal one: it equals the plain problem's replay
    np.testing.assert_array_equal(ev.replay.joint_angles[0], plain.evaluate(x[:1]).replay.joint_angles[0])
    # the perturbed worlds count: the mean differs from the nominal fitness
    assert ev.terms.total[0] != plain.evaluate(x[:1]).terms.total[0]
    noisy = OptimizationRun(
        lean(), RunConfig(num_params=4, budget_evals=8, robust_replays=4), engine=engine, resample=True
    ).problem
    assert noisy.evaluate(x[:1]).terms.total[0] != noisy.evaluate(x[:1]).terms.total[0]
    with pytest.raises(Exception, match="PerturbedReplayEngine"):
        StabilisationProblem(lean(), RunConfig(num_params=4).spec, engine=ReplayEngine(nthread=1), perturbations=sets)


@pytest.mark.slow
def test_robustness_command_records_the_share(tmp_path, capsys):
    store = RunStore(tmp_path / "store")
    job = start_stored_run(
        store, lean(), RunConfig(num_params=4, popsize=6, budget_evals=12), engine=ReplayEngine(nthread=1)
    )
    job.execute()
    assert cli(["robustness", job.run_id, "--trials", "12", "--seed", "5", "--store", str(store.root), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["trials"] == 12 and 0.0 <= out["share_up"] <= 1.0
    rec = stored_assessments(store)[job.run_id]
    assert rec[-1]["share_up"] == out["share_up"] and rec[-1]["trials"] == 12
    assert cli(["robustness", job.run_id, "--trials", "0", "--store", str(store.root)]) == 2
    assert "trials must be an integer within 1..10000" in capsys.readouterr().err
    assert cli(["robustness", "nope", "--store", str(store.root)]) == 2


@pytest.mark.slow
def test_robust_optimization_stays_up_more_often_on_the_arabesque(mocap_dir):
    pytest.importorskip("nao_workbench.mapping.retarget")
    from nao_workbench.mapping.source import load_motion_source

    m = load_motion_source(str(mocap_dir / "cmu" / "05_14.bvh"), start=3.9, end=4.9)
    cfg = apply_method(
        RunConfig(basis="sigmoid", num_params=5, algorithm="cmaes", popsize=10, budget_evals=300, seed=1), "paper"
    )  # one replay per candidate, against the same method with 8
    # harder than the defaults: with 4 N pushes and 0.03 rad offsets the plain result already stays
    # up in ~94 % of replays, which leaves nothing to show
    hard = PerturbationConfig(push_force=20.0, joint_offset=0.06, extra_delay=2)
    t0 = time.perf_counter()
    plain = make_run(m, cfg, nthread=0).run()
    robust = make_run(m, cfg, RobustSpec(replays=8, seed=1, perturbation=hard), nthread=0).run()
    eng = PerturbedReplayEngine()
    share_plain = assess_motion(plain.best_motion, m, trials=100, seed=123, engine=eng, perturbation=hard).share_up
    share_robust = assess_motion(robust.best_motion, m, trials=100, seed=123, engine=eng, perturbation=hard).share_up
    print(
        f"arabesque, M = 100: plain stays up {share_plain:.0%}, robust (K = 8) {share_robust:.0%}; "
        f"{time.perf_counter() - t0:.0f} s"
    )
    assert share_robust > share_plain
