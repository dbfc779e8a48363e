"""Load the SimSpark Nao MJCF (``assets/nao/nao.xml``) and name its parts.

The model frame is x forward, y left, z up; the torso centre is the free body's origin.
Joint ``i`` of :data:`sim.joints.JOINT_NAMES` is hinge ``i + 1`` of the model, its qpos is
``qpos[7 + i]`` and its actuator is actuator ``i``.
"""

from __future__ import annotations

import functools
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from nao_workbench.sim.errors import ModelError
from nao_workbench.sim.joints import JOINT_NAMES, NUM_JOINTS, lower_limits, upper_limits

__all__ = [
    "MODEL_PATH",
    "AGENT_CYCLE",
    "STAND_HEIGHT",
    "load_model",
    "qpos_for_pose",
    "standing_qpos",
]

MODEL_PATH = Path(str(resources.files("nao_workbench.assets") / "nao" / "nao.xml"))
"""The SimSpark Nao MJCF, package data of :mod:`nao_workbench.assets` (a real file in a wheel or a checkout)."""
AGENT_CYCLE = 0.02
"""SimSpark agent cycle, s: one control update per cycle (50 Hz)."""
STAND_HEIGHT = 0.385
"""Torso-centre height above the ground in the zero pose, m (nao-model.md §1.2)."""

QPOS_JOINT0 = 7  # qpos index of the first hinge (after the free joint)
QVEL_JOINT0 = 6


@functools.lru_cache(maxsize=4)
def _load(path: str) -> mujoco.MjModel:
    try:
        m = mujoco.MjModel.from_xml_path(path)
    except (ValueError, OSError) as e:
        raise ModelError(f"{path}: cannot load the Nao model: {e}") from None
    names = tuple(m.joint(i + 1).name for i in range(m.njnt - 1))
    if names != JOINT_NAMES or m.nu != NUM_JOINTS:
        raise ModelError(f"{path}: joints {names} do not match the 22 NAOqi joints {JOINT_NAMES}")
    return m


def load_model(path: str | Path | None = None) -> mujoco.MjModel:
    """The Nao ``MjModel`` (cached; do not modify it: copy with ``copy.copy`` first)."""
    return _load(str(path or MODEL_PATH))


def qpos_for_pose(angles: np.ndarray, m: mujoco.MjModel | None = None) -> np.ndarray:
    """Full qpos (nq,) with the torso upright, the given 22 joint angles, and the lower sole on the ground.

    Angles outside the joint ranges are clipped. The torso is placed at x = y = 0 with
    identity orientation and lifted so that the lowest foot-box corner touches z = 0.
    """
    m = m or load_model()
    a = np.clip(np.asarray(angles, dtype=float), lower_limits(), upper_limits())
    d = mujoco.MjData(m)
    d.qpos[:] = 0.0
    d.qpos[3] = 1.0
    d.qpos[QPOS_JOINT0:] = a
    d.qpos[2] = 0.0
    mujoco.mj_kinematics(m, d)
    lowest = np.inf
    for side in ("l", "r"):
        g = m.geom(f"{side}_foot_geom").id
        half = m.geom_size[g]
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        world = d.geom_xpos[g] + corners @ d.geom_xmat[g].reshape(3, 3).T
        lowest = min(lowest, float(world[:, 2].min()))
    q = d.qpos.copy()
    q[2] = -lowest
    return q


def standing_qpos(m: mujoco.MjModel | None = None) -> np.ndarray:
    """qpos of the zero pose standing on the ground (torso centre at 0.385 m)."""
    return qpos_for_pose(np.zeros(NUM_JOINTS), m)
