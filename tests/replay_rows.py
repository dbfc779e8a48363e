"""A :class:`sim.rollout.Replay` made by hand, for tests of the fitness charges (no physics)."""

from __future__ import annotations

import numpy as np

from nao_workbench.sim.rollout import Replay


def replay_of(qpos: np.ndarray) -> Replay:
    """A replay of (B, F, 7 + 22) ``qpos`` rows (the joint angles their last 22 columns), standing and upright."""
    B, F, _ = qpos.shape
    z = np.zeros((B, F))
    return Replay(
        qpos=qpos,
        joint_angles=qpos[:, :, 7:],
        torso_rpy=np.zeros((B, F, 3)),
        torso_height=z,
        foot_forces=np.zeros((B, F, 2)),
        fallen=np.zeros(B, dtype=bool),
        fall_time=np.full(B, np.nan),
        diverged=np.zeros(B, dtype=bool),
        target_clip=np.zeros(B),
        num_motion_frames=F,
    )
