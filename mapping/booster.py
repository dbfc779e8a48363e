"""Skeleton to Booster T1 / K1 joint angles: the paper's mapping (§2) on each robot's own kinematics.

:func:`map_to_booster` takes the same :class:`mapping.skeleton.Skeleton` as the Nao's mapping
(:mod:`mapping.retarget`), resampled to 50 Hz, and returns a :class:`BoosterMotion`: per frame the
robot's actuated joint angles (T1 23, K1 22; rad, the robot's actuator order, the MJCF's joint
names), clipped to the MJCF ranges with a report of what was clipped, and the torso target.

* **Arms**, by projection onto the upper-body frame (:func:`mapping.frames.torso_rotation_for_rest`
  with the robot's own rest frames, :func:`mapping.booster_kinematics.booster_rest_frames`): the
  shoulder pitch and roll turn the robot's zero-pose upper arm onto the human's, the upper-arm twist
  and the elbow bend turn its forearm onto the human's, in the upper-arm frame of the clipped
  shoulder. Each pair is one rotation about two of the robot's own axes read from the MJCF
  (:func:`two_axis_angles`), so the signs are the MJCF's. Of the shoulder's two solutions the one
  that needs less clipping is taken, then the one nearer the stand pose; of the elbow's, the one
  that bends the way the joint's range allows. A straight elbow leaves the twist undefined: it
  fades to 0 below ``straight_elbow_deg`` of bend (:func:`mapping.frames.bend_weight`), as the Nao's
  ElbowYaw does.
* **Legs**, by the paper's lookup table from the robot's own forward kinematics
  (:func:`mapping.booster_kinematics.booster_leg_table`: MuJoCo over a grid of hip pitch, roll and
  yaw within their ranges). The Booster hip turns pitch first, so no single joint rotates the leg
  inside its plane as the Nao's HipPitch does: the key is the leg-plane normal (thigh x tibia, with
  the Nao's straight-knee fallback, :func:`mapping.legs.leg_plane`) *and* the thigh direction. The
  nearest entry is refined by a few damped Gauss-Newton steps within the ranges (the table step
  alone leaves up to ~2.6 deg); the knee is the thigh-tibia angle less the robot's straight-leg
  offset; the ankles turn the sole parallel to the ground by default (the Nao's ``ours`` method),
  from the clipped hip and knee, or stay 0.
* **Waist** (T1): the twist of the human's chest against the pelvis, i.e. of the upper-body torso
  orientation against the lower-body one, about the waist axis. The legs are measured in the
  lower-body frame (the T1's legs hang from its waist body), the arms in the upper one, as on the Nao.
* **Head**: 0, as on the Nao (the skeleton says nothing about it).
* **Torso target**: (roll, pitch) per frame, rad, of the upper-body frame (default; ``torso_frame``),
  calibrated to the person's neutral stance as for the Nao (:mod:`mapping.calibration`), else
  against the robot's own rest frame.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from nao_workbench.mapping.booster_kinematics import (
    ARM_ACTUATORS,
    LEG_ACTUATORS,
    LEG_TABLE_STEP_DEG,
    SIDES,
    BoosterGeometry,
    Hinge,
    booster_geometry,
    booster_leg_table,
    booster_rest_frames,
    chain_rotation,
    hip_key,
)
from nao_workbench.mapping.calibration import TorsoCalibration, calibrated_torso_orientation, torso_calibration
from nao_workbench.mapping.errors import CaptureError
from nao_workbench.mapping.frames import (
    bend_weight,
    joint_positions,
    to_body,
    torso_rotation_for_rest,
    unit,
    upper_body_rotation,
)
from nao_workbench.mapping.legs import leg_plane
from nao_workbench.mapping.preprocess import resample
from nao_workbench.mapping.skeleton import Skeleton
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.joints import ClampReport, clamp_to_ranges
from nao_workbench.sim.motion import CONTROL_FPS, SKELETON_JOINTS
from nao_workbench.sim.orientation import rpy_from_matrix
from nao_workbench.sim.pd_replay import BOOSTER_NAMES, booster

__all__ = ["TORSO_FRAMES", "BoosterMappingCfg", "BoosterMotion", "map_to_booster", "two_axis_angles"]

TORSO_FRAMES: tuple[str, ...] = ("upper", "lower")
"""Body frames that can define the torso target."""

_REFINE_DAMPING = 1e-6  # Gauss-Newton damping (rad^-2 scale of the key's unit vectors)
_FD_STEP = 1e-6  # rad, finite-difference step of the hip Jacobian


@dataclass(frozen=True)
class BoosterMappingCfg:
    """How a skeleton becomes Booster joint angles.

    Attributes:
        sole_parallel: ankles that keep the soles parallel to the ground (default, the Nao's ``ours``); else 0.
        straight_knee_deg: knee bend, deg, below which the leg plane fades to the fallback plane.
        straight_elbow_deg: elbow bend, deg, below which the upper-arm twist fades to 0.
        torso_frame: the body frame whose orientation is the torso target: ``"upper"`` or ``"lower"``.
        calibrate_torso: measure the torso target against the person's neutral stance (as for the Nao).
        table_step_deg: grid step of the leg table, deg.
        refine_steps: Gauss-Newton steps after the table lookup (0: the table entry as it is).
    """

    sole_parallel: bool = True
    straight_knee_deg: float = 15.0
    straight_elbow_deg: float = 15.0
    torso_frame: str = "upper"
    calibrate_torso: bool = True
    table_step_deg: float = LEG_TABLE_STEP_DEG
    refine_steps: int = 6

    def __post_init__(self) -> None:
        for name in ("sole_parallel", "calibrate_torso"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise WorkbenchError(f"BoosterMappingCfg.{name} must be True or False, got {getattr(self, name)!r}")
        for name in ("straight_knee_deg", "straight_elbow_deg"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and 0.0 <= value <= 90.0):
                raise WorkbenchError(f"BoosterMappingCfg.{name} must be a number of degrees in 0..90, got {value!r}")
        if self.torso_frame not in TORSO_FRAMES:
            raise WorkbenchError(
                f"BoosterMappingCfg.torso_frame {self.torso_frame!r} is invalid; valid: {', '.join(TORSO_FRAMES)}"
            )
        step = self.table_step_deg
        if not (isinstance(step, (int, float)) and 0.5 <= step <= 15.0):
            raise WorkbenchError(
                f"BoosterMappingCfg.table_step_deg must be a number of degrees in 0.5..15, got {step!r}"
            )
        if isinstance(self.refine_steps, bool) or not (
            isinstance(self.refine_steps, int) and 0 <= self.refine_steps <= 50
        ):
            raise WorkbenchError(
                f"BoosterMappingCfg.refine_steps must be an integer in 0..50, got {self.refine_steps!r}"
            )


@dataclass(frozen=True, eq=False)
class BoosterMotion:
    """A skeleton mapped to a Booster robot.

    Attributes:
        robot: ``"booster-t1"`` or ``"booster-k1"``.
        angles: (T, n) joint angles, rad, the robot's actuator order, within the MJCF ranges.
        actuators: the actuator names (``he1`` ... ``rle6``), what an agent commands.
        joints: the MJCF joint names, same order.
        fps: frame rate, Hz (50: one frame per 20 ms agent cycle).
        torso: (T, 2) torso target (roll, pitch), rad (:mod:`sim.orientation`: roll right, pitch forward positive).
        clip: per MJCF joint name that was clipped: ``max_excursion_rad``/``_deg``, ``frames``, ``share``
            (:data:`sim.joints.ClampReport`); joints never clipped are absent.
        leg_misfit: per side (``l``, ``r``): the largest angle between the capture's and the robot's thigh
            and leg plane after the table and its refinement, ``thigh_deg``, ``plane_deg``.
        source: the capture the skeleton was read from.
        meta: the configuration, the torso calibration, the table step.
    """

    robot: str
    angles: np.ndarray
    actuators: tuple[str, ...]
    joints: tuple[str, ...]
    fps: float
    torso: np.ndarray
    clip: ClampReport
    leg_misfit: dict[str, dict[str, float]]
    source: str = "<memory>"
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def num_frames(self) -> int:
        """Number of frames T."""
        return int(self.angles.shape[0])

    def joint(self, name: str) -> np.ndarray:
        """(T,) angles of one joint, by actuator (``"lle4"``) or MJCF name (``"Left_Knee_Pitch"``), rad."""
        for names in (self.actuators, self.joints):
            if name in names:
                return self.angles[:, names.index(name)]
        raise WorkbenchError(f"{self.robot} has no joint {name!r}; valid: {', '.join(self.actuators)}")


def two_axis_angles(
    a1: np.ndarray, a2: np.ndarray, u: np.ndarray, v: np.ndarray
) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """Both solutions (theta1, theta2) of ``R(a1, theta1) R(a2, theta2) u = v``, rad, (T,) each.

    ``a1``, ``a2``: unit axes (3,); ``u``: unit vector (3,); ``v``: unit vectors (T, 3). theta2 makes
    ``a1 . R(a2, theta2) u = a1 . v`` (the component along a1 is what theta1 cannot change), theta1 then
    turns the rest about a1 onto v (Paden-Kahan subproblem 2). A ``v`` out of reach gets the nearest
    reachable direction.
    """
    along = (a2 @ u) * a2
    perp = u - along
    A = a1 @ perp
    B = a1 @ np.cross(a2, u)
    C = v @ a1 - a1 @ along
    rho = math.hypot(A, B)
    phi = math.atan2(B, A)
    half = np.arccos(np.clip(C / max(rho, 1e-12), -1.0, 1.0))
    out = []
    for raw in (phi + half, phi - half):
        t2 = (raw + np.pi) % (2 * np.pi) - np.pi
        w = along + np.cos(t2)[:, None] * perp + np.sin(t2)[:, None] * np.cross(a2, u)
        t1 = np.arctan2(np.cross(w, v) @ a1, np.sum(w * v, axis=-1) - (w @ a1) * (v @ a1))
        out.append((t1, t2))
    return out[0], out[1]


def _choose(
    branches: tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
    hinges: tuple[Hinge, Hinge],
    prefer: tuple[float, float],
) -> tuple[np.ndarray, np.ndarray]:
    """Per frame the branch that needs less clipping, then the one nearer ``prefer`` (rad)."""
    cost = []
    for t1, t2 in branches:
        clipping = hinges[0].excursion(t1) + hinges[1].excursion(t2)
        cost.append((clipping, np.abs(t1 - prefer[0]) + np.abs(t2 - prefer[1])))
    (c0, d0), (c1, d1) = cost
    second = (c1 < c0 - 1e-9) | ((np.abs(c1 - c0) <= 1e-9) & (d1 < d0))
    return tuple(np.where(second, b, a) for a, b in zip(*branches))  # type: ignore[return-value]


def _points(geo: BoosterGeometry, *names: str) -> list[np.ndarray]:
    return [geo.points[SKELETON_JOINTS.index(n)] for n in names]


def _arm(geo: BoosterGeometry, side: str, upper_arm: np.ndarray, forearm: np.ndarray, cfg: BoosterMappingCfg) -> list:
    """Shoulder pitch, roll, twist, elbow bend (T,) each, rad (shoulder unclipped; elbow in the clipped shoulder's frame)."""
    h = [geo.hinges[side + a] for a in ARM_ACTUATORS]
    stand = geo.robot.stand_pose
    sh, el, ha = _points(geo, f"{side}_shoulder", f"{side}_elbow", f"{side}_hand")
    v0, f0 = unit(el - sh), unit(ha - el)
    pitch, roll = _choose(
        two_axis_angles(h[0].axis, h[1].axis, v0, unit(upper_arm)), (h[0], h[1]), (stand[h[0].index], stand[h[1].index])
    )
    wl = to_body(chain_rotation(h[:2], [h[0].clip(pitch), h[1].clip(roll)]), unit(forearm))
    twist, bend = _choose(
        two_axis_angles(h[2].axis, h[3].axis, f0, wl), (h[2], h[3]), (0.0, 0.5 * (h[3].lower + h[3].upper))
    )
    bent = np.arccos(np.clip(wl @ f0, -1.0, 1.0))
    return [pitch, roll, twist * bend_weight(bent, math.radians(cfg.straight_elbow_deg)), bend]


def _refine(geo: BoosterGeometry, side: str, hip: np.ndarray, target: np.ndarray, steps: int) -> np.ndarray:
    """Damped Gauss-Newton on the key (thigh, normal), hip angles kept within their ranges."""
    h = [geo.hinges[side + a] for a in LEG_ACTUATORS[:3]]
    lo, hi = np.array([x.lower for x in h]), np.array([x.upper for x in h])
    for _ in range(steps):
        base = hip_key(geo, side, hip)
        r = base - target
        J = np.stack([(hip_key(geo, side, hip + _FD_STEP * e) - base) / _FD_STEP for e in np.eye(3)], axis=-1)
        JtJ = np.einsum("tki,tkj->tij", J, J) + _REFINE_DAMPING * np.eye(3)
        step = np.linalg.solve(JtJ, -np.einsum("tki,tk->ti", J, r)[..., None])[..., 0]
        hip = np.clip(hip + step, lo, hi)
    return hip


def _leg(
    geo: BoosterGeometry, side: str, thigh: np.ndarray, tibia: np.ndarray, up: np.ndarray, cfg: BoosterMappingCfg
) -> tuple[list, dict[str, float]]:
    """The six leg angles (T,) each, rad (hip within range; knee unclipped; ankles from the clipped chain), and the misfit."""
    h = [geo.hinges[side + a] for a in LEG_ACTUATORS]
    t = unit(thigh)
    normal, bend = leg_plane(t, unit(tibia), straight_knee_deg=cfg.straight_knee_deg)
    target = np.concatenate([t, normal], axis=-1)
    table = booster_leg_table(geo.robot, side, cfg.table_step_deg)
    _, idx = table.tree.query(target)
    hip = _refine(geo, side, table.hip[idx], target, cfg.refine_steps)
    got = hip_key(geo, side, hip)
    misfit = {
        f"{part}_deg": float(np.degrees(np.arccos(np.clip(np.sum(got[:, k] * target[:, k], -1), -1.0, 1.0))).max())
        for part, k in (("thigh", slice(0, 3)), ("plane", slice(3, 6)))
    }
    hp, kn, ft = _points(geo, f"{side}_hip", f"{side}_knee", f"{side}_foot")
    t0, b0, n0 = kn - hp, ft - kn, h[3].axis
    offset = math.atan2(float(np.cross(t0, b0) @ n0), float(t0 @ b0))
    knee = bend - offset
    angles = [hip[:, 0], hip[:, 1], hip[:, 2], knee]
    if cfg.sole_parallel:
        g = to_body(chain_rotation(h[:4], [*angles[:3], h[3].clip(knee)]), up)
        pitch, roll = _choose(two_axis_angles(h[4].axis, h[5].axis, geo.sole_up[side], g), (h[4], h[5]), (0.0, 0.0))
        angles += [pitch, roll]
    else:
        angles += [np.zeros_like(knee), np.zeros_like(knee)]
    return angles, misfit


def _twist(rotation: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """(T,) twist angle of (T, 3, 3) rotations about a unit ``axis`` (swing-twist decomposition), rad."""
    q = Rotation.from_matrix(rotation).as_quat()  # x, y, z, w
    return 2.0 * np.arctan2(q[:, :3] @ axis, q[:, 3])


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def map_to_booster(
    skeleton: Skeleton,
    robot: str = "booster-t1",
    cfg: BoosterMappingCfg = BoosterMappingCfg(),
    *,
    calibration: TorsoCalibration | None | str = "self",
) -> BoosterMotion:
    """Map a captured skeleton to a Booster's joint angles at 50 Hz (the module docstring says how).

    Args:
        skeleton: the capture (:func:`mapping.capture.load_capture`), any frame rate (resampled to 50 Hz).
        robot: ``"booster-t1"`` or ``"booster-k1"``.
        cfg: :class:`BoosterMappingCfg`.
        calibration: the capture's :class:`TorsoCalibration` (e.g. found in the whole recording when
            ``skeleton`` is a segment), None (none: the robot's rest frame), or ``"self"`` (find it in ``skeleton``).
    """
    if not isinstance(skeleton, Skeleton):
        raise WorkbenchError(f"map_to_booster needs a mapping.skeleton.Skeleton, got {type(skeleton).__name__}")
    if not isinstance(cfg, BoosterMappingCfg):
        raise WorkbenchError(f"cfg must be a BoosterMappingCfg, got {type(cfg).__name__}")
    if robot not in BOOSTER_NAMES:
        raise WorkbenchError(f"robot: {robot!r} is not a Booster robot; valid choices: {', '.join(BOOSTER_NAMES)}")
    if abs(skeleton.fps - CONTROL_FPS) > 1e-9:
        skeleton = resample(skeleton, CONTROL_FPS)
    p, origin = skeleton.positions, skeleton.source
    upper_body_rotation(p, origin=origin)  # NaN, missing or coinciding joints: a CaptureError naming them
    geo = booster_geometry(robot)
    rest = booster_rest_frames(robot)
    arm_torso = torso_rotation_for_rest(p, "upper", rest, origin=origin)
    leg_torso = torso_rotation_for_rest(p, "lower", rest, origin=origin)
    raw = np.zeros((p.shape[0], geo.num_actuated))
    stand = np.asarray(booster(robot).stand_pose)
    misfit: dict[str, dict[str, float]] = {}
    for s in SIDES:
        sh, el, ha, hp, kn, ft = (
            joint_positions(p, f"{s}_{j}") for j in ("shoulder", "elbow", "hand", "hip", "knee", "foot")
        )
        arm = _arm(geo, s, to_body(arm_torso, el - sh), to_body(arm_torso, ha - el), cfg)
        leg, misfit[s] = _leg(geo, s, to_body(leg_torso, kn - hp), to_body(leg_torso, ft - kn), leg_torso[:, 2, :], cfg)
        for names, values in ((ARM_ACTUATORS, arm), (LEG_ACTUATORS, leg)):
            for a, v in zip(names, values):
                raw[:, geo.hinges[s + a].index] = v
    for head in ("he1", "he2"):
        raw[:, geo.hinges[head].index] = stand[geo.hinges[head].index]
    if geo.has("te1"):  # the chest's twist against the pelvis, about the waist axis
        waist = geo.hinges["te1"]
        raw[:, waist.index] = _wrap(_twist(np.swapaxes(arm_torso, -1, -2) @ leg_torso, waist.axis))
    if not np.all(np.isfinite(raw)):
        frame = int(np.argmax(~np.all(np.isfinite(raw), axis=1)))
        raise CaptureError(
            f"{origin}: the mapped angles are not finite (first at frame {frame}); is the skeleton degenerate?"
        )
    angles, report = clamp_to_ranges(raw, geo.lower, geo.upper, names=geo.joints)
    angles.setflags(write=False)
    cal_meta: dict[str, Any] | None = None
    if cfg.calibrate_torso:
        if isinstance(calibration, str):
            calibration = torso_calibration(p, skeleton.fps, start_time=float(skeleton.times[0]), origin=origin)
        cal_meta = {"found": False} if calibration is None else {"found": True, **calibration.as_dict()}
    if cfg.calibrate_torso and isinstance(calibration, TorsoCalibration):
        rpy = calibrated_torso_orientation(p, calibration, cfg.torso_frame, origin=origin)
    else:
        rpy = rpy_from_matrix(torso_rotation_for_rest(p, cfg.torso_frame, rest, origin=origin))
    torso = np.ascontiguousarray(rpy[:, :2])
    torso.setflags(write=False)
    meta = {"cfg": asdict(cfg), "torso_calibration": cal_meta, "first_frame_s": float(skeleton.times[0])}
    return BoosterMotion(
        robot=geo.robot.name,
        angles=angles,
        actuators=geo.actuators,
        joints=geo.joints,
        fps=CONTROL_FPS,
        torso=torso,
        clip=report,
        leg_misfit=misfit,
        source=origin,
        meta=meta,
    )
