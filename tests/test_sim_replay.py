"""Batched replay: standing, the motor model, falls, determinism, bad input (real MuJoCo physics)."""

from __future__ import annotations

import numpy as np
import pytest

from nao_workbench.sim.errors import MotionError
from nao_workbench.sim.fitness import DIVERGED_PENALTY, fitness
from nao_workbench.sim.joints import JOINT_NAMES, joint_index, upper_limits
from nao_workbench.sim.model import load_model
from nao_workbench.sim.rollout import MAX_SPEED, ControllerConfig, EpisodeConfig, ReplayEngine

J = JOINT_NAMES.index
WEIGHT = 4.6071 * 9.81


def stand_pose() -> np.ndarray:
    m = load_model()
    return m.key_qpos[m.key("stand").id][7:].copy()


@pytest.fixture(scope="module")
def engine() -> ReplayEngine:
    return ReplayEngine()


def test_stand_pose_held_10s(engine):
    frames = np.tile(stand_pose(), (500, 1))
    r = engine.replay(frames)
    assert not r.fallen[0] and not r.diverged[0]
    xy = r.qpos[0, :, :2]
    drift = np.linalg.norm(xy - xy[0], axis=1).max()
    assert drift < 0.02, f"torso drifted {drift:.4f} m"
    total = r.foot_forces[0, -50:].sum(axis=1).mean()
    assert total == pytest.approx(WEIGHT, rel=0.05)
    assert np.abs(r.joint_angles[0, -1] - frames[-1]).max() < 0.03


def test_step_command_speed_delay_and_torque(engine):
    frames = np.zeros((60, 22))
    frames[10:, J("HeadYaw")] = 1.5
    frames[10:, J("LShoulderPitch")] = 1.2
    r = engine.replay(frames, diagnostics=True)
    hy = r.joint_angles[0, :, J("HeadYaw")]
    # frame 10 is commanded in cycle 10 and acts in cycle 11: no motion at frame 10, motion at 11
    assert abs(hy[10] - hy[9]) < 1e-6
    assert hy[11] - hy[10] > 0.02
    assert r.max_joint_speed[0].max() <= MAX_SPEED * 1.01
    assert r.max_joint_speed[0, :, J("HeadYaw")].max() > 0.9 * MAX_SPEED  # the clamp is reached, not a softer limit
    assert r.max_torque[0].max() <= 10.0 + 1e-9
    assert hy[-1] == pytest.approx(1.5, abs=0.02)


def test_zero_delay_moves_in_same_cycle():
    eng = ReplayEngine(EpisodeConfig(controller=ControllerConfig(delay_cycles=0)))
    frames = np.zeros((20, 22))
    frames[10:, J("HeadYaw")] = 1.0
    hy = eng.replay(frames).joint_angles[0, :, J("HeadYaw")]
    assert hy[10] - hy[9] > 0.02


def test_leg_lift_without_weight_shift_falls_and_stand_does_not(engine):
    stand = np.tile(stand_pose(), (150, 1))
    lift = stand.copy()
    lift[20:, J("RHipPitch")] = -1.5
    lift[20:, J("RKneePitch")] = 1.5
    lift[20:, J("RHipRoll")] = -0.5
    r = engine.replay(np.stack([stand, lift]))
    assert not r.fallen[0]
    assert r.fallen[1] and r.fall_time[1] > 0.3
    f = fitness(r, stand, None)
    assert f.total[1] > 10 * f.total[0]


def test_batched_equals_single_and_repeatable():
    rng = np.random.default_rng(3)
    base = np.tile(stand_pose(), (80, 1))
    batch = np.stack([base + 0.15 * np.sin(np.linspace(0, 6, 80))[:, None] * rng.normal(size=22) for _ in range(5)])
    e2 = ReplayEngine(nthread=2)
    e1 = ReplayEngine(nthread=1)
    rb = e2.replay(batch)
    for i in range(5):
        ri = e1.replay(batch[i])
        assert np.array_equal(ri.qpos[0], rb.qpos[i]), i
        assert np.array_equal(ri.foot_forces[0], rb.foot_forces[i]), i
    again = e2.replay(batch)
    assert np.array_equal(again.qpos, rb.qpos)


def test_targets_out_of_range_are_clipped_and_reported(engine):
    frames = np.zeros((10, 22))
    frames[:, J("LKneePitch")] = upper_limits()[J("LKneePitch")] + 0.3
    r = engine.replay(frames)
    assert r.target_clip[0] == pytest.approx(0.3)
    assert r.joint_angles[0, :, J("LKneePitch")].max() <= upper_limits()[J("LKneePitch")] + 0.02


@pytest.mark.parametrize(
    "bad, message",
    [
        (np.zeros((10, 21)), "shape"),
        (np.zeros((2, 3, 10, 22)), "shape"),
        (np.zeros((0, 22)), "at least one"),
        (np.full((5, 22), np.nan), "NaN"),
    ],
)
def test_bad_targets_are_rejected_with_a_clear_message(engine, bad, message):
    with pytest.raises(MotionError, match=message):
        engine.replay(bad)


def test_unknown_joint_name_lists_valid_names():
    with pytest.raises(KeyError, match="valid joints: HeadYaw"):
        joint_index("LWristYaw")


def test_divergence_is_penalised_not_raised(engine):
    from nao_workbench.sim.rollout import Replay

    frames = np.zeros((30, 22))
    eng = ReplayEngine(model=_unstable_model())
    r = eng.replay(np.stack([frames, frames]))
    assert r.diverged.all() and r.fallen.all()
    assert np.isfinite(r.qpos).all()
    f = fitness(r, frames, None)
    assert np.all(f.total == DIVERGED_PENALTY) and f.diverged.all()
    assert isinstance(r, Replay)


def _unstable_model():
    import copy

    m = copy.copy(load_model())
    # positive velocity feedback, no torque cap: any motion grows exponentially until NaN/runaway
    m.actuator_gainprm[:, 0] = 0.0
    m.actuator_biasprm[:, 2] = 50.0
    m.actuator_forcelimited[:] = 0
    return m
