"""A motion the league tests share: a slow squat on a Booster, built from its stand pose (real physics decides)."""

from __future__ import annotations

import numpy as np

from nao_workbench.mapping.booster import BoosterMotion
from nao_workbench.sim.pd_replay import PDReplayEngine, booster


def slow_squat(robot: str, frames: int = 60, hip_pitch: float = -0.35) -> BoosterMotion:
    """Both knees bent 0.7 rad from the stand pose and back (ankles -0.35 rad, hips ``hip_pitch``), torso upright.

    With the hips at -0.35 rad the Booster replays it open loop and keeps it (its captured start passes the whole
    test); at -1.35 rad the T1 falls forward off it in every world.
    """
    layout = PDReplayEngine(robot, nthread=1).layout
    q = np.repeat(np.asarray(booster(robot).stand_pose, dtype=float)[None], frames, axis=0)
    s = 0.5 - 0.5 * np.cos(np.linspace(0.0, 2.0 * np.pi, frames))
    for side in "lr":
        for digit, amount in (("1", hip_pitch), ("4", 0.7), ("5", -0.35)):
            q[:, layout.actuators.index(side + "le" + digit)] += amount * s
    return BoosterMotion(robot, q, layout.actuators, layout.joints, 50.0, np.zeros((frames, 2)), {}, {})
