"""A Nao that cannot fall: the torso welded to the world where it stands.

Used as the reference of what a motion looks like when balance is no issue (the "captured motion
on a robot that cannot fall" of the success test, :mod:`optim.success`): same bodies, joints,
actuators and state layout as :func:`sim.model.load_model` (so :class:`sim.rollout.ReplayEngine`
replays on it unchanged), plus one weld equality constraint that holds the torso at its standing
pose (upright, at the robot profile's stand height). The legs still touch the floor and push on it.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from nao_workbench.sim.robots import RobotProfile, robot

__all__ = ["welded_torso_model"]


def welded_torso_model(robot_name: "str | RobotProfile | None" = None) -> mujoco.MjModel:
    """The Nao model of a robot profile (default ``"simspark"``) with its torso welded to the world at
    the standing pose (cached; do not modify)."""
    return _welded(robot(robot_name).name)


@functools.lru_cache(maxsize=2)
def _welded(name: str) -> mujoco.MjModel:
    spec = mujoco.MjSpec.from_file(str(robot(name).model_path))
    eq = spec.add_equality()
    eq.type = mujoco.mjtEq.mjEQ_WELD
    eq.objtype = mujoco.mjtObj.mjOBJ_BODY
    eq.name1 = "torso"
    eq.name2 = "world"
    eq.solref = np.array([0.002, 1.0])
    # data: anchor (3), relative pose (3 + 4), torque scale; an all-zero quaternion means "the pose at
    # qpos0", which is the standing torso (upright, at the profile's stand height: the zero pose stands on its soles)
    data = np.zeros(12)
    data[10] = 1.0
    eq.data = data
    return spec.compile()
