"""The success test on real captures: baselines fail, a half kick fails, the capture on a Nao that
cannot fall passes; early stop of fallen candidates; the store keeps the verdict (old stores too)."""

from __future__ import annotations

import json
import sqlite3
import tomllib

import numpy as np
import pytest
from conftest import REPO

from nao_workbench.mapping.retarget import MappingOptions, map_capture
from nao_workbench.optim.basis import BasisSpec, TraceModel
from nao_workbench.optim.problem import led_angles
from nao_workbench.optim.success import DEGRADATIONS, SuccessCriteria, assess, capture_pelvis, degraded_targets
from nao_workbench.sim.fitness import FALLEN_TORSO_ERROR, fitness
from nao_workbench.sim.joints import LEG_JOINTS, joint_indices
from nao_workbench.sim.metrics import reference_features
from nao_workbench.sim.model import AGENT_CYCLE
from nao_workbench.sim.robots import ROBOTS
from nao_workbench.sim.rollout import ReplayEngine
from nao_workbench.sim.welded import capture_welded_engine, welded_torso_model

KICK = ("bandai-namco/dataset-1_kick_normal_001.bvh", 1.2, 3.4)  # stand, right side kick, stand
ARABESQUE = ("cmu/05_14.bvh", 3.9, 5.3)  # stand on the right leg, left leg high behind, down
LEAD = int(round(ROBOTS["simspark"].command_lead / AGENT_CYCLE))  # the led capture: ours commands 80 ms ahead


@pytest.fixture(scope="module")
def engines():
    return ReplayEngine(), ReplayEngine(model=welded_torso_model())


def _motion(mocap_dir, seg):
    f, a, b = seg
    return map_capture(mocap_dir / f, start=a, end=b, options=MappingOptions(sole_parallel=True))


def _half(motion):
    """The moving leg's angles halved: the same motion at half height."""
    ref = reference_features(motion)
    half = motion.angles.copy()
    idx = joint_indices([j for j in LEG_JOINTS if j[0] == ref.moving_leg[0].upper()])
    half[:, idx] *= 0.5
    return half


@pytest.mark.slow
@pytest.mark.parametrize("seg", [KICK, ARABESQUE], ids=["bandai-kick", "cmu-arabesque"])
def test_baselines_and_half_motion_fail_and_capture_on_welded_nao_passes(mocap_dir, engines, seg):
    """On the real Nao (with the margin) and on the Nao welded to the captured pelvis's path (the one-replay verdict:
    the perturbed worlds cannot move the weld's anchor). The welded replays are led by the profile's command lead, as
    ``ours`` commands them; the upright weld of before removes the lean, which the success test now judges."""
    real, _ = engines
    motion = _motion(mocap_dir, seg)
    welded = capture_welded_engine(motion, pelvis=capture_pelvis(motion))
    fit = TraceModel.fit(BasisSpec("sigmoid", 8), motion.angles, LEG_JOINTS).traces()
    on_real = assess(motion, {"captured": motion.angles, "half": _half(motion)}, engine=real, fit=fit).verdicts
    on_welded = assess(
        motion,
        {"captured": led_angles(motion.angles, LEAD), "half": led_angles(_half(motion), LEAD)},
        engine=welded,
        fit=fit,
        criteria=SuccessCriteria(margin_replays=0),
    ).verdicts
    # the trivial baselines never succeed, on either robot
    for v in (on_real, on_welded):
        assert not v["stand_still"].success and not v["hold_frame0"].success
        assert v["stand_still"].kept_ratio == pytest.approx(1.0)
    assert not on_real["stand_still"].fallen_extended  # it fails for the motion, not for a fall
    # the captured motion falls on the real Nao; on one that cannot fall it is kept and succeeds
    assert on_real["captured"].fallen_extended and not on_real["captured"].success
    assert on_welded["captured"].success, on_welded["captured"].reasons
    # half the kick is not the kick, although it stays up on the welded Nao and its kept ratio is small
    half = on_welded["half"]
    assert not half.fallen_extended and not half.success
    assert half.kept_ratio < SuccessCriteria().max_kept_ratio  # the ratio alone would have passed it
    assert any("captured range" in r or "lift" in r for r in half.reasons)


def _catalogue() -> dict[str, tuple[str, float, float]]:
    """The catalogue's motions (``examples/paper-tables.toml``): name -> (path under ../shared/mocap, start, end)."""
    spec = tomllib.loads((REPO / "examples" / "paper-tables.toml").read_text())
    return {m["name"]: (m["path"].split("shared/mocap/")[1], m["start"], m["end"]) for m in spec["motions"]}


@pytest.mark.parametrize("name", list(_catalogue()))
def test_the_welded_capture_passes_and_every_degraded_version_fails(mocap_dir, name):
    """Issue 21 part 3's acceptance on every catalogue motion: the led capture replayed on the Nao welded to the
    captured pelvis's path passes the whole test (criteria 1-4 and the new ones: every leg joint's range, each lift,
    planted feet, the lean, torso error, MPJPE), and half amplitude, one leg's motion removed, the lift removed, the
    lean removed (the torso held upright), frozen at frame 0 and time-reversed each fail on a criterion that judges
    the motion (not only a fall). About 3 s a motion (7 replays)."""
    motion = _motion(mocap_dir, _catalogue()[name])
    pelvis = capture_pelvis(motion)
    engines = {u: capture_welded_engine(motion, pelvis=pelvis, upright=u) for u in (False, True)}
    led = led_angles(motion.angles, LEAD)
    nominal = SuccessCriteria(margin_replays=0)
    captured = assess(motion, {"captured": led}, engine=engines[False], criteria=nominal).verdicts["captured"]
    assert captured.success, captured.reasons
    assert {c.key.split(":")[0] for c in captured.checks} >= {
        "range",
        "planted",
        "slide",
        "lean",
        "mpjpe",
        "torso_error",
    }
    degraded = degraded_targets(motion, led)
    assert set(degraded) >= set(DEGRADATIONS) - {"no_lift"}
    assert ("no_lift" in degraded) == any(p.lifted for p in reference_features(motion).feet)
    for version, (targets, upright) in degraded.items():
        v = assess(motion, {version: targets}, engine=engines[upright], criteria=nominal).verdicts[version]
        failed = [c for c in v.checks if not c.kept]
        assert not v.success and any(c.kind == "motion" for c in failed), (name, version, v.reasons)
    no_lean = assess(motion, {"x": led}, engine=engines[True], criteria=nominal).verdicts["x"]
    assert "lean" in [c.key for c in no_lean.checks if not c.kept]  # every catalogue motion leans 10 deg or more


def test_extra_hold_catches_a_late_fall(engines):
    """A motion standing through the paper's 0.5 s hold but falling in the 2 s after is no success."""
    from nao_workbench.sim.motion import Motion

    real, _ = engines
    T = 50  # 1 s: stand, then tip the ankles 0.2 rad forward over the last 0.2 s
    angles = np.zeros((T, 22))
    angles[:, joint_indices(["LAnklePitch", "RAnklePitch"])] = (
        0.2 * np.clip((np.arange(T) - (T - 10)) / 10, 0, 1)[:, None]
    )
    motion = Motion(angles=angles, name="tip-over")
    v = assess(motion, {"tip": angles}, engine=real, criteria=SuccessCriteria(margin_replays=0)).verdicts["tip"]
    w = assess(
        motion, {"tip": angles}, engine=real, criteria=SuccessCriteria(extra_hold=0.0, margin_replays=0)
    ).verdicts["tip"]
    assert not v.metrics.fallen and not w.metrics.fallen  # it stands through motion + hold
    assert v.fallen_extended and v.fall_time_extended > 1.5 and not v.success
    assert v.reasons == ("falls within 2 s after the hold",)
    assert not w.fallen_extended and w.success  # without the extra hold it would have passed
    # with the margin test too, its perturbed replays fall as well, and the verdict says so
    m = assess(motion, {"tip": angles}, engine=real, margin_for=("tip",)).verdicts["tip"]
    assert m.reasons[0] == "falls within 2 s after the hold" and m.standing_share == 0.0
    assert m.reasons[1].startswith("passes in 0% of 50 perturbed replays")


def test_early_stop_changes_only_fallen_candidates(mocap_dir):
    """Stopping fallen candidates' physics leaves every standing candidate bit for bit the same."""
    motion = _motion(mocap_dir, KICK)
    stand = motion.angles.copy()
    stand[:, joint_indices(LEG_JOINTS)] = 0.0
    targets = np.stack([motion.angles, stand, motion.angles * 0.8])
    eng = ReplayEngine()
    full = eng.replay(targets)
    fast = eng.replay(targets, stop_fallen=True)
    assert full.fallen[0] and not full.fallen[1]
    np.testing.assert_array_equal(full.fallen, fast.fallen)
    np.testing.assert_array_equal(full.qpos[1], fast.qpos[1])
    # a stopped candidate's records repeat its state at the fall
    f0 = int(round(fast.fall_time[0] / 0.02)) - 1
    np.testing.assert_array_equal(fast.qpos[0, f0 + 1], fast.qpos[0, -1])
    assert not np.array_equal(full.qpos[0, -1], fast.qpos[0, -1])
    t_full = fitness(full, motion.angles, motion.torso)
    t_fast = fitness(fast, motion.angles, motion.torso, fall_penalty=1.0)
    assert t_fast.total[1] == t_full.total[1]
    assert t_fast.penalty[0] > 0 and t_fast.penalty[1] == 0
    assert t_fast.total[0] > t_full.total[1]  # the fallen candidate still ranks behind the standing one


def test_a_stopped_fallen_candidate_is_charged_like_a_full_replay(mocap_dir):
    """The early-stop charge (torso of a robot lying down from the fall on) costs a stopped fallen
    candidate about what the paper's full replay charges it; the frozen state's own torso error
    (the rule before) charges it about half, which ranked fallen candidates too close to standing ones."""
    motion = _motion(mocap_dir, KICK)
    rng = np.random.default_rng(0)
    targets = np.stack(
        [motion.angles, motion.angles * 0.8] + [motion.angles + 0.1 * rng.standard_normal(22) for _ in range(4)]
    )
    eng = ReplayEngine()
    full, fast = eng.replay(targets), eng.replay(targets, stop_fallen=True)
    assert full.fallen.all()
    paper = fitness(full, motion.angles, motion.torso, fall_penalty=1.0).total
    held = fitness(fast, motion.angles, motion.torso, fall_penalty=1.0).total
    lying = fitness(fast, motion.angles, motion.torso, fall_penalty=1.0, fallen_torso=FALLEN_TORSO_ERROR)
    ratio = lying.total / paper
    assert np.all(np.abs(ratio - 1) < 0.25), ratio
    assert np.all(held / paper < 0.75), held / paper
    # the charge replaces the torso error from the fall frame on, nothing before it
    cut = fitness(fast, motion.angles, motion.torso, fallen_torso=1e3)
    assert np.all(cut.torso > lying.torso) and np.array_equal(cut.joint, lying.joint)


@pytest.mark.slow
def test_store_migrates_old_files_and_keeps_the_verdict(tmp_path, mocap_dir):
    from nao_workbench.optim.run import OptimizationRun, RunConfig
    from nao_workbench.optim.store import RunStore

    # a store written before the success columns existed
    store = RunStore(tmp_path)
    motion = _motion(mocap_dir, KICK).segment(0.0, 0.6)
    old_id = store.create_run(motion, RunConfig(budget_evals=50))
    store.close()
    con = sqlite3.connect(tmp_path / "runs.sqlite")
    for col in ("success", "fallen_extended", "kept_ratio", "assessment"):
        con.execute(f"ALTER TABLE runs DROP COLUMN {col}")
    con.commit()
    con.close()
    store = RunStore(tmp_path)
    old = store.get_run(old_id)
    assert old.success is None and old.kept_ratio is None and old.assessment is None
    from nao_workbench.optim.methods import apply_method

    cfg = apply_method(RunConfig(budget_evals=50, popsize=10), "ours")
    res = OptimizationRun(motion, cfg).run()
    run_id = store.create_run(motion, cfg)
    store.finish_run(run_id, res)
    rec = store.get_run(run_id)
    assert rec.success == res.success and rec.kept_ratio == pytest.approx(
        res.assessment["verdicts"]["result"]["kept_ratio"]
    )
    assert set(rec.assessment["verdicts"]) == {"result", "stand_still", "hold_frame0", "fit"}
    assert rec.config.method() == "ours"
    json.dumps(rec.assessment, allow_nan=False)


@pytest.mark.slow
def test_cli_optimize_json_carries_the_success_test(tmp_path, capsys, mocap_dir):
    from nao_workbench.workbench.cli import main as cli

    f, a, _ = KICK
    rc = cli(
        [
            "optimize",
            str(mocap_dir / f),
            "--start",
            str(a),
            "--end",
            str(a + 1.0),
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
    assert out["method"] == "ours" and isinstance(out["success"], bool)
    assert set(out["baselines"]) == {"stand_still", "hold_frame0", "fit"}
    assert out["baselines"]["stand_still"]["kept_ratio"] == pytest.approx(1.0)
    for key in ("mpjpe_mm", "skate_mm_s", "penetration_mm", "features", "fallen_extended"):
        assert key in out["metrics"]
    assert out["reference_features"]["moving_leg"] == "right"
    assert cli(["runs", "--store", str(tmp_path / "s"), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows[0]["success"] == out["success"] and rows[0]["kept_ratio"] == pytest.approx(out["kept_ratio"])
