"""Skeleton to Nao motion: the paper's mapping (§2) end to end, with clamping to the joint ranges.

:func:`map_skeleton` takes a :class:`mapping.skeleton.Skeleton` (resampled to 50 Hz if needed) and
returns a :class:`sim.motion.Motion`:

* arms from the upper-body frame (:mod:`mapping.arms`), legs from the lower-body frame and the
  lookup table (:mod:`mapping.legs`); head 0; ankles 0 or sole-parallel (:class:`MappingOptions`);
* every angle clamped to its joint range (:mod:`sim.joints`); the clamp report gives per joint the
  largest excursion beyond the range (rad) and the share of frames that were clamped;
* ``Motion.torso``: the human torso (roll, pitch) from the lower-body frame
  (:func:`mapping.frames.torso_orientation`); ``Motion.skeleton``: the 50 Hz positions;
* ``Motion.meta``: ``mapping`` (options, clamp report, leg-plane misfit, table step), ``source``,
  ``segment`` (requested start/end and the times covered, s in the file's clock) and ``capture``
  (the reader's facts).

:func:`map_capture` reads a file with :func:`mapping.capture.load_capture` first.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nao_workbench.mapping.arms import map_arms
from nao_workbench.mapping.bvh import JointSource
from nao_workbench.mapping.calibration import TorsoCalibration, calibrated_torso_orientation, torso_calibration
from nao_workbench.mapping.capture import load_capture
from nao_workbench.mapping.errors import CaptureError
from nao_workbench.mapping.frames import robot_torso_rotation, torso_orientation
from nao_workbench.mapping.legs import TABLE_STEP_DEG, map_legs
from nao_workbench.mapping.preprocess import resample
from nao_workbench.mapping.skeleton import Skeleton, Units
from nao_workbench.sim.errors import MotionError, WorkbenchError
from nao_workbench.sim.joints import JOINT_NAMES, NUM_JOINTS, ClampReport, clamp_to_ranges
from nao_workbench.sim.motion import CONTROL_FPS, Motion
from nao_workbench.sim.robots import DEFAULT_ROBOT, robot_names
from nao_workbench.sim.robots import robot as robot_profile

__all__ = ["MappingOptions", "format_clamp_report", "load_segment", "map_capture", "map_positions", "map_skeleton"]

"""Per NAOqi joint: ``max_rad`` (largest excursion beyond the range, rad) and ``share`` (of frames clamped, 0..1)."""


TORSO_FRAMES = ("upper", "lower")
"""Body frames that can define the captured torso orientation."""


@dataclass(frozen=True)
class MappingOptions:
    """How a skeleton becomes joint angles.

    Attributes:
        sole_parallel: ankles that keep the soles parallel to the ground (the paper: ankles 0).
        shared_hip_yaw_pitch: one HipYawPitch for both legs (the mean of both), as the real Nao's
            single motor; HipRoll and HipPitch are re-solved for it.
        straight_knee_deg: knee bend, deg, below which the leg plane (undefined for a straight leg)
            fades to the plane closest to the sagittal one.
        straight_elbow_deg: elbow bend, deg, below which ElbowYaw (undefined for a straight arm)
            fades to 0.
        torso_frame: the body frame whose orientation is the captured torso orientation (the
            fitness target): ``"upper"`` (trunk: shoulders, neck, torso; default) or ``"lower"``
            (pelvis). The trunk is what "leaning the torso" means (the paper's side motion), and a
            pelvis that hikes with a lifted leg (30 deg roll in CMU 05_14's arabesque, while the
            trunk stays within 12 deg of upright) is no lean for the robot to copy: with the
            pelvis target CMA-ES found no standing arabesque in 3000 evaluations, with the trunk
            target it found one within 800.
        robot: the robot profile (:mod:`sim.robots`) whose kinematics (the leg lookup table, the arm
            geometry, the rest frames) and joint ranges the motion is mapped to. A robot with one
            HipYawPitch motor for both legs (the H25) always gets the shared HipYawPitch.
    """

    sole_parallel: bool = False
    shared_hip_yaw_pitch: bool = False
    straight_knee_deg: float = 15.0
    straight_elbow_deg: float = 15.0
    torso_frame: str = "upper"
    calibrate_torso: bool = True
    robot: str = DEFAULT_ROBOT

    def __post_init__(self) -> None:
        for name in ("sole_parallel", "shared_hip_yaw_pitch", "calibrate_torso"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise WorkbenchError(f"MappingOptions.{name} must be True or False, got {getattr(self, name)!r}")
        for name in ("straight_knee_deg", "straight_elbow_deg"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and 0.0 <= value <= 90.0):
                raise WorkbenchError(f"MappingOptions.{name} must be a number of degrees in 0..90, got {value!r}")
        if self.torso_frame not in TORSO_FRAMES:
            raise WorkbenchError(
                f"MappingOptions.torso_frame {self.torso_frame!r} is invalid; valid: {', '.join(TORSO_FRAMES)}"
            )
        if self.robot not in robot_names():
            raise WorkbenchError(
                f"MappingOptions.robot {self.robot!r} is unknown; valid robots: {', '.join(robot_names())}"
            )

    @property
    def hip_yaw_pitch_shared(self) -> bool:
        """One HipYawPitch for both legs: asked for, or the robot has one motor for both."""
        return self.shared_hip_yaw_pitch or bool(robot_profile(self.robot).coupled_joints)


def format_clamp_report(report: ClampReport, misfit: dict[str, dict[str, float]] | None = None) -> str:
    """Human-readable lines: the clamped joints (deg, % of frames), or a line saying none was."""
    rows = [(n, r) for n, r in report.items() if r["share"] > 0]
    lines = ["clamped to the joint ranges:" if rows else "clamped to the joint ranges: none"]
    for name, r in rows:
        lines.append(
            f"  {name:16s} max {r['max_excursion_deg']:7.2f} deg beyond range, {100 * r['share']:5.1f} % of frames"
        )
    for side, m in (misfit or {}).items():
        lines.append(
            f"  {side} leg plane: max {math.degrees(m['max_rad']):6.2f} deg from the nearest reachable plane,"
            f" {100 * m['share']:5.1f} % of frames over {m['threshold_deg']:.1f} deg"
        )
    return "\n".join(lines)


def raw_joint_angles(
    positions: np.ndarray, options: MappingOptions, origin: str
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(T, 22) unclamped angles and the leg-plane misfit per side (T,), rad."""
    robot = options.robot
    arm_torso = robot_torso_rotation(positions, "upper", origin=origin, robot=robot)
    leg_torso = robot_torso_rotation(positions, "lower", origin=origin, robot=robot)
    arms = map_arms(positions, arm_torso, straight_elbow_deg=options.straight_elbow_deg, robot=robot)
    legs = map_legs(
        positions,
        leg_torso,
        sole_parallel=options.sole_parallel,
        shared_hip_yaw_pitch=options.hip_yaw_pitch_shared,
        straight_knee_deg=options.straight_knee_deg,
        robot=robot,
    )
    angles = np.zeros((positions.shape[0], NUM_JOINTS))
    for j, name in enumerate(JOINT_NAMES):
        if name in arms:
            angles[:, j] = arms[name]
        elif name in legs.angles:
            angles[:, j] = legs.angles[name]
    return angles, legs.plane_misfit


def _map(
    skeleton: Skeleton,
    options: MappingOptions,
    requested: dict[str, Any],
    calibration: "TorsoCalibration | None | str" = "self",
) -> Motion:
    """``calibration``: the capture's :class:`TorsoCalibration`, None (none found), or ``"self"``
    (find it in ``skeleton`` itself)."""
    if not isinstance(options, MappingOptions):
        raise WorkbenchError(f"options must be a MappingOptions, got {type(options).__name__}")
    if abs(skeleton.fps - CONTROL_FPS) > 1e-9:
        skeleton = resample(skeleton, CONTROL_FPS)
    positions = skeleton.positions
    raw, misfit = raw_joint_angles(positions, options, skeleton.source)
    profile = robot_profile(options.robot)
    angles, report = clamp_to_ranges(raw, profile.lower_limits(), profile.upper_limits())
    threshold = 2.0 * TABLE_STEP_DEG
    misfit_report = {
        side: {
            "max_rad": float(m.max()),
            "share": float((m > math.radians(threshold)).mean()),
            "threshold_deg": threshold,
        }
        for side, m in misfit.items()
    }
    cal_meta: dict[str, Any] | None = None
    if options.calibrate_torso:
        if isinstance(calibration, str):
            calibration = torso_calibration(
                positions, skeleton.fps, start_time=float(skeleton.times[0]), origin=skeleton.source
            )
        if calibration is None:
            cal_meta = {"found": False, "note": "no neutral standing interval; the Nao's rest frame is used"}
            rpy = torso_orientation(positions, options.torso_frame, origin=skeleton.source, robot=options.robot)
        else:
            cal_meta = {"found": True, **calibration.as_dict()}
            rpy = calibrated_torso_orientation(positions, calibration, options.torso_frame, origin=skeleton.source)
    else:
        rpy = torso_orientation(positions, options.torso_frame, origin=skeleton.source, robot=options.robot)
    times = skeleton.times
    meta = {
        "mapping": {
            "options": asdict(options),
            "torso_frame": options.torso_frame,
            "robot": options.robot,
            "table_step_deg": TABLE_STEP_DEG,
            "clamp": report,
            "leg_plane_misfit": misfit_report,
            "torso_calibration": cal_meta,
        },
        "source": skeleton.source,
        "segment": {**requested, "first_frame_s": float(times[0]), "last_frame_s": float(times[-1])},
        "capture": skeleton.meta,
    }
    name = Path(skeleton.source).stem if skeleton.source and not skeleton.source.startswith("<") else "mapped"
    try:
        return Motion(
            angles=angles,
            fps=CONTROL_FPS,
            name=name,
            source=skeleton.source,
            torso=rpy[:, :2],
            skeleton=positions,
            meta=meta,
        )
    except MotionError as e:  # e.g. NaN angles from a degenerate skeleton: the capture's fault, named as such
        raise CaptureError(
            f"{skeleton.source}: the mapped motion is invalid ({e}); is the skeleton degenerate?"
        ) from None


def map_skeleton(skeleton: Skeleton, options: MappingOptions = MappingOptions()) -> Motion:
    """Map a skeleton to a 50 Hz Nao motion (clamped; see the module docstring for what it holds)."""
    if not isinstance(skeleton, Skeleton):
        raise WorkbenchError(
            f"map_skeleton needs a mapping.skeleton.Skeleton, got {type(skeleton).__name__}; use map_positions for arrays"
        )
    return _map(skeleton, options, {"start": None, "end": None})


def map_positions(
    positions: np.ndarray,
    fps: float = CONTROL_FPS,
    options: MappingOptions = MappingOptions(),
    *,
    source: str = "<array>",
) -> Motion:
    """Map a plain (T, 15, 3) array (m, z up, :data:`sim.motion.SKELETON_JOINTS` order) at ``fps`` Hz."""
    return map_skeleton(Skeleton(positions=positions, fps=fps, source=source), options)


def map_capture(
    path: str | os.PathLike[str],
    *,
    start: float | None = None,
    end: float | None = None,
    options: MappingOptions = MappingOptions(),
    units: Units = None,
    smooth_hz: float | None = None,
    joint_map: Mapping[str, JointSource] | None = None,
) -> Motion:
    """Read a capture file (:func:`mapping.capture.load_capture`, 50 Hz) and map it.

    Args:
        path: BVH, CAD-60 text, CSV or NPZ capture.
        start, end: time window, s in the file's clock (None: from the start / to the end).
        options: :class:`MappingOptions`.
        units: length unit of the file (None: detected or the format's default).
        smooth_hz: low-pass cut-off before mapping, Hz (None: none).
        joint_map: OpenNI joint -> BVH bone (or pair), for BVH captures (:func:`mapping.bvh.read_bvh`).
    """
    skeleton, calibration = load_segment(
        path,
        start=start,
        end=end,
        units=units,
        smooth_hz=smooth_hz,
        joint_map=joint_map,
        calibrate_torso=options.calibrate_torso,
    )
    return _map(skeleton, options, {"start": start, "end": end}, calibration)


def load_segment(
    path: str | os.PathLike[str],
    *,
    start: float | None = None,
    end: float | None = None,
    units: Units = None,
    smooth_hz: float | None = None,
    joint_map: Mapping[str, JointSource] | None = None,
    calibrate_torso: bool = True,
) -> tuple[Skeleton, TorsoCalibration | None | str]:
    """A capture's segment as a 50 Hz skeleton and the torso calibration to map it with (any robot's mapping).

    The neutral stance of the calibration is searched in the whole recording, not only the segment;
    ``"self"`` (find it in the segment) without a segment, None without ``calibrate_torso``. Arguments as
    for :func:`map_capture`.
    """
    skeleton = load_capture(
        path, units=units, start=start, end=end, smooth_hz=smooth_hz, fps=CONTROL_FPS, joint_map=joint_map
    )
    calibration: TorsoCalibration | None | str = "self" if calibrate_torso else None
    if calibrate_torso and (start is not None or end is not None):
        whole = load_capture(path, units=units, smooth_hz=smooth_hz, fps=CONTROL_FPS, joint_map=joint_map)
        calibration = torso_calibration(
            whole.positions, whole.fps, start_time=float(whole.times[0]), origin=whole.source
        )
    return skeleton, calibration
