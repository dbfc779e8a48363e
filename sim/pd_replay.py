"""Our replay of RCSSServerMJ's actuation for the Booster T1 and K1, batched on :class:`mujoco.batch.Batch`.

The league's MuJoCo server (``rcsssmj`` 0.2.1, read from its source; ``docs/league-server.md``) drives
each joint with three MJCF actuators, ``<a>_tau`` (motor), ``<a>_pos`` (position) and ``<a>_vel``
(velocity). An agent's joint command ``(<a> q dq kp kd tau)`` sets ``ctrl`` of the three and writes
``kp`` and ``kd`` into the position and velocity actuators' gains, so MuJoCo applies

    ``torque = kp (q - q_current) + kd (dq - dq_current) + tau``

clipped to the joint's ``actuatorfrcrange``, recomputed at **every 5 ms physics step** from the
current state, with the command held for the 4 steps of one 20 ms agent cycle. This module replays
(B, T, n) commands through those same actuators, so the law, the clip and the integrator (Euler)
are the server's own, not a re-implementation.

Time line (the server's parallel loop in sync mode): the command an agent sends in reply to
perception ``P_k`` is applied during the step that leads to ``P_{k+2}``; a beam sent with the first
command places the robot at the start of that same step. Frame ``k`` of a replay here is the state
after command ``k`` has acted for one cycle, which the server reports as perception ``P_{k+2}``.
Like the server's perceptions, the recorded values are the MJCF sensors (``torso_pos``,
``torso_quat``: the ``torso`` site's frame; ``jointpos``/``jointvel``), which ``mj_step`` computes at
the start of its last substep: 5 ms before the end of the cycle.

The start state is the server's after ``beam``: torso at (x, y) at the height of the MJCF's torso
body (T1 0.6735 m, K1 1.0 m, which leaves the K1's soles 0.45 m above the ground: it drops), turned
by theta about z, every joint at 0, all velocities 0.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Literal, get_args

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from nao_workbench.sim.errors import ModelError

if TYPE_CHECKING:
    from nao_workbench.sim.perturb import PerturbationConfig

__all__ = [
    "BoosterName",
    "BOOSTER_NAMES",
    "AGENT_CYCLE",
    "PHYSICS_STEPS",
    "BoosterRobot",
    "BOOSTERS",
    "booster",
    "load_booster_model",
    "BoosterLayout",
    "booster_layout",
    "Beam",
    "DEFAULT_BEAM",
    "beam_qpos",
    "is_fallen",
    "server_angle",
    "PDTrace",
    "PDPerturbations",
    "sample_pd_perturbations",
    "PDReplayEngine",
    "replay_pd",
    "stand_trajectory",
]

BoosterName = Literal["booster-t1", "booster-k1"]
"""The two Booster robots that RCSSServerMJ ships, as profile names."""
BOOSTER_NAMES: tuple[str, ...] = get_args(BoosterName)

AGENT_CYCLE = 0.02
"""Agent cycle of the server, s (``n_substeps`` 4 x the world's timestep 0.005 s)."""
PHYSICS_STEPS = 4
"""Physics steps per agent cycle (``BaseSimulation.n_substeps``)."""


@dataclass(frozen=True)
class BoosterRobot:
    """One Booster robot as the league server runs it, and the stand the agent holds it in.

    Attributes:
        name: profile name (``"booster-t1"``, ``"booster-k1"``).
        server_model: the robot name the agent sends in ``(init <robot> <team> <no>)``.
        folder: folder of :mod:`nao_workbench.assets` with ``robot.xml`` (rcsssmj's, unchanged) and
            ``scene.xml`` (the world around it).
        stand_pose: joint angles of the stand, rad, in the robot's actuator order.
        kp: proportional gain per actuator, N m/rad (the agent's choice; see ``gains_source``).
        kd: derivative gain per actuator, N m s/rad.
        gains_source: where the stand pose and the gains come from, and why.
        stand_height: height of the ``torso_pos`` sensor standing in the stand pose, m (measured).
        fall_min_height: lowest ``torso_pos`` height before a replay counts as fallen, m.
        fall_max_tilt: largest torso tilt from the vertical before it counts as fallen, rad.
        settle_time: how long a replay holds a motion's frame 0 after the ramp to it before the motion, s.
        command_lead: how far the commands run ahead of the capture to make up for the PD loop's lag, s.
    """

    name: str
    server_model: str
    folder: str
    stand_pose: tuple[float, ...]
    kp: tuple[float, ...]
    kd: tuple[float, ...]
    gains_source: str
    stand_height: float = 0.0
    fall_min_height: float = 0.0
    fall_max_tilt: float = math.radians(60.0)
    settle_time: float = 1.0
    command_lead: float = 0.0

    @property
    def scene_path(self) -> Path:
        """The scene MJCF (package data: a real file in a wheel or a checkout)."""
        return Path(str(resources.files("nao_workbench.assets") / self.folder / "scene.xml"))

    @property
    def num_actuated(self) -> int:
        """Actuated joints (T1 23, K1 22)."""
        return len(self.stand_pose)


# Stand poses and gains: Booster's own "prepare" state (the stand its deployment code brings the robot into
# before a walking policy takes over; RobotCfg T1_23DOF_CFG / K1_CFG, prepare_state), which stands open loop.
# Two changes, both for the server's 5 ms Euler step, whose velocity term is explicit (stable while
# kd dt / I < 2, I the joint's inertia with its armature): the T1's ankle kd 5 -> 3 (I ~ 0.0127 kg m^2:
# 5 gives 1.97) and the K1's head 40/1.5 -> 4/1, its walking set (I ~ 0.004 kg m^2: 1.5 makes the head
# oscillate at 3.8 rad/s). Ankle stiffness is what an open-loop stand needs: both ankles together must exceed
# the toppling stiffness m g l (T1: 31.6 kg x 9.81 x ~0.6 m = 186 N m/rad); booster_gym's walking gains
# (ankles 50 N m/rad, for a balancing policy) and the reference's kp 50 everywhere fall forward within 2 s.

# T1, actuator order: he1 he2 | lae1..4 | rae1..4 | te1 | lle1..6 | rle1..6
# (head yaw, pitch | shoulder pitch, roll, elbow pitch, yaw | waist | hip pitch, roll, yaw, knee, ankle pitch, roll).
_T1_STAND = (0.0, 0.0) + (0.0, -1.4, 0.0, 0.0) + (0.0, 1.4, 0.0, 0.0) + (0.0,) + (-0.1, 0.0, 0.0, 0.2, -0.1, 0.0) * 2
_T1_KP = (40.0, 40.0) + (40.0, 50.0, 20.0, 20.0) * 2 + (350.0,) + (350.0, 350.0, 180.0, 350.0, 350.0, 350.0) * 2
_T1_KD = (0.65, 0.65) + (0.5, 1.5, 0.2, 0.2) * 2 + (5.0,) + (7.5, 7.5, 3.0, 5.5, 3.0, 3.0) * 2

# K1, actuator order: he1 he2 | lae1..4 | rae1..4 | lle1..6 | rle1..6 (no waist).
_K1_STAND = (0.0, 0.0) + (0.0, -1.3, 0.0, 0.0) + (0.0, 1.3, 0.0, 0.0) + (0.0, 0.0, 0.0, 0.105, -0.1, 0.0) * 2
_K1_KP = (4.0, 4.0) + (40.0, 50.0, 20.0, 20.0) * 2 + (350.0, 350.0, 180.0, 350.0, 250.0, 250.0) * 2
_K1_KD = (1.0, 1.0) + (0.5, 1.5, 0.2, 0.2) * 2 + (7.5, 7.5, 3.0, 5.5, 5.0, 5.0) * 2

# Fall criteria, measured as for the Nao H25 (sim/robots.py): the torso 60 deg from the vertical, or its
# height below 0.52 of the stand's (SimSpark's 0.20 of 0.385 m). The T1 stands at 0.664 m (bound 0.345 m), the
# K1 at 0.550 m (bound 0.286 m). Squats commanded slowly from the stand (knee = 2 x hip = 2 x ankle pitch) stay
# above: T1 0.370 m at knee 2.1 rad (of its 2.34), K1 0.328 m; a fallen robot lies at 0.12-0.14 m (T1) and
# 0.09-0.10 m (K1). Measured with the stand gains below (docs/league-server.md, "Stabilising a capture").
# Settle and lead, measured as for the Nao (bench/settle.py, bench/command_lead.py) on the catalogue's leg lift
# and kick (docs/league-server.md): after the 1 s ramp from the stand pose to frame 0, the torso tilt comes
# within 1 deg of rest in 0.94-2.22 s (T1 1.68-2.22 s, K1 0.94-2.04 s); the settle is 0.72-0.74 of the slowest,
# as SimSpark's 0.5 s and the H25's 1.2 s are. The captured motions track best commanded 1 frame (20 ms) ahead
# (leg joint error before the fall, leads 0-6 frames: T1 leg 0.0011 / 0.0010 / 0.0016, K1 kick 0.0029 / 0.0013 /
# 0.0049 rad^2; T1 kick 0.0091 / 0.0092: even): the PD loop lags about kd / kp + half a cycle.
_FALL_HEIGHT_SHARE = 0.52
_T1_STAND_HEIGHT = 0.664
_K1_STAND_HEIGHT = 0.550

_PREPARE = "Booster's deployment RobotCfg {cfg}.prepare_state (stand pose and PD gains)"

BOOSTERS: dict[str, BoosterRobot] = {
    "booster-t1": BoosterRobot(
        name="booster-t1",
        server_model="T1",
        folder="booster-t1",
        stand_pose=_T1_STAND,
        kp=_T1_KP,
        kd=_T1_KD,
        gains_source=_PREPARE.format(cfg="T1_23DOF_CFG") + ", ankle kd 5 -> 3 for the explicit 5 ms step",
        stand_height=_T1_STAND_HEIGHT,
        fall_min_height=round(_FALL_HEIGHT_SHARE * _T1_STAND_HEIGHT, 3),
        settle_time=1.6,
        command_lead=0.02,
    ),
    "booster-k1": BoosterRobot(
        name="booster-k1",
        server_model="K1",
        folder="booster-k1",
        stand_pose=_K1_STAND,
        kp=_K1_KP,
        kd=_K1_KD,
        gains_source=_PREPARE.format(cfg="K1_CFG")
        + ", head 40/1.5 -> 4/1 (its walking gains) for the explicit 5 ms step",
        stand_height=_K1_STAND_HEIGHT,
        fall_min_height=round(_FALL_HEIGHT_SHARE * _K1_STAND_HEIGHT, 3),
        settle_time=1.5,
        command_lead=0.02,
    ),
}
"""The Booster profiles by name."""


def booster(name: str | BoosterRobot) -> BoosterRobot:
    """The profile ``name`` (``"booster-t1"`` or ``"booster-k1"``); a profile passes through."""
    if isinstance(name, BoosterRobot):
        return name
    try:
        return BOOSTERS[name]
    except (KeyError, TypeError):
        raise ModelError(f"robot: unknown Booster robot {name!r}; valid choices: {', '.join(BOOSTER_NAMES)}") from None


@functools.lru_cache(maxsize=4)
def _load(path: str) -> mujoco.MjModel:
    try:
        return mujoco.MjModel.from_xml_path(path)
    except (ValueError, OSError) as e:
        raise ModelError(f"{path}: cannot load the Booster model: {e}") from None


def load_booster_model(name: str | BoosterRobot) -> mujoco.MjModel:
    """The ``MjModel`` of a Booster robot in the league's world (``assets/<name>/scene.xml``).

    Cached; do not modify it: copy with ``copy.copy`` first.
    """
    robot = booster(name)
    m = _load(str(robot.scene_path))
    n = len(booster_layout(m).actuators)
    if n != robot.num_actuated:
        raise ModelError(
            f"{robot.scene_path}: {n} actuated joints, the profile {robot.name!r} has {robot.num_actuated}"
        )
    return m


@dataclass(frozen=True, eq=False)
class BoosterLayout:
    """Where each actuated joint's parts sit in a Booster model, in the robot's actuator order.

    Attributes:
        actuators: the names an agent commands (the motor names without ``_tau``), e.g. ``"lle4"``.
        joints: the MJCF joint each drives, e.g. ``"Left_Knee_Pitch"``.
        joint_sensors: the ``jointpos`` sensor of each joint, as the server names it in ``HJ``.
        tau_ids, pos_ids, vel_ids: (n,) actuator ids of the motor, position and velocity actuators.
        qpos_adr: (n,) qpos index of each joint.
        jointpos_adr, jointvel_adr: (n,) sensordata index of each joint's position and velocity.
        torso_pos_adr, torso_quat_adr: sensordata index of the first component of ``torso_pos``, ``torso_quat``.
        torque_limits: (n, 2) ``actuatorfrcrange`` of each joint, N m.
        lower, upper: (n,) joint ranges, rad.
        torso_height: the MJCF torso body's height, m: where ``beam`` puts the torso.
    """

    actuators: tuple[str, ...]
    joints: tuple[str, ...]
    joint_sensors: tuple[str, ...]
    tau_ids: np.ndarray
    pos_ids: np.ndarray
    vel_ids: np.ndarray
    qpos_adr: np.ndarray
    jointpos_adr: np.ndarray
    jointvel_adr: np.ndarray
    torso_pos_adr: int
    torso_quat_adr: int
    torque_limits: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    torso_height: float


@functools.lru_cache(maxsize=8)
def _layout(m: mujoco.MjModel) -> BoosterLayout:
    names = [m.actuator(i).name for i in range(m.nu)]
    acts = tuple(n[: -len("_tau")] for n in names if n.endswith("_tau"))
    if not acts:
        raise ModelError("the model has no '<name>_tau' motor actuators: not an RCSSServerMJ robot")
    jpos = {int(m.sensor_objid[s]): s for s in range(m.nsensor) if m.sensor_type[s] == mujoco.mjtSensor.mjSENS_JOINTPOS}
    jvel = {int(m.sensor_objid[s]): s for s in range(m.nsensor) if m.sensor_type[s] == mujoco.mjtSensor.mjSENS_JOINTVEL}
    tau, pos, vel, joints, sensors, qadr, padr, vadr = [], [], [], [], [], [], [], []
    for a in acts:
        ids = []
        for kind in ("tau", "pos", "vel"):
            try:
                ids.append(m.actuator(f"{a}_{kind}").id)
            except KeyError:
                raise ModelError(
                    f"actuator {a!r}: no '{a}_{kind}' actuator; the server needs _tau, _pos and _vel"
                ) from None
        j = int(m.actuator_trnid[ids[0], 0])
        if j not in jpos or j not in jvel:
            raise ModelError(f"joint {m.joint(j).name!r}: no jointpos/jointvel sensor")
        tau.append(ids[0])
        pos.append(ids[1])
        vel.append(ids[2])
        joints.append(m.joint(j).name)
        sensors.append(m.sensor(jpos[j]).name)
        qadr.append(int(m.jnt_qposadr[j]))
        padr.append(int(m.sensor_adr[jpos[j]]))
        vadr.append(int(m.sensor_adr[jvel[j]]))
    jids = np.array([m.joint(n).id for n in joints])
    torso = m.body("torso").id
    return BoosterLayout(
        actuators=acts,
        joints=tuple(joints),
        joint_sensors=tuple(sensors),
        tau_ids=np.array(tau),
        pos_ids=np.array(pos),
        vel_ids=np.array(vel),
        qpos_adr=np.array(qadr),
        jointpos_adr=np.array(padr),
        jointvel_adr=np.array(vadr),
        torso_pos_adr=int(m.sensor_adr[m.sensor("torso_pos").id]),
        torso_quat_adr=int(m.sensor_adr[m.sensor("torso_quat").id]),
        torque_limits=m.jnt_actfrcrange[jids].copy(),
        lower=m.jnt_range[jids, 0].copy(),
        upper=m.jnt_range[jids, 1].copy(),
        torso_height=float(m.body_pos[torso, 2]),
    )


def booster_layout(m: mujoco.MjModel) -> BoosterLayout:
    """The :class:`BoosterLayout` of a Booster model (cached per model)."""
    return _layout(m)


@dataclass(frozen=True)
class Beam:
    """A beam as the agent sends it, ``(beam x y theta)``; the server puts a left-team robot at x = -|x|.

    Attributes:
        x: m (the server uses -|x| for the left team, which our agent joins).
        y: m.
        theta: heading about z, deg.
    """

    x: float = -2.0
    y: float = 0.0
    theta: float = 0.0


DEFAULT_BEAM = Beam()
"""(-2, 0, 0): 2 m behind the ball on the left half, facing the opponent's goal, clear of everything."""


def beam_qpos(m: mujoco.MjModel, beam: Beam = DEFAULT_BEAM) -> np.ndarray:
    """qpos (nq,) of the server's state after ``beam`` (``SoccerAgent.drop_at``; left team).

    Torso at (-|x|, y, the MJCF torso body's height), rotated by theta about z, every joint at 0.
    """
    q = np.zeros(m.nq)
    theta = math.radians(float(beam.theta))
    q[0:3] = (-abs(float(beam.x)), float(beam.y), booster_layout(m).torso_height)
    q[3:7] = (math.cos(theta / 2), 0.0, 0.0, math.sin(theta / 2))
    return q


def is_fallen(robot: str | BoosterRobot, torso_pos: np.ndarray, torso_quat: np.ndarray) -> np.ndarray:
    """(...) whether the torso is past the robot's fall criteria: tilted more than ``fall_max_tilt`` from the
    vertical or its ``torso_pos`` below ``fall_min_height``; ``torso_pos`` (..., 3) m, ``torso_quat`` (..., 4) wxyz."""
    prof = booster(robot)
    quat = np.asarray(torso_quat, dtype=float)
    up_z = 1.0 - 2.0 * (quat[..., 1] ** 2 + quat[..., 2] ** 2)
    return (up_z < math.cos(prof.fall_max_tilt)) | (np.asarray(torso_pos, dtype=float)[..., 2] < prof.fall_min_height)


def server_angle(q: np.ndarray) -> np.ndarray:
    """Angles (rad) as the server sees them: sent in degrees, parsed back with ``math.radians``."""
    return np.radians(np.degrees(np.asarray(q, dtype=float)))


_TRACE_FIELDS = ("torso_pos", "torso_quat", "joint_angles", "joint_speeds", "fallen", "fall_cycle", "diverged")
"""The per-simulation fields of :class:`PDTrace` (all but ``time``)."""


@dataclass(frozen=True, eq=False)
class PDTrace:
    """Per-cycle sensor readings of a replay, as the server's perceptions report them (untruncated).

    Attributes:
        time: (T,) end of each cycle after the beam, s (the sensors read 5 ms before it).
        torso_pos: (B, T, 3) the ``torso_pos`` sensor, m, world frame.
        torso_quat: (B, T, 4) the ``torso_quat`` sensor, wxyz.
        joint_angles: (B, T, n) rad, actuator order.
        joint_speeds: (B, T, n) rad/s.
        fallen: (B,) the torso crossed the robot's fall criteria (``fall_min_height``, ``fall_max_tilt``) in
            some cycle, or the simulation diverged; None for the server's perceptions.
        fall_cycle: (B,) first fallen cycle, -1 if none; None for the server's perceptions.
        diverged: (B,) the state went non-finite or ran away (frozen at the last good state, flagged fallen).
    """

    time: np.ndarray
    torso_pos: np.ndarray
    torso_quat: np.ndarray
    joint_angles: np.ndarray
    joint_speeds: np.ndarray
    fallen: np.ndarray | None = None
    fall_cycle: np.ndarray | None = None
    diverged: np.ndarray | None = None

    @property
    def torso_height(self) -> np.ndarray:
        """(B, T) torso height, m."""
        return self.torso_pos[..., 2]

    @property
    def tilt(self) -> np.ndarray:
        """(B, T) angle between the torso's z axis and the world's, rad."""
        w, x, y, _ = np.moveaxis(self.torso_quat, -1, 0)
        return np.arccos(np.clip(1.0 - 2.0 * (x * x + y * y), -1.0, 1.0))

    @staticmethod
    def concat(parts: Sequence[PDTrace]) -> PDTrace:
        if len(parts) == 1:
            return parts[0]

        def cat(f: str) -> np.ndarray | None:
            arrays = [getattr(p, f) for p in parts]
            return None if any(a is None for a in arrays) else np.concatenate(arrays)

        # None only for the optional fields (every part has the sensors), which mypy cannot see per key
        return PDTrace(parts[0].time, **{f: cat(f) for f in _TRACE_FIELDS})  # type: ignore[arg-type]

    def qpos(self, m: mujoco.MjModel) -> np.ndarray:
        """(B, T, nq) the robot's state per cycle as ``m`` holds it, for drawing: the free joint from ``torso_pos`` and
        ``torso_quat`` (their site sits at the torso body's origin, the free body, in both Boosters) and every actuated
        joint from its sensor; the model's ``qpos0`` elsewhere."""
        layout = _layout(m)
        root = int(m.jnt_qposadr[0])
        if m.jnt_type[0] != mujoco.mjtJoint.mjJNT_FREE or int(m.jnt_bodyid[0]) != m.body("torso").id:
            raise ModelError("the model's first joint is not the torso's free joint: its states cannot be rebuilt")
        B, T = self.torso_pos.shape[:2]
        q = np.broadcast_to(m.qpos0, (B, T, m.nq)).copy()
        q[..., root : root + 3] = self.torso_pos
        q[..., root + 3 : root + 7] = self.torso_quat
        q[..., layout.qpos_adr] = self.joint_angles
        return q

    def rows(self, idx: np.ndarray | slice) -> PDTrace:
        """The simulations ``idx`` (B' of them)."""

        def sub(f: str) -> np.ndarray | None:
            a = getattr(self, f)
            return None if a is None else a[idx]

        return PDTrace(self.time, **{f: sub(f) for f in _TRACE_FIELDS})  # type: ignore[arg-type]


@dataclass(frozen=True, eq=False)
class PDPerturbations:
    """B sets of perturbed conditions for :meth:`PDReplayEngine.replay`, one per simulation.

    The sizes are :class:`sim.perturb.PerturbationConfig`'s (the real-robot sizes, stated there with their
    sources); here they act on the server's actuation: the offsets and noise on every commanded angle, the
    delay as commands that act ``extra_delay`` cycles late (the first held), the push on the torso body.

    Attributes:
        friction: (B,) factor on every geom's sliding friction.
        mass: (B, nbody) factor on each body's mass and inertia (1 for the world).
        joint_offset: (B, n) constant offset added to every commanded angle, rad.
        extra_delay: (B,) cycles by which every command acts late.
        push_force: (B, 3) horizontal force on the torso body, N, world frame.
        push_start: (B,) first cycle of the push (cycles of the replay, from 0).
        push_cycles: how many 20 ms cycles the push lasts.
        noise: (B, T, n) noise added to every commanded angle of every cycle, rad, or None.
    """

    friction: np.ndarray
    mass: np.ndarray
    joint_offset: np.ndarray
    extra_delay: np.ndarray
    push_force: np.ndarray
    push_start: np.ndarray
    push_cycles: int = 1
    noise: np.ndarray | None = None

    @property
    def size(self) -> int:
        """B, the number of sets."""
        return int(self.friction.shape[0])

    @classmethod
    def none(cls, size: int, nbody: int, n: int) -> PDPerturbations:
        """``size`` nominal sets (nothing perturbed)."""
        return cls(
            np.ones(size),
            np.ones((size, nbody)),
            np.zeros((size, n)),
            np.zeros(size, dtype=int),
            np.zeros((size, 3)),
            np.zeros(size, dtype=int),
        )

    def take(self, idx: np.ndarray) -> PDPerturbations:
        """The sets at ``idx`` (``np.tile(np.arange(K), P)`` repeats K sets for P candidates)."""
        idx = np.asarray(idx, dtype=int)
        return PDPerturbations(
            self.friction[idx],
            self.mass[idx],
            self.joint_offset[idx],
            self.extra_delay[idx],
            self.push_force[idx],
            self.push_start[idx],
            self.push_cycles,
            None if self.noise is None else self.noise[idx],
        )

    @staticmethod
    def concat(parts: Sequence[PDPerturbations]) -> PDPerturbations:
        """The sets of ``parts`` one after the other (one push length: the largest; sets without noise get zeros)."""
        shapes = [p.noise.shape[1:] for p in parts if p.noise is not None]
        noise = None
        if shapes:
            noise = np.concatenate([np.zeros((p.size, *shapes[0])) if p.noise is None else p.noise for p in parts])
        arrays = {f: np.concatenate([getattr(p, f) for p in parts]) for f in _PERTURBED_FIELDS}
        return PDPerturbations(
            **arrays,
            push_cycles=max(p.push_cycles for p in parts),
            noise=noise,
        )


_PERTURBED_FIELDS = ("friction", "mass", "joint_offset", "extra_delay", "push_force", "push_start")


def sample_pd_perturbations(
    config: PerturbationConfig,
    robot: str | BoosterRobot,
    size: int,
    cycles: int,
    rng: np.random.Generator,
    *,
    push_window: tuple[int, int] | None = None,
) -> PDPerturbations:
    """Draw ``size`` perturbed sets for a replay of ``cycles`` cycles on ``robot`` (body 0, the world, never scaled).

    Args:
        config: the sizes (:class:`sim.perturb.PerturbationConfig`; its defaults are the real-robot sizes).
        push_window: (first, last) cycle within which the push starts (uniform); default the whole replay.
    """
    n = booster(robot).num_actuated
    first, last = push_window if push_window is not None else (0, cycles - 1)
    drawn = config.draw(size, load_booster_model(robot).nbody, n, (first, last + 1), rng)
    noise = rng.normal(0.0, config.joint_noise, (size, cycles, n)) if config.joint_noise > 0 else None
    return PDPerturbations(**drawn, noise=noise)


def _per_cycle(value: np.ndarray | Sequence[float] | float | None, name: str, B: int, T: int, n: int) -> np.ndarray:
    """``value`` broadcast to (B, T, n), or a clear error naming ``name``."""
    a = np.asarray(0.0 if value is None else value, dtype=float)
    shapes = f"a number, ({n},), ({B}, {n}), ({T}, {n}) with a (T, n) target or ({B}, {T}, {n})"
    if a.ndim == 2 and a.shape == (B, n):
        a = a[:, None, :]
    try:
        out = np.broadcast_to(a, (B, T, n))
    except ValueError:
        raise ValueError(f"{name}: shape {a.shape} does not fit; valid: {shapes}") from None
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{name}: values must be finite")
    return out


class PDReplayEngine:
    """Batched replayer of joint commands under the server's actuation, on all cores.

    The B simulations are split into one shard per worker thread (``nthread``, 0 = all CPUs); each
    shard is one single-threaded :class:`mujoco.batch.Batch` (kept between calls), driven by Python
    once per 20 ms cycle, vectorised over the shard. Not for concurrent use from several threads.
    """

    def __init__(self, robot: str | BoosterRobot, *, nthread: int = 0):
        """``robot``: ``"booster-t1"`` or ``"booster-k1"``; ``nthread``: worker threads, 0 = all CPUs."""
        if isinstance(nthread, bool) or not isinstance(nthread, int) or nthread < 0:
            raise ValueError(f"nthread must be 0 (all CPUs) or a positive number of threads, got {nthread!r}")
        self.robot = booster(robot)
        self.model = load_booster_model(self.robot)
        self.layout = booster_layout(self.model)
        steps = AGENT_CYCLE / self.model.opt.timestep
        if abs(steps - PHYSICS_STEPS) > 1e-9:
            raise ModelError(f"{self.robot.scene_path}: timestep {self.model.opt.timestep} s, the server's is 0.005 s")
        self.workers = nthread or os.cpu_count() or 1
        self._batches: dict[tuple[int, int], mjbatch.Batch] = {}
        self._perturbed: set[tuple[int, int]] = set()  # batches whose friction and masses were expanded
        self._pool: ThreadPoolExecutor | None = None
        self._torso = self.model.body("torso").id

    @property
    def num_actuated(self) -> int:
        return len(self.layout.actuators)

    def close(self) -> None:
        """Stop the worker threads (they start again on the next call)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def _batch(self, shard: int, size: int, sets: PDPerturbations | None = None) -> mjbatch.Batch:
        """Shard ``shard``'s batch, its friction and masses those of ``sets`` (None: the model's own)."""
        key = (shard, size)
        b = self._batches.get(key)
        if b is None:
            b = mjbatch.Batch(self.model, nsim=size, nthread=1, persistent=True)
            self._batches[key] = b
        if sets is not None or key in self._perturbed:
            self._perturbed.add(key)
            m = self.model
            friction = np.ones(size) if sets is None else sets.friction
            mass = np.ones((size, m.nbody)) if sets is None else sets.mass
            fr = b.expand("geom_friction")
            fr[:] = m.geom_friction[None]
            fr[:, :, 0] *= friction[:, None]
            b.expand("body_mass")[:] = m.body_mass[None] * mass
            b.expand("body_inertia")[:] = m.body_inertia[None] * mass[:, :, None]
            b.set_const()
        return b

    def replay(
        self,
        targets: np.ndarray,
        kp: np.ndarray | Sequence[float] | float | None = None,
        kd: np.ndarray | Sequence[float] | float | None = None,
        *,
        dq: np.ndarray | Sequence[float] | float | None = None,
        tau: np.ndarray | Sequence[float] | float | None = None,
        beam: Beam = DEFAULT_BEAM,
        perturbations: PDPerturbations | None = None,
        stop_fallen: bool = False,
    ) -> PDTrace:
        """Replay (B, T, n) or (T, n) joint-angle commands (rad, actuator order) from the beamed state.

        Args:
            targets: q of each cycle's command, rad.
            kp: N m/rad; a number, (n,), (B, n) or per cycle (B, T, n); default the profile's.
            kd: N m s/rad, shaped as kp; default the profile's.
            dq: target joint speeds, rad/s, shaped as kp; default 0.
            tau: feed-forward torques, N m, shaped as kp; default 0.
            beam: where the beam puts the robot (the start state).
            perturbations: B perturbed sets (:class:`PDPerturbations`), one per simulation; None: nominal.
            stop_fallen: stop each simulation's physics at its fall (its records repeat the state there).

        Returns:
            The per-cycle sensors and the fall flags; a (T, n) target gives B = 1.
        """
        t = np.asarray(targets, dtype=float)
        n = self.num_actuated
        if t.ndim == 2:
            t = t[None]
        if t.ndim != 3 or t.shape[2] != n or t.shape[1] < 1 or t.shape[0] < 1:
            raise ValueError(
                f"targets: shape {np.shape(targets)}, expected (T, {n}) or (B, T, {n}) for {self.robot.name}"
            )
        if not np.all(np.isfinite(t)):
            raise ValueError("targets: values must be finite")
        B, T, _ = t.shape
        cmd = {
            "q": t,
            "kp": _per_cycle(self.robot.kp if kp is None else kp, "kp", B, T, n),
            "kd": _per_cycle(self.robot.kd if kd is None else kd, "kd", B, T, n),
            "dq": _per_cycle(dq, "dq", B, T, n),
            "tau": _per_cycle(tau, "tau", B, T, n),
        }
        sets = perturbations
        if sets is not None:
            self._check_sets(sets, B, T)
            q = np.broadcast_to(t, (B, T, n)) + sets.joint_offset[:, None, :]
            cmd["q"] = q if sets.noise is None else q + sets.noise
            if np.any(sets.extra_delay > 0):  # command k acts from cycle k + d on; the first command is held before
                late = np.maximum(np.arange(T)[None, :] - sets.extra_delay[:, None], 0)
                rows = np.arange(B)[:, None]
                cmd = {k: np.ascontiguousarray(v[rows, late]) for k, v in cmd.items()}
        cmd["q"] = server_angle(cmd["q"])
        cmd["dq"] = server_angle(cmd["dq"])
        q0 = beam_qpos(self.model, beam)
        shards = [ids for ids in np.array_split(np.arange(B), min(self.workers, B)) if len(ids)]

        def run(shard: int) -> PDTrace:
            ids = shards[shard]
            part = None if sets is None else sets.take(ids)
            return self._episode(
                self._batch(shard, len(ids), part), {k: v[ids] for k, v in cmd.items()}, q0, part, stop_fallen
            )

        if len(shards) == 1:
            return run(0)
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=self.workers, thread_name_prefix="pd-replay")
        return PDTrace.concat(list(self._pool.map(run, range(len(shards)))))

    def _check_sets(self, sets: PDPerturbations, B: int, T: int) -> None:
        n, nbody = self.num_actuated, self.model.nbody
        shapes = {
            "friction": (B,),
            "mass": (B, nbody),
            "joint_offset": (B, n),
            "extra_delay": (B,),
            "push_force": (B, 3),
            "push_start": (B,),
        }
        if sets.noise is not None:
            shapes["noise"] = (B, T, n)
        for name, shape in shapes.items():
            a = np.asarray(getattr(sets, name))
            if a.shape != shape:
                raise ValueError(f"perturbations.{name}: shape {a.shape}, expected {shape} for {B} simulations")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"perturbations.{name}: values must be finite")
        if np.any(sets.extra_delay < 0) or sets.push_cycles < 1:
            raise ValueError("perturbations: extra_delay must be >= 0 cycles and push_cycles >= 1")

    def _episode(
        self,
        b: mjbatch.Batch,
        cmd: dict[str, np.ndarray],
        q0: np.ndarray,
        sets: PDPerturbations | None = None,
        stop_fallen: bool = False,
    ) -> PDTrace:
        """The agent loop over one batch: one command per cycle, 4 physics steps each; falls flagged
        (and the fallen stopped with ``stop_fallen``), a diverged simulation frozen at its last good state."""
        L = self.layout
        B, T, n = cmd["q"].shape
        b.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
        qpos, qvel, ctrl, xfrc = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl"), b.bind("xfrc_applied")
        qpos[:] = q0
        qvel[:] = 0.0
        ctrl[:] = 0.0
        xfrc[:] = 0.0
        b.forward()
        alive = np.ones(B, dtype=bool)
        fallen = np.zeros(B, dtype=bool)
        diverged = np.zeros(B, dtype=bool)
        fall_cycle = np.full(B, -1, dtype=int)
        last_good = qpos.copy()
        gain, bias = b.expand("actuator_gainprm"), b.expand("actuator_biasprm")
        sensordata = b.bind("sensordata")
        out_pos, out_quat = np.empty((B, T, 3)), np.empty((B, T, 4))
        out_q, out_dq = np.empty((B, T, n)), np.empty((B, T, n))
        kp, kd = cmd["kp"], cmd["kd"]
        constant_gains = bool(np.all(kp == kp[:, :1]) and np.all(kd == kd[:, :1]))
        for k in range(T):
            if k == 0 or not constant_gains:  # the server writes them into the model with every command
                gain[:, L.pos_ids, 0] = kp[:, k]
                bias[:, L.pos_ids, 1] = -kp[:, k]
                gain[:, L.vel_ids, 0] = kd[:, k]
                bias[:, L.vel_ids, 2] = -kd[:, k]
            ctrl[:, L.tau_ids] = cmd["tau"][:, k]
            ctrl[:, L.pos_ids] = cmd["q"][:, k]
            ctrl[:, L.vel_ids] = cmd["dq"][:, k]
            if sets is not None:
                on = (k >= sets.push_start) & (k < sets.push_start + sets.push_cycles)
                xfrc[:, self._torso, :3] = np.where(on[:, None], sets.push_force, 0.0)
            if alive.all():
                b.step(nstep=PHYSICS_STEPS)
            elif alive.any():
                b.step(ids=np.flatnonzero(alive), nstep=PHYSICS_STEPS)
            bad = alive & ~((np.abs(qvel).max(axis=1) < 1e3) & np.isfinite(qpos.sum(axis=1)))
            if bad.any():  # non-finite or runaway: freeze the last good state
                diverged |= bad
                alive &= ~bad
                qpos[bad] = last_good[bad]
                qvel[bad] = 0.0
                b.forward(ids=np.flatnonzero(bad))
            np.copyto(last_good, qpos, where=alive[:, None])
            out_pos[:, k] = sensordata[:, L.torso_pos_adr : L.torso_pos_adr + 3]
            out_quat[:, k] = sensordata[:, L.torso_quat_adr : L.torso_quat_adr + 4]
            out_q[:, k] = sensordata[:, L.jointpos_adr]
            out_dq[:, k] = sensordata[:, L.jointvel_adr]
            down = ~fallen & (is_fallen(self.robot, out_pos[:, k], out_quat[:, k]) | diverged)
            if down.any():
                fallen |= down
                fall_cycle[down] = k
                if stop_fallen:
                    alive &= ~down
        time = AGENT_CYCLE * np.arange(1, T + 1)
        return PDTrace(time, out_pos, out_quat, out_q, out_dq, fallen, fall_cycle, diverged)


def replay_pd(
    robot: str | BoosterRobot,
    targets: np.ndarray,
    kp: np.ndarray | Sequence[float] | float | None = None,
    kd: np.ndarray | Sequence[float] | float | None = None,
    **kwargs: object,
) -> PDTrace:
    """One-off :meth:`PDReplayEngine.replay` (an engine per call; keep one for repeated replays)."""
    engine = PDReplayEngine(robot)
    try:
        return engine.replay(targets, kp, kd, **kwargs)  # type: ignore[arg-type]
    finally:
        engine.close()


def stand_trajectory(robot: str | BoosterRobot, cycles: int) -> np.ndarray:
    """(cycles, n) the profile's stand pose held, rad."""
    return np.repeat(np.asarray(booster(robot).stand_pose, dtype=float)[None], int(cycles), axis=0)
