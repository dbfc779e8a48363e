"""Motion-kept metrics of a replay against its capture: is the captured motion still performed?

The paper's fitness (torso + joint error) is small for a robot that stands still when a motion is
short or mostly upright, so a result needs figures that say whether the *motion* survived. This
module measures, on a :class:`sim.rollout.Replay` (any batch) against the captured
:class:`sim.motion.Motion`:

* **features of the motion** (:class:`ReferenceFeatures` from the capture, :class:`ReplayFeatures`
  from the replay): the range of motion of every leg joint that moves more than
  :data:`MOVING_JOINT_RANGE` (20 deg) in the capture; the moving leg (the foot that rises most
  above the other in the forward kinematics of the captured angles) and the peaks of its hip
  pitch, hip roll and knee with their times; the swing foot's peak height above the stance foot;
  the peak torso lean (angle of the torso's up axis from vertical, from roll and pitch);
* **position error** (``mpjpe_mm``): mean over frames and the points head, elbows, hands, knees,
  feet (:data:`POSITION_POINTS`) of the distance between the replayed robot's point and the same
  point of our Nao posed with the captured angles, both relative to the torso centre (the standard
  root-relative MPJPE); the reference torso is oriented by the captured roll and pitch and the
  replay's own yaw (heading is free, as in the fitness), so a lean missed counts too; mm;
* **foot skating** (``skate_mm_s``): mean horizontal speed of a sole centre over consecutive
  frames in which that sole carries weight (contact force > :data:`CONTACT_FORCE`), mm/s;
* **floor penetration** (``penetration_mm`` mean, ``penetration_max_mm``): depth of the lowest
  sole-box corner below the floor per frame, beyond a 1 mm tolerance (soft contacts sink a little),
  mm.

All of it is computed over a *scored window* (the motion and the paper's hold; frames beyond are
only checked for falls, see :mod:`optim.success`). Angles in rad, lengths in m unless named _mm.
"""

from __future__ import annotations

import math
import threading
from dataclasses import asdict, dataclass
from typing import Any

import mujoco
import numpy as np

from nao_workbench.sim.contacts import _runs, contact_schedule
from nao_workbench.sim.errors import MotionError
from nao_workbench.sim.fitness import hold_extend, joint_error_per_frame, torso_error_per_frame
from nao_workbench.sim.joints import LEG_JOINTS, NUM_JOINTS, joint_index
from nao_workbench.sim.model import AGENT_CYCLE, QPOS_JOINT0, load_model, standing_qpos
from nao_workbench.sim.motion import Motion
from nao_workbench.sim.rollout import Replay

__all__ = [
    "CONTACT_FORCE",
    "LEAN_MIN",
    "MOVING_JOINT_RANGE",
    "POSITION_POINTS",
    "PLANTED_TRIM",
    "FootPhase",
    "MotionMetrics",
    "ReferenceFeatures",
    "ReplayFeatures",
    "motion_metrics",
    "reference_features",
    "reference_world_qpos",
    "scored_window",
    "torso_lean",
]

MOVING_JOINT_RANGE = math.radians(20.0)
"""A leg joint whose captured range exceeds this carries the motion, rad."""
SWING_MIN_HEIGHT = 0.03
"""A foot that rises less than this above the other is no swing foot, m."""
CONTACT_FORCE = 5.0
"""A sole with more normal force than this is in contact, N (the Nao weighs 42 N)."""
PENETRATION_TOL = 0.001
"""Depth below the floor that soft contacts produce anyway and is not counted, m."""

POSITION_POINTS: dict[str, tuple[str, str]] = {
    "head": ("body", "head"),
    "l_elbow": ("joint", "LElbowYaw"),
    "l_hand": ("site", "l_hand"),
    "r_elbow": ("joint", "RElbowYaw"),
    "r_hand": ("site", "r_hand"),
    "l_knee": ("joint", "LKneePitch"),
    "l_foot": ("joint", "LAnklePitch"),
    "r_knee": ("joint", "RKneePitch"),
    "r_foot": ("joint", "RAnklePitch"),
}
"""Points of the position error: (kind, MuJoCo name), kind body/joint/site (the OpenNI limbs and head)."""

_LEG_PEAK_JOINTS = ("HipPitch", "HipRoll", "KneePitch")


def scored_window(replay: Replay, frames: int) -> Replay:
    """The first ``frames`` recorded frames of ``replay`` (falls counted only within them)."""
    if not 1 <= frames <= replay.num_frames:
        raise MotionError(f"scored window of {frames} frames outside the replay's 1..{replay.num_frames}")
    end_time = frames * AGENT_CYCLE + 1e-9
    fallen = replay.diverged | (
        np.isfinite(replay.fall_time) & (np.nan_to_num(replay.fall_time, nan=np.inf) <= end_time)
    )

    def opt(a: np.ndarray | None) -> np.ndarray | None:
        return None if a is None else a[:, :frames]

    return Replay(
        replay.qpos[:, :frames],
        replay.joint_angles[:, :frames],
        replay.torso_rpy[:, :frames],
        replay.torso_height[:, :frames],
        replay.foot_forces[:, :frames],
        fallen,
        np.where(fallen, replay.fall_time, np.nan),
        replay.diverged.copy(),
        replay.target_clip.copy(),
        min(replay.num_motion_frames, frames),
        opt(replay.max_joint_speed),
        opt(replay.max_torque),
    )


class _Kinematics:
    """Forward kinematics of our Nao: the position points and the sole boxes for many qpos rows."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.m = model
        self.d = mujoco.MjData(model)
        self.points = [
            (kind, {"body": model.body, "joint": model.joint, "site": model.site}[kind](name).id)
            for kind, name in POSITION_POINTS.values()
        ]
        self.soles = [model.geom(f"{s}_foot_geom").id for s in ("l", "r")]
        self.lock = threading.Lock()
        self.corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)

    def run(self, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For (N, nq) qpos: points (N, P, 3), sole centres (N, 2, 3), lowest sole corner z (N, 2)."""
        with self.lock:
            return self._run(qpos)

    def _run(self, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        m, d = self.m, self.d
        n = qpos.shape[0]
        kinds = {kind for kind, _ in self.points}
        xpos = np.empty((n, m.nbody, 3)) if "body" in kinds else None
        xanchor = np.empty((n, m.njnt, 3)) if "joint" in kinds else None
        site = np.empty((n, m.nsite, 3)) if "site" in kinds else None
        gpos = np.empty((n, m.ngeom, 3))
        gmat = np.empty((n, m.ngeom, 9))
        # the loop only runs the kinematics and copies (through views made once); the geometry is one numpy pass below
        d_qpos, d_xpos, d_xanchor, d_site, d_gpos, d_gmat = (
            d.qpos,
            d.xpos,
            d.xanchor,
            d.site_xpos,
            d.geom_xpos,
            d.geom_xmat,
        )
        for i in range(n):
            d_qpos[:] = qpos[i]
            mujoco.mj_kinematics(m, d)
            if xpos is not None:
                xpos[i] = d_xpos
            if xanchor is not None:
                xanchor[i] = d_xanchor
            if site is not None:
                site[i] = d_site
            gpos[i] = d_gpos
            gmat[i] = d_gmat
        gpos, gmat = gpos[:, self.soles], gmat[:, self.soles]
        source = {"body": xpos, "joint": xanchor, "site": site}
        pts = np.empty((n, len(self.points), 3))
        for j, (kind, ident) in enumerate(self.points):
            pts[:, j] = source[kind][:, ident]  # type: ignore[index]
        half = self.corners[None] * m.geom_size[self.soles][:, None]  # (2, 8, 3) sole corners in the geom frame
        world_z = gpos[:, :, None, 2] + np.einsum("skc,nsc->nsk", half, gmat.reshape(n, 2, 3, 3)[:, :, 2])
        return pts, gpos, world_z.min(axis=2)


_KINEMATICS: dict[int, _Kinematics] = {}


def _kin(model: mujoco.MjModel | None) -> _Kinematics:
    """One :class:`_Kinematics` per model object (it keeps the model alive, so the id stays unique)."""
    m = model or load_model()
    k = _KINEMATICS.get(id(m))
    if k is None or k.m is not m:
        k = _KINEMATICS[id(m)] = _Kinematics(m)
    return k


def _quat_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """(N, 3) (roll, pitch, yaw) -> (N, 4) MuJoCo quaternions of ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, p, y = (rpy[:, i] / 2 for i in range(3))
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.stack(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ],
        axis=1,
    )


def torso_lean(roll: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    """Angle between the torso's up axis and the vertical, rad, from roll and pitch."""
    return np.arccos(np.clip(np.cos(roll) * np.cos(pitch), -1.0, 1.0))


def _reference_qpos(angles: np.ndarray, rpy: np.ndarray, root: np.ndarray) -> np.ndarray:
    q = np.zeros((angles.shape[0], QPOS_JOINT0 + NUM_JOINTS))
    q[:, :3] = root
    q[:, 3:7] = _quat_from_rpy(rpy)
    q[:, QPOS_JOINT0:] = angles
    return q


PLANTED_TRIM = 0.2
"""s cut from each end of a planted phase that borders a lifted one: the capture's foot is planted until its ankle
rises :data:`sim.contacts.LIFT_ON` (10 cm, human scale), so those frames already carry the lift-off and touch-down."""
LIFT_WINDOW = 0.1
"""s by which a lifted phase's window is widened on each side when the replay's lift is measured (tracking lag)."""


@dataclass(frozen=True)
class FootPhase:
    """A lifted or planted phase of one foot in the capture's contact schedule, measured on our Nao posed as
    captured in the world (:func:`reference_world_qpos`).

    Attributes:
        foot: ``"left"`` or ``"right"``.
        lifted: a lifted phase (else planted; a planted phase is trimmed by :data:`PLANTED_TRIM` where it borders a
            lift).
        start, end: first and last frame time from the motion start, s.
        height: the sole's peak height above the floor (lowest corner) over the phase, m (robot scale).
        slide: planted phases: the sole centre's largest horizontal distance from where it stood at the phase's
            first frame, m (the captured angles' own drift; 0 for lifted phases).
        capture_peak: the capture's ankle's peak height above its floor over the phase, m (human scale,
            :class:`sim.contacts.Phase`; 0 for planted phases).
    """

    foot: str
    lifted: bool
    start: float
    end: float
    height: float
    slide: float = 0.0
    capture_peak: float = 0.0


def _support_order(lifted: np.ndarray, low: np.ndarray) -> np.ndarray:
    """(T,) index of the foot that carries the captured pose: a planted foot, kept while it stays planted; at first
    the foot planted longest over the motion (ties: the lower one at frame 0)."""
    planted = ~lifted
    share = planted.mean(axis=0)
    sup = int(np.argmax(share)) if share[0] != share[1] else int(low[0, 1] < low[0, 0])
    out = np.empty(lifted.shape[0], dtype=int)
    for t in range(lifted.shape[0]):
        if lifted[t, sup] and planted[t, 1 - sup]:
            sup = 1 - sup
        out[t] = sup
    return out


def reference_world_qpos(
    motion: Motion,
    model: mujoco.MjModel | None = None,
    lifted: np.ndarray | None = None,
    pelvis: np.ndarray | None = None,
) -> np.ndarray:
    """(T, nq) qpos of our Nao posed as captured in the world: the captured angles, the torso at ``pelvis`` ((T, 2) roll
    and pitch of the robot torso whose lower-body frame is the human's, rad: the frame the leg angles are mapped in;
    default the captured torso target, yaw 0), and the root placed so that the support foot stays where it was set down (its sole centre's horizontal
    position held) and the lower sole rests on the floor (the standing pose's sole height; a "lifted" foot that the
    captured angles put lower than the planted one carries the pose, as it would in physics).

    The support foot is a planted one of the capture's contact schedule (``lifted``: (T, 2) left / right lifted,
    default :func:`sim.contacts.contact_schedule` of the skeleton; none lifted without one), kept until it lifts while
    the other is planted. This is the captured motion in the robot's size: the lifts, planted feet and slides the
    success test compares a replay's world-frame feet with (a human's 50 cm lift is no Nao's)."""
    k = _kin(model)
    a = np.asarray(motion.angles, dtype=float)
    T = a.shape[0]
    if pelvis is not None:
        torso = np.asarray(pelvis, dtype=float)
        if torso.shape != (T, 2) or not np.isfinite(torso).all():
            raise MotionError(f"pelvis must be finite (T, 2) roll and pitch, got shape {torso.shape}")
    else:
        torso = np.zeros((T, 2)) if motion.torso is None else np.asarray(motion.torso, dtype=float)
    q = _reference_qpos(a, np.column_stack([torso, np.zeros(T)]), np.zeros((T, 3)))
    if lifted is None:
        lifted = (
            contact_schedule(motion.skeleton, motion.fps).lifted
            if motion.skeleton is not None
            else np.zeros((T, 2), dtype=bool)
        )
    _, soles, low = k.run(q)
    _, stand_soles, stand_low = k.run(standing_qpos(k.m)[None])
    floor = float(stand_low.min())
    sup = _support_order(lifted, low)
    anchor = stand_soles[0, sup[0], :2].copy()
    root = np.zeros((T, 3))
    for t in range(T):
        if t and sup[t] != sup[t - 1]:  # the new support foot stays where the last pose put it
            anchor = soles[t - 1, sup[t], :2] + root[t - 1, :2]
        root[t, :2] = anchor - soles[t, sup[t], :2]
        root[t, 2] = floor - low[t].min()
    q[:, :3] = root
    return q


def _foot_phases(
    q_world: np.ndarray, kin: "_Kinematics", lifted: np.ndarray, fps: float, capture_peaks: dict[str, list[float]]
) -> tuple[FootPhase, ...]:
    """The lifted and (trimmed) planted phases of both feet, measured on the world pose ``q_world``."""
    _, soles, low = kin.run(q_world)
    T = q_world.shape[0]
    trim = int(round(PLANTED_TRIM * fps))
    out = []
    for k, foot in enumerate(("left", "right")):
        lifts = iter(capture_peaks.get(foot, []))
        for a, b in _runs(lifted[:, k]):
            out.append(FootPhase(foot, True, a / fps, (b - 1) / fps, float(low[a:b, k].max()), 0.0, next(lifts, 0.0)))
        for a, b in _runs(~lifted[:, k]):
            a2, b2 = a + (trim if a > 0 else 0), b - (trim if b < T else 0)
            if b2 - a2 < 2:
                continue
            slide = float(np.linalg.norm(soles[a2:b2, k, :2] - soles[a2, k, :2], axis=1).max())
            out.append(FootPhase(foot, False, a2 / fps, (b2 - 1) / fps, float(low[a2:b2, k].max()), slide))
    return tuple(sorted(out, key=lambda p: (p.start, p.foot)))


@dataclass(frozen=True)
class ReferenceFeatures:
    """What the captured motion does (from its angles' forward kinematics and its torso), over its frames.

    Attributes:
        moving_joints: leg joints whose captured range exceeds :data:`MOVING_JOINT_RANGE`.
        ranges: captured range (max - min) of each moving joint, rad.
        moving_leg: ``"left"``, ``"right"`` or None (no foot rises :data:`SWING_MIN_HEIGHT` above the other).
        swing_peak: the moving leg's ankle's peak lift above the stance ankle along the torso's up
            axis (forward kinematics of the captured angles), m (0 without one).
        swing_peak_time: its time from the motion start, s.
        leg_peaks: for the moving leg's hip pitch, hip roll and knee: (signed peak deviation from
            the stand pose 0, rad; its time, s).
        lean_peak: peak torso lean of the capture, rad (0 without a captured torso).
        flight: the capture's flight phases (both feet off the floor, the body in free fall), (start,
            end) s from the motion start (:mod:`sim.contacts`; empty without a source skeleton).
        walks: the capture walks (two steps or more and a net travel beyond 0.5 m).
        contacts: the whole contact schedule (:meth:`sim.contacts.ContactSchedule.as_dict`), or None
            without a source skeleton.
        feet: every lifted and planted phase of the contact schedule, measured on our Nao posed as captured in the
            world (:class:`FootPhase`, :func:`reference_world_qpos`); empty without a source skeleton.
    """

    moving_joints: tuple[str, ...]
    ranges: dict[str, float]
    moving_leg: str | None
    swing_peak: float
    swing_peak_time: float
    leg_peaks: dict[str, tuple[float, float]]
    lean_peak: float
    flight: tuple[tuple[float, float], ...] = ()
    walks: bool = False
    contacts: dict[str, Any] | None = None
    feet: tuple[FootPhase, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["feet"] = [asdict(p) for p in self.feet]
        d["moving_joints"] = list(self.moving_joints)
        d["leg_peaks"] = {k: list(v) for k, v in self.leg_peaks.items()}
        d["flight"] = [list(p) for p in self.flight]
        return d

    @property
    def moving_leg_joints(self) -> tuple[str, ...]:
        """The moving leg's hip pitch, hip roll and knee (the joints whose ranges the success test
        judges); empty without a moving leg."""
        if self.moving_leg is None:
            return ()
        prefix = "L" if self.moving_leg == "left" else "R"
        return tuple(prefix + j for j in _LEG_PEAK_JOINTS)


def _foot_heights(points: np.ndarray, qpos: np.ndarray) -> np.ndarray:
    """(N, 2) heights of the left and right ankle points along the torso's up axis, m.

    Measured in the torso frame, a foot's lift over the other comes from the leg angles alone, so
    the capture (whose leg angles are relative to the pelvis, not to the leaning trunk that sets the
    torso target) and the replay compare like with like.
    """
    names = list(POSITION_POINTS)
    feet = points[:, [names.index("l_foot"), names.index("r_foot")]] - qpos[:, None, :3]
    w, x, y, _z = (qpos[:, 3 + i] for i in range(4))
    up = np.stack([2 * (x * _z + w * y), 2 * (y * _z - w * x), 1 - 2 * (x * x + y * y)], axis=1)  # torso z axis, world
    return np.einsum("nsk,nk->ns", feet, up)


def reference_features(
    motion: Motion, model: mujoco.MjModel | None = None, pelvis: np.ndarray | None = None
) -> ReferenceFeatures:
    """The features of the captured motion (see :class:`ReferenceFeatures`); ``pelvis``: the world pose's torso
    orientation (:func:`reference_world_qpos`; :func:`optim.success.capture_pelvis` gives the mapped one)."""
    a = np.asarray(motion.angles, dtype=float)
    leg = [joint_index(j) for j in LEG_JOINTS]
    rng = a[:, leg].max(axis=0) - a[:, leg].min(axis=0)
    moving = tuple(j for j, r in zip(LEG_JOINTS, rng) if r > MOVING_JOINT_RANGE)
    torso = np.zeros((a.shape[0], 2)) if motion.torso is None else np.asarray(motion.torso, dtype=float)
    rpy = np.column_stack([torso, np.zeros(a.shape[0])])
    q_ref = _reference_qpos(a, rpy, np.zeros((a.shape[0], 3)))
    pts, _, _ = _kin(model).run(q_ref)
    ankles = _foot_heights(pts, q_ref)
    lift = np.stack([ankles[:, 0] - ankles[:, 1], ankles[:, 1] - ankles[:, 0]], axis=1)
    side = int(np.argmax(lift.max(axis=0)))
    peak = float(lift[:, side].max())
    moving_leg = ("left", "right")[side] if peak >= SWING_MIN_HEIGHT else None
    dt = 1.0 / motion.fps
    peaks: dict[str, tuple[float, float]] = {}
    if moving_leg is not None:
        prefix = "L" if moving_leg == "left" else "R"
        for j in _LEG_PEAK_JOINTS:
            x = a[:, joint_index(prefix + j)]
            i = int(np.argmax(np.abs(x)))
            peaks[prefix + j] = (float(x[i]), i * dt)
    lean = torso_lean(torso[:, 0], torso[:, 1])
    schedule = contact_schedule(motion.skeleton, motion.fps) if motion.skeleton is not None else None
    feet: tuple[FootPhase, ...] = ()
    if schedule is not None:
        world = reference_world_qpos(motion, model, schedule.lifted, pelvis)
        lifts = {k: [p.peak for p in v] for k, v in schedule.lifts.items()}
        feet = _foot_phases(world, _kin(model), schedule.lifted, motion.fps, lifts)
    return ReferenceFeatures(
        moving_joints=moving,
        ranges={j: float(r) for j, r in zip(LEG_JOINTS, rng) if j in moving},
        moving_leg=moving_leg,
        swing_peak=peak if moving_leg else 0.0,
        swing_peak_time=float(np.argmax(lift[:, side]) * dt) if moving_leg else 0.0,
        leg_peaks=peaks,
        lean_peak=float(lean.max()) if motion.torso is not None else 0.0,
        flight=tuple((p.start, p.end) for p in schedule.flight) if schedule else (),
        walks=bool(schedule and schedule.walks),
        contacts=schedule.as_dict() if schedule else None,
        feet=feet,
    )


@dataclass(frozen=True)
class ReplayFeatures:
    """The same features measured on one replay (over its scored window).

    Attributes:
        range_ratio: per moving joint, the replay's range / the captured range.
        min_range_ratio: the smallest of them (1.0 without moving joints).
        swing_peak: the moving leg's ankle's peak lift above the other ankle along the torso's up axis, m.
        swing_ratio: ``swing_peak`` / the captured one (1.0 without a moving leg).
        swing_floor_peak: the moving leg's sole's peak height above the floor (lowest corner), m.
        leg_peaks: per moving-leg joint: (peak deviation in the captured peak's direction, rad; its time, s).
        lean_peak: peak torso lean, rad; lean_ratio: / the captured one (1.0 when the capture leans < 10 deg).
        airborne: per captured flight phase, the share of its frames in which neither sole bears load.
        foot_height: per phase of :attr:`ReferenceFeatures.feet`, the replay's sole's peak height above the floor
            (lowest corner, world frame, from the replay's qpos) over the phase, m; a lifted phase's window is widened by
            :data:`LIFT_WINDOW` on each side.
        foot_slide: per phase of :attr:`ReferenceFeatures.feet`, the replay's sole centre's largest horizontal distance
            from where it stood at the phase's first frame (planted phases; 0 for lifted ones), m.
    """

    range_ratio: dict[str, float]
    min_range_ratio: float
    swing_peak: float
    swing_ratio: float
    swing_floor_peak: float
    leg_peaks: dict[str, tuple[float, float]]
    lean_peak: float
    lean_ratio: float
    airborne: tuple[float, ...] = ()
    foot_height: tuple[float, ...] = ()
    foot_slide: tuple[float, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["leg_peaks"] = {k: list(v) for k, v in self.leg_peaks.items()}
        d["airborne"] = list(self.airborne)
        d["foot_height"] = list(self.foot_height)
        d["foot_slide"] = list(self.foot_slide)
        return d


def _replay_feet(
    phases: tuple[FootPhase, ...], soles: np.ndarray, low: np.ndarray, dt: float
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(peak sole height, slide) of a replay over each reference phase (see :class:`ReplayFeatures`)."""
    F = low.shape[0]
    widen = int(round(LIFT_WINDOW / dt))
    heights, slides = [], []
    for p in phases:
        k = 0 if p.foot == "left" else 1
        a, b = int(round(p.start / dt)), int(round(p.end / dt)) + 1
        if p.lifted:
            a, b = max(a - widen, 0), b + widen
        a, b = min(a, F - 1), max(min(b, F), min(a, F - 1) + 1)
        heights.append(float(low[a:b, k].max()))
        slides.append(0.0 if p.lifted else float(np.linalg.norm(soles[a:b, k, :2] - soles[a, k, :2], axis=1).max()))
    return tuple(heights), tuple(slides)


LEAN_MIN = math.radians(10.0)
"""A captured torso that leans less than this has no lean to keep, rad."""


@dataclass(frozen=True)
class MotionMetrics:
    """One replay's figures over the scored window (errors rad^2, lengths mm, speeds mm/s)."""

    fitness: float
    joint_error: float
    torso_error: float
    fallen: bool
    fall_time: float | None
    mpjpe_mm: float
    skate_mm_s: float
    penetration_mm: float
    penetration_max_mm: float
    features: ReplayFeatures

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["features"] = self.features.as_dict()
        return d


def motion_metrics(
    replay: Replay,
    motion: Motion,
    *,
    joints: tuple[str, ...] = LEG_JOINTS,
    reference: ReferenceFeatures | None = None,
    model: mujoco.MjModel | None = None,
) -> list[MotionMetrics]:
    """Metrics of every candidate of ``replay`` (already cut to its scored window) against ``motion``."""
    ref = reference or reference_features(motion, model)
    kin = _kin(model)
    B, F = replay.batch_size, replay.num_frames
    je = joint_error_per_frame(replay, motion.angles, joints).mean(axis=1)
    te = torso_error_per_frame(replay, motion.torso).mean(axis=1)
    cap = hold_extend(motion.angles, F)
    cap_torso = np.zeros((F, 2)) if motion.torso is None else hold_extend(motion.torso, F)
    dt = AGENT_CYCLE
    out = []
    for b in range(B):
        q = replay.qpos[b]
        pts, soles, low = kin.run(q)
        rpy_ref = np.column_stack([cap_torso, replay.torso_rpy[b, :, 2]])
        ref_pts, _, _ = kin.run(_reference_qpos(cap, rpy_ref, q[:, :3]))
        mpjpe = float(np.linalg.norm(pts - ref_pts, axis=2).mean()) * 1000.0
        contact = replay.foot_forces[b] > CONTACT_FORCE  # (F, 2)
        both = contact[1:] & contact[:-1]
        speed = np.linalg.norm(np.diff(soles[:, :, :2], axis=0), axis=2) / dt  # (F-1, 2)
        skate = float(speed[both].mean()) * 1000.0 if both.any() else 0.0
        depth = np.maximum(-low.min(axis=1) - PENETRATION_TOL, 0.0)
        ang = replay.joint_angles[b]
        ratios = {}
        for j in ref.moving_joints:
            i = joint_index(j)
            ratios[j] = float((ang[:, i].max() - ang[:, i].min()) / ref.ranges[j])
        feet = _foot_heights(pts, q)
        if ref.moving_leg is not None:
            s = 0 if ref.moving_leg == "left" else 1
            lift = feet[:, s] - feet[:, 1 - s]
            swing = float(lift.max())
            swing_ratio = swing / ref.swing_peak
            swing_floor = float(low[:, s].max())
        else:
            swing, swing_ratio, swing_floor = 0.0, 1.0, 0.0
        peaks = {}
        for j, (v, _) in ref.leg_peaks.items():
            x = ang[:, joint_index(j)] * (1.0 if v >= 0 else -1.0)
            i = int(np.argmax(x))
            peaks[j] = (float(x[i]) * (1.0 if v >= 0 else -1.0), i * dt)
        lean = torso_lean(replay.torso_rpy[b, :, 0], replay.torso_rpy[b, :, 1])
        lean_peak = float(lean.max())
        lean_ratio = lean_peak / ref.lean_peak if ref.lean_peak >= LEAN_MIN else 1.0
        unloaded = ~contact.any(axis=1)
        airborne = tuple(float(unloaded[int(round(a / dt)) : int(round(e / dt)) + 1].mean()) for a, e in ref.flight)
        heights, slides = _replay_feet(ref.feet, soles, low, dt)
        feats = ReplayFeatures(
            range_ratio=ratios,
            min_range_ratio=min(ratios.values(), default=1.0),
            swing_peak=swing,
            swing_ratio=float(swing_ratio),
            swing_floor_peak=swing_floor,
            leg_peaks=peaks,
            lean_peak=lean_peak,
            lean_ratio=float(lean_ratio),
            airborne=airborne,
            foot_height=heights,
            foot_slide=slides,
        )
        fallen = bool(replay.fallen[b])
        out.append(
            MotionMetrics(
                fitness=float(je[b] + te[b]),
                joint_error=float(je[b]),
                torso_error=float(te[b]),
                fallen=fallen,
                fall_time=float(replay.fall_time[b]) if fallen and np.isfinite(replay.fall_time[b]) else None,
                mpjpe_mm=mpjpe,
                skate_mm_s=skate,
                penetration_mm=float(depth.mean()) * 1000.0,
                penetration_max_mm=float(depth.max()) * 1000.0,
                features=feats,
            )
        )
    return out
