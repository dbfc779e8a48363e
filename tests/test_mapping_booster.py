"""The mapping to the Booster T1 and K1 (``mapping/booster.py``) on real captures, checked by MuJoCo forward kinematics.

The mapped pose is put back on the robot by MuJoCo (:func:`mapping.booster_kinematics.booster_skeleton`): the arms
with the torso where the upper-body frame puts it, the legs with the waist body where the lower-body frame puts it
(the frames the mapping measures them in), and each segment's direction is compared with the capture's.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from nao_workbench.mapping.booster import BoosterMappingCfg, BoosterMotion, map_to_booster
from nao_workbench.mapping.booster_kinematics import (
    LEG_ACTUATORS,
    booster_geometry,
    booster_leg_table,
    booster_rest_frames,
    booster_skeleton,
    hip_key,
)
from nao_workbench.mapping.capture import load_capture
from nao_workbench.mapping.errors import CaptureError
from nao_workbench.mapping.frames import joint_positions, torso_rotation_for_rest, unit
from nao_workbench.mapping.retarget import MappingOptions, map_skeleton
from nao_workbench.mapping.skeleton import Skeleton
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.motion import SKELETON_JOINTS
from nao_workbench.sim.pd_replay import BOOSTER_NAMES

LEG_LIFT = ("cmu/CMU_13_29.bvh", 22.9, 24.75)  # examples/paper-tables.toml's "leg"
BALANCE = ("cmu/05_14.bvh", 4.0, 5.3)  # its "balance" (the arabesque)
SEGMENTS = ("shoulder", "elbow", "hand"), ("hip", "knee", "foot")


def _capture(mocap_dir, segment) -> Skeleton:
    path, start, end = segment
    return load_capture(mocap_dir / path, start=start, end=end, fps=50)


def _quat(rotation: np.ndarray) -> np.ndarray:
    return Rotation.from_matrix(rotation).as_quat()[:, [3, 0, 1, 2]]


def direction_errors(skeleton: Skeleton, motion: BoosterMotion) -> dict[str, np.ndarray]:
    """Per segment (``l_shoulder-elbow``, ...) the (T,) angle between the robot's and the capture's direction, deg."""
    p, robot = skeleton.positions, motion.robot
    rest = booster_rest_frames(robot)
    arm_torso = torso_rotation_for_rest(p, "upper", rest)
    pelvis = torso_rotation_for_rest(p, "lower", rest)
    geo = booster_geometry(robot)
    if geo.has("te1"):  # the root that puts the waist body (the legs' parent) where the lower-body frame says
        pelvis = pelvis @ Rotation.from_rotvec(-motion.joint("te1")[:, None] * geo.hinges["te1"].axis).as_matrix()
    arms = booster_skeleton(robot, motion.angles, root_quat=_quat(arm_torso))
    legs = booster_skeleton(robot, motion.angles, root_quat=_quat(pelvis))
    out = {}
    for side in ("l", "r"):
        for fk, chain in ((arms, SEGMENTS[0]), (legs, SEGMENTS[1])):
            for a, b in zip(chain, chain[1:]):
                got = joint_positions(fk, f"{side}_{b}") - joint_positions(fk, f"{side}_{a}")
                want = joint_positions(p, f"{side}_{b}") - joint_positions(p, f"{side}_{a}")
                cos = np.sum(unit(got) * unit(want), axis=-1)
                out[f"{side}_{a}-{b}"] = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    return out


def _summary(errors: dict[str, np.ndarray]) -> str:
    return ", ".join(f"{k} {np.median(e):.2f}/{e.max():.2f}" for k, e in errors.items())


# Measured 2026-12-20 (median / max over the frames, deg), leg lift CMU 13_29 22.9-24.75 s:
#   T1: arms 0.00 / 1.67 (the left elbow bend clipped by 1.7 deg), legs <= 0.31 / 1.40
#   K1: arms 0.00 / 1.67, legs <= 0.54 / 3.17 (the right knee clipped by 3.2 deg: the human's hyperextends)
# The legs' residue is the robots' own: the hip roll turns about a point 2 cm below the hip pitch axis
# (T1; K1 2.6 cm), so the knee axis is not exactly square to the hip-knee line and no hip pose fits
# the human's thigh and leg plane both exactly (``leg_misfit``).
ARM_MAX_DEG = 2.0
LEG_MEDIAN_DEG = 1.0
LEG_MAX_DEG = 3.5


@pytest.mark.parametrize("robot", BOOSTER_NAMES)
def test_leg_lift_mapped_pose_points_limbs_as_the_capture_does(mocap_dir, robot):
    sk = _capture(mocap_dir, LEG_LIFT)
    motion = map_to_booster(sk, robot)
    geo = booster_geometry(robot)
    assert motion.angles.shape == (sk.num_frames, geo.num_actuated) == (93, 23 if robot == "booster-t1" else 22)
    assert motion.fps == 50 and motion.joints == geo.joints and motion.torso.shape == (93, 2)
    errors = direction_errors(sk, motion)
    arms = {k: e for k, e in errors.items() if "hip" not in k and "knee" not in k}
    legs = {k: e for k, e in errors.items() if k not in arms}
    msg = f"{robot}: median/max deg {_summary(errors)}; clipped {motion.clip}"
    assert max(e.max() for e in arms.values()) <= ARM_MAX_DEG, msg
    assert max(np.median(e) for e in legs.values()) <= LEG_MEDIAN_DEG, msg
    assert max(e.max() for e in legs.values()) <= LEG_MAX_DEG, msg
    # the lifted (right) knee bends as the human's does: the leg lift peaks above 60 deg
    assert np.degrees(motion.joint("rle4").max()) > 60, msg


@pytest.mark.parametrize("robot", BOOSTER_NAMES)
def test_balance_stays_within_the_ranges_and_reports_what_was_clipped(mocap_dir, robot):
    sk = _capture(mocap_dir, BALANCE)
    motion = map_to_booster(sk, robot)
    geo = booster_geometry(robot)
    assert np.all(motion.angles >= geo.lower - 1e-12) and np.all(motion.angles <= geo.upper + 1e-12)
    assert set(motion.clip) <= set(geo.joints)
    # the stretched-back leg cannot keep its sole parallel to the ground: the ankle pitch runs out of range
    left_ankle = motion.clip[geo.hinges["lle5"].joint]
    assert left_ankle["max_excursion_deg"] > 30 and 0 < left_ankle["share"] <= 1, motion.clip
    clipped = motion.angles[:, geo.hinges["lle5"].index]
    assert np.isclose(clipped.min(), geo.hinges["lle5"].lower), "clipped to the range's end"
    errors = direction_errors(sk, motion)  # measured: legs <= 1.5 / 4.0 deg, arms 0 except the clipped elbow
    legs = [e for k, e in errors.items() if "hip" in k or "knee" in k]
    assert max(np.median(e) for e in legs) <= 1.5 and max(e.max() for e in legs) <= 5.0, _summary(errors)


def test_t1_waist_takes_the_chests_twist_against_the_pelvis(mocap_dir):
    sk = _capture(mocap_dir, LEG_LIFT)
    p = np.array(sk.positions)
    twist = math.radians(20.0)  # turn the upper body left about the vertical through the torso point
    upper = [
        SKELETON_JOINTS.index(j)
        for j in ("head", "neck", "l_shoulder", "l_elbow", "l_hand", "r_shoulder", "r_elbow", "r_hand")
    ]
    centre = joint_positions(p, "torso")[:, None]
    rot = Rotation.from_rotvec([0.0, 0.0, twist]).as_matrix()
    p[:, upper] = centre + (p[:, upper] - centre) @ rot.T
    turned = sk.replaced(positions=p)
    cfg = BoosterMappingCfg(calibrate_torso=False)
    before, after = (map_to_booster(s, "booster-t1", cfg).joint("te1") for s in (sk, turned))
    change = np.degrees(after - before)
    # Rz(waist) turns the waist body (the legs) against the torso: a chest turned left is a waist turned right
    assert np.allclose(change, -20.0, atol=1.5), f"waist change {change.min():.2f}..{change.max():.2f} deg"
    assert "te1" not in map_to_booster(sk, "booster-k1", cfg).actuators


def test_torso_target_is_the_nao_s(mocap_dir):
    """The same frames and the same calibration as for the Nao give the same torso target (robot independent)."""
    sk = _capture(mocap_dir, LEG_LIFT)
    nao = map_skeleton(sk, MappingOptions())
    for robot in BOOSTER_NAMES:
        motion = map_to_booster(sk, robot)
        assert motion.meta["torso_calibration"]["found"]
        assert np.allclose(motion.torso, nao.torso, atol=1e-12)


def test_leg_table_keys_are_mujocos_forward_kinematics():
    for robot in BOOSTER_NAMES:
        geo = booster_geometry(robot)
        for side in ("l", "r"):
            table = booster_leg_table(robot, side)
            assert len(table.hip) > 50_000 and table.build_s < 30
            pick = np.random.default_rng(1).integers(0, len(table.hip), 500)
            assert np.allclose(hip_key(geo, side, table.hip[pick]), table.key[pick], atol=1e-12)
            h = [geo.hinges[side + a] for a in LEG_ACTUATORS[:3]]
            assert np.allclose(table.hip.min(0), [x.lower for x in h]) and np.allclose(
                table.hip.max(0), [x.upper for x in h]
            )


def test_bad_input_is_a_clear_error(mocap_dir):
    sk = _capture(mocap_dir, LEG_LIFT)
    with pytest.raises(CaptureError, match=r"shape \(frames, 15, 3\)"):
        Skeleton(positions=np.delete(np.array(sk.positions), SKELETON_JOINTS.index("l_knee"), axis=1), fps=50)
    holes = np.array(sk.positions)
    holes[10:20, SKELETON_JOINTS.index("r_knee")] = np.nan
    conf = np.ones(holes.shape[:2])
    conf[10:20, SKELETON_JOINTS.index("r_knee")] = 0.0
    with pytest.raises(CaptureError, match=r"NaN.*r_knee.*frame 10"):
        map_to_booster(Skeleton(positions=holes, fps=50, confidence=conf, source="holes.csv"), "booster-t1")
    flat = np.array(sk.positions)
    flat[:, SKELETON_JOINTS.index("l_shoulder")] = flat[:, SKELETON_JOINTS.index("r_shoulder")]
    with pytest.raises(CaptureError, match="upper-body frame is undefined"):
        map_to_booster(Skeleton(positions=flat, fps=50, source="flat.csv"), "booster-k1")
    with pytest.raises(WorkbenchError, match="valid choices: booster-t1, booster-k1"):
        map_to_booster(sk, "booster-t2")
    with pytest.raises(WorkbenchError, match=r"torso_frame 'chest' is invalid; valid: upper, lower"):
        BoosterMappingCfg(torso_frame="chest")
    with pytest.raises(WorkbenchError, match="needs a mapping.skeleton.Skeleton"):
        map_to_booster(np.zeros((10, 15, 3)), "booster-t1")  # type: ignore[arg-type]
