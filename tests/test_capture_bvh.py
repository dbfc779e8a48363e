"""BVH reader on the real captures in ``../shared/mocap`` and on broken copies of them (in tmp_path)."""

from __future__ import annotations

import time
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from nao_workbench.mapping import capture as capture_module
from nao_workbench.mapping.bvh import FAMILIES, forward_kinematics, parse_bvh, read_bvh
from nao_workbench.mapping.capture import load_capture
from nao_workbench.mapping.errors import CaptureError
from nao_workbench.mapping.preprocess import knee_bend_score, preprocess
from nao_workbench.mapping.skeleton import SKELETON_JOINTS, UNITS, Skeleton

J = {name: k for k, name in enumerate(SKELETON_JOINTS)}

REAL_FILES = {
    "cmu/10_05.bvh": ("cmu", "cmu"),
    "cmu/05_14.bvh": ("cmu", "cmu"),
    "cmu/CMU_13_29.bvh": ("cmu", "cmu"),
    "cmu/143_35.bvh": ("cmu", "cmu"),
    "bandai-namco/dataset-1_kick_normal_001.bvh": ("bandai-namco", "cm"),
    "kinect-openni/2017-10-19-11-14-48.bvh": ("kinect-nite", "cm"),
}
"""File -> (family, units) the reader must find."""

KINECT = "kinect-openni/2017-10-19-11-14-48.bvh"


@cache
def _read(path: str) -> Skeleton:
    return read_bvh(path)


@pytest.fixture(scope="module")
def real(mocap_dir: Path):
    """Read a real capture once per module (at its own frame rate)."""
    return lambda name: _read(str(mocap_dir / name))


def window(skel: Skeleton, start: float, end: float) -> np.ndarray:
    """Boolean mask of the frames with start <= time <= end (s, file clock)."""
    return (skel.times >= start) & (skel.times <= end)


def highest(skel: Skeleton, joint: str, start: float, end: float) -> float:
    """Highest z (m) of a joint within a time window."""
    return float(skel.joint(joint)[window(skel, start, end), 2].max())


# --------------------------------------------------------------------------- every real file
@pytest.mark.parametrize("name", sorted(REAL_FILES))
def test_real_file_reads_with_family_units_and_no_nan(real, name):
    family, units = REAL_FILES[name]
    skel = real(name)
    assert skel.meta["family"] == family
    assert skel.meta["units"] == units
    assert skel.meta["metres_per_unit"] == pytest.approx(UNITS[units])
    assert np.all(np.isfinite(skel.positions))
    assert skel.positions.shape == (skel.num_frames, 15, 3)
    resampled = preprocess(skel)  # what load_capture does after reading
    assert resampled.fps == 50.0
    assert np.all(np.isfinite(resampled.positions))
    assert resampled.duration == pytest.approx(skel.duration, abs=0.02)


def test_cmu_unit_is_5_644_cm():
    assert UNITS["cmu"] == pytest.approx(0.056444, abs=1e-6)


@pytest.mark.parametrize("name", sorted(REAL_FILES))
def test_head_height_and_feet_on_the_floor_when_standing(real, name):
    """Standing frames (both ankles within 5 cm of z = 0): the head centre is 1.15-1.85 m up.

    z = 0 is the lowest ankle level, so this is head centre above the ankles: about 0.9 of
    the stature (Drillis-Contini: head centre 0.935 H, ankle 0.039 H), i.e. a stature of
    1.3-2.0 m. (CMU subject 143 is small: the top of its head is 1.34 m above the file's floor.)
    """
    skel = real(name)
    feet_z = skel.positions[:, [J["l_foot"], J["r_foot"]], 2]
    standing = feet_z.max(axis=1) < 0.05
    assert standing.sum() >= 20, "too few frames with both feet on the floor"
    head = np.percentile(skel.joint("head")[standing, 2], 90)
    assert 1.15 <= head <= 1.85
    assert head / 0.9 >= 1.3
    # the floor: the lowest ankle level is z = 0 and the ankles sit there while standing
    assert np.percentile(feet_z.min(axis=1), 1) == pytest.approx(0.0, abs=1e-9)
    assert np.median(feet_z[standing]) < 0.04
    assert skel.positions[..., 2].min() > -0.1


@pytest.mark.parametrize("name", sorted(REAL_FILES))
def test_geometry_is_a_true_body_not_a_mirror_image(real, name):
    """The knees bend forward of the facing direction that the left/right labels imply."""
    assert knee_bend_score(real(name).positions) > 0.5


# ----------------------------------------------------------------------------- CMU specifics
@pytest.mark.parametrize("name", ["cmu/10_05.bvh", "cmu/05_14.bvh", "cmu/CMU_13_29.bvh", "cmu/143_35.bvh"])
def test_cmu_tpose_frame_0_is_dropped(real, mocap_dir, name):
    skel = real(name)
    declared = int(
        next(line for line in (mocap_dir / name).read_text().splitlines() if line.startswith("Frames:")).split()[1]
    )
    assert skel.meta["dropped_frames"] == [0]
    assert skel.num_frames == declared - 1
    assert skel.fps == 120.0
    assert skel.start_time == pytest.approx(1 / 120)


def test_cmu_10_05_the_right_foot_kicks(real):
    skel = real("cmu/10_05.bvh")
    assert highest(skel, "r_foot", 2.3, 2.6) > 0.3
    assert highest(skel, "l_foot", 2.3, 2.6) < 0.1  # the left leg is the stance leg


def test_cmu_05_14_left_leg_lifted_behind_right_leg_retire(real):
    skel = real("cmu/05_14.bvh")
    assert 0.9 < highest(skel, "l_foot", 4.1, 4.7) < 1.4
    assert highest(skel, "r_foot", 4.1, 4.7) < 0.15
    assert highest(skel, "r_foot", 2.6, 3.0) > 0.4  # retiré: right foot up at the left knee
    assert highest(skel, "l_foot", 2.6, 3.0) < 0.15


def test_cmu_13_29_alternating_knee_raises(real):
    skel = real("cmu/CMU_13_29.bvh")
    for start, end in [(23.8, 24.4), (26.4, 27.1), (29.05, 30.0)]:
        assert highest(skel, "r_foot", start, end) > 0.4 and highest(skel, "l_foot", start, end) < 0.05
    for start, end in [(25.0, 25.8), (27.7, 28.5), (30.7, 31.4)]:
        assert highest(skel, "l_foot", start, end) > 0.4 and highest(skel, "r_foot", start, end) < 0.05


def test_cmu_start_and_end_are_in_the_file_clock(mocap_dir):
    skel = load_capture(mocap_dir / "cmu/05_14.bvh", start=4.1, end=4.7)
    assert skel.fps == 50.0
    assert skel.times[0] == pytest.approx(4.1, abs=1 / 120)
    assert skel.times[-1] == pytest.approx(4.7, abs=0.02)
    assert skel.joint("l_foot")[:, 2].max() > 0.9


# -------------------------------------------------------------------------- Bandai specifics
def test_bandai_position_channels_replace_the_offset(real, mocap_dir):
    """Bones have their OFFSET length: adding the position channels would double them."""
    skel = real("bandai-namco/dataset-1_kick_normal_001.bvh")
    thigh = np.linalg.norm(skel.joint("r_knee") - skel.joint("r_hip"), axis=1)
    assert np.ptp(thigh) < 1e-6
    clip = parse_bvh((mocap_dir / "bandai-namco/dataset-1_kick_normal_001.bvh").read_text(), origin="bandai")
    knee_offset = np.linalg.norm(clip.joints[clip.index("LowerLeg_R")].offset) * 0.01
    assert thigh[0] == pytest.approx(knee_offset, rel=1e-4)
    assert 0.3 < thigh[0] < 0.5
    torso = skel.joint("torso")[:, 2]
    assert 0.8 < np.median(torso) < 1.1  # Spine above the hips, which carry the 87 cm pelvis height


def test_bandai_three_right_kicks_with_the_trunk_tilting_left(real):
    skel = real("bandai-namco/dataset-1_kick_normal_001.bvh")
    p = skel.positions
    up = p[:, J["neck"]] - p[:, J["torso"]]
    across = p[:, J["l_shoulder"]] - p[:, J["r_shoulder"]]
    forward = np.cross(across, up)
    forward[:, 2] = 0
    left = np.cross([0.0, 0.0, 1.0], forward / np.linalg.norm(forward, axis=1, keepdims=True))
    tilt_left = np.degrees(np.arctan2(np.sum(up * left, axis=1), up[:, 2]))
    for peak in (2.0, 6.4, 10.8):
        assert highest(skel, "r_foot", peak - 0.3, peak + 0.3) > 0.7
        assert highest(skel, "l_foot", peak - 0.3, peak + 0.3) < 0.1
        assert tilt_left[window(skel, peak - 0.4, peak + 0.4)].max() > 12.0


# -------------------------------------------------------------------------- Kinect specifics
def test_kinect_file_is_unmirrored_and_faces_the_sensor(real):
    """NiTE recorded a mirror image; after un-mirroring the subject faces the sensor at the origin."""
    skel = real(KINECT)
    assert skel.meta["mirroring"]["mirrored"] is True
    p = skel.positions
    forward = np.cross(p[:, J["l_hip"]] - p[:, J["r_hip"]], p[:, J["neck"]] - p[:, J["torso"]])
    to_sensor = -p[:, J["torso"]]
    forward[:, 2] = to_sensor[:, 2] = 0
    cos = np.sum(forward * to_sensor, axis=1) / np.linalg.norm(forward, axis=1) / np.linalg.norm(to_sensor, axis=1)
    before_turn = window(skel, 0.0, 9.0)
    after_turn = window(skel, 24.0, 38.0)
    assert np.median(cos[before_turn]) > 0.9 and np.median(cos[after_turn]) > 0.9
    assert np.median(cos[window(skel, 10.0, 19.0)]) < 0.8  # the 360° turn


def test_kinect_floor_is_placed_and_horizontal_position_kept(real, mocap_dir):
    skel = real(KINECT)
    floor = skel.meta["floor"]
    assert -115 < floor["file_y_of_z0"] < -95  # the ankles are about 105 cm below the sensor
    # horizontal position as captured: the root is 1.55 m in front of the sensor (file z = -155 cm)
    first = (mocap_dir / KINECT).read_text().split("Frame Time:")[1].splitlines()[1].split()
    root_x_cm, root_z_cm = float(first[0]), float(first[2])
    assert skel.joint("torso")[0, 0] == pytest.approx(root_z_cm / 100, abs=1e-6)
    assert abs(skel.joint("torso")[0, 1]) == pytest.approx(abs(root_x_cm) / 100, abs=1e-6)


def _scaled_kinect(mocap_dir: Path, tmp_path: Path, factor: float) -> Path:
    """The Kinect file with its OFFSETs and root positions multiplied by ``factor``."""
    text = (mocap_dir / KINECT).read_text()
    head, motion = text.split("MOTION\n")
    head = "\n".join(
        line.split("OFFSET")[0] + "OFFSET " + " ".join(f"{float(v) * factor:.8g}" for v in line.split()[1:])
        if line.strip().startswith("OFFSET")
        else line
        for line in head.split("\n")
    )
    lines = motion.split("\n")
    for k in range(2, len(lines)):
        values = lines[k].split()
        if values:
            lines[k] = " ".join([f"{float(v) * factor:.8g}" for v in values[:3]] + values[3:])
    path = tmp_path / f"kinect_x{factor:g}.bvh"
    path.write_text(head + "MOTION\n" + "\n".join(lines))
    return path


def test_kinect_file_in_metres_is_detected(mocap_dir, tmp_path):
    """The same tool writes some recordings in metres (OFFSETs 0.4363 instead of 43.63)."""
    in_m = read_bvh(_scaled_kinect(mocap_dir, tmp_path, 0.01))
    assert in_m.meta["units"] == "m"
    np.testing.assert_allclose(in_m.positions, _read(str(mocap_dir / KINECT)).positions, atol=1e-6)


def test_units_that_fit_no_human_size_ask_for_units(mocap_dir, tmp_path):
    path = _scaled_kinect(mocap_dir, tmp_path, 1e-5)
    with pytest.raises(CaptureError, match="cannot tell the length units.*pass units="):
        read_bvh(path)
    assert read_bvh(path, units=1000.0).meta["units"] == "custom"


def test_units_given_by_the_user(mocap_dir):
    given = read_bvh(mocap_dir / "cmu/10_05.bvh", units=0.0254 / 0.45)
    assert given.meta["units_detected"] is False
    np.testing.assert_allclose(given.positions, _read(str(mocap_dir / "cmu/10_05.bvh")).positions, atol=1e-9)
    in_inch = read_bvh(mocap_dir / "cmu/10_05.bvh", units="inch")
    assert np.median(in_inch.joint("head")[:, 2]) < 0.7
    with pytest.raises(CaptureError, match="valid: m, cm, mm, inch, cmu"):
        read_bvh(mocap_dir / "cmu/10_05.bvh", units="furlong")


def test_cmu_13_29_reads_fast(mocap_dir):
    """The 3.4 MB, 4593-frame clip reads (parse and forward kinematics) in under 6x the time numpy takes to turn its
    numbers into an array, measured here and now; a second read of it is the cached one, 5x faster again."""
    path = mocap_dir / "cmu/CMU_13_29.bvh"
    load_capture(mocap_dir / "cmu/10_05.bvh")  # imports and first calls out of the way

    def numbers_only() -> float:
        t = time.perf_counter()
        text = path.read_text()
        np.array(text[text.index("Frame Time") :].split("\n", 1)[1].split(), dtype=float)
        return time.perf_counter() - t

    ratios = []
    for _ in range(3):  # the best of three: a busy machine slows one try, not the comparison
        floor = min(numbers_only() for _ in range(2))
        capture_module._CACHE.clear()
        t = time.perf_counter()
        load_capture(path)
        first = time.perf_counter() - t
        t = time.perf_counter()
        load_capture(path)
        ratios.append((first / floor, first / (time.perf_counter() - t)))
    assert min(r for r, _ in ratios) < 6.0, ratios
    assert max(c for _, c in ratios) > 5.0, ratios


# ---------------------------------------------------------------------- parser on small files
def _small_bvh(motion_lines: list[str], *, newline: str = "\n", frames: int | None = None) -> str:
    """A two-joint BVH: a root with position channels and a child with Bandai-style 6 channels."""
    lines = [
        "HIERARCHY",
        "ROOT Base",
        "{",
        "\tOFFSET 0 0 0",
        "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation ",
        "  JOINT Arm",
        "  {",
        "    OFFSET 1 0 0",
        "    CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation",
        "\t\tEnd Site",
        "\t\t{",
        "\t\t\tOFFSET 0 2 0",
        "\t\t}",
        "  }",
        "}",
        "MOTION",
        f"Frames:\t{len(motion_lines) if frames is None else frames}",
        "Frame Time: .0333333",
    ]
    return newline.join(lines + motion_lines) + newline


def test_parser_forward_kinematics_by_hand():
    """Position channels replace the OFFSET; rotations are intrinsic in channel order."""
    text = _small_bvh(["10 20 30  90 0 0   3 0 0  0 0 0", "0 0 0  0 0 0   1 0 0  90 0 0 "], newline="\r\n")
    clip = parse_bvh(text, origin="small.bvh")
    assert clip.frame_time == pytest.approx(0.0333333)
    assert clip.names == ["Base", "Arm", "Arm End Site"]
    world = forward_kinematics(clip)
    # frame 0: root at (10,20,30) rotated 90° about z; the arm's translation is (3,0,0) (not 1+3)
    np.testing.assert_allclose(world[0, 0], [10, 20, 30])
    np.testing.assert_allclose(world[0, 1], [10, 23, 30], atol=1e-12)
    np.testing.assert_allclose(world[0, 2], [8, 23, 30], atol=1e-12)
    # frame 1: the arm turns 90° about its y axis: its End Site (0,2,0) lies on the y axis, unchanged
    np.testing.assert_allclose(world[1, 2], [1, 2, 0], atol=1e-12)


def test_parser_intrinsic_order_matches_scipy():
    from scipy.spatial.transform import Rotation

    text = _small_bvh(["0 0 0  30 40 50   1 0 0  10 20 30", "0 0 0 0 0 0 1 0 0 0 0 0"])
    world = forward_kinematics(parse_bvh(text, origin="small.bvh"))
    root = Rotation.from_euler("ZXY", [30, 40, 50], degrees=True)
    arm = Rotation.from_euler("YXZ", [10, 20, 30], degrees=True)
    np.testing.assert_allclose(world[0, 1], root.apply([1, 0, 0]), atol=1e-12)
    np.testing.assert_allclose(world[0, 2], root.apply([1, 0, 0]) + (root * arm).apply([0, 2, 0]), atol=1e-12)


def test_mixed_line_endings_and_spacing_parse_like_plain(mocap_dir):
    crlf = (mocap_dir / "cmu/05_14.bvh").read_bytes()
    assert b"\r\n" in crlf
    plain = parse_bvh(crlf.decode().replace("\r", "").replace("\t", "  "), origin="plain")
    mixed = parse_bvh(crlf.decode(), origin="mixed")
    assert mixed.names == plain.names
    np.testing.assert_array_equal(mixed.values, plain.values)


# ----------------------------------------------------------------------------- joint maps
def test_a_renamed_family_reads_by_bone_names_and_a_joint_map_replaces_it(mocap_dir, tmp_path):
    text = (mocap_dir / KINECT).read_text()
    renamed = text
    names = [
        "ShoulderCenter",
        "Head",
        "ShoulderLeft",
        "ElbowLeft",
        "WristLeft",
        "ShoulderRight",
        "ElbowRight",
        "WristRight",
        "HipLeft",
        "KneeLeft",
        "AnkleLeft",
        "HipRight",
        "KneeRight",
        "AnkleRight",
    ]
    for n in names:
        renamed = renamed.replace(f"JOINT {n}\n", f"JOINT rig:{n}\n")
    renamed = renamed.replace("ROOT Hip\n", "ROOT rig:Hip\n")
    path = tmp_path / "renamed.bvh"
    path.write_text(renamed)
    matched = read_bvh(path)  # the namespace "rig:" is no family's, but the bone names still say what they are
    assert matched.meta["family"] == "matched"
    limbs = [SKELETON_JOINTS.index(j) for j in SKELETON_JOINTS if j[:2] in ("l_", "r_")]
    np.testing.assert_allclose(
        matched.positions[:, limbs], _read(str(mocap_dir / KINECT)).positions[:, limbs], atol=1e-12
    )
    joint_map = {j: f"rig:{src}" for j, src in FAMILIES["kinect-nite"].items()}
    mapped = read_bvh(path, joint_map=joint_map)
    assert mapped.meta["family"] == "custom"
    np.testing.assert_allclose(mapped.positions, _read(str(mocap_dir / KINECT)).positions, atol=1e-12)


def test_user_joint_map_overrides_and_takes_midpoints(mocap_dir):
    path = mocap_dir / "cmu/10_05.bvh"
    base = _read(str(path))
    mapped = read_bvh(path, joint_map={"torso": ("Hips", "Spine1"), "head": "Head End Site"})
    assert mapped.meta["family"] == "cmu+joint_map"
    np.testing.assert_allclose(mapped.joint("l_knee"), base.joint("l_knee"))
    assert np.all(mapped.joint("head")[:, 2] > base.joint("head")[:, 2])  # the top of the head
    assert np.median(np.linalg.norm(mapped.joint("torso") - base.joint("torso"), axis=1)) < 0.05
    with pytest.raises(CaptureError, match="not an OpenNI joint; valid: head, neck"):
        read_bvh(path, joint_map={"pelvis": "Hips"})
    with pytest.raises(CaptureError, match="'Nose', not in this file"):
        read_bvh(path, joint_map={"head": "Nose"})


# ------------------------------------------------------------------------------ bad input
def _broken(mocap_dir: Path, tmp_path: Path, edit, name: str = KINECT) -> Path:
    """A copy of a real file, edited, in tmp_path."""
    path = tmp_path / f"broken_{Path(name).name}"
    path.write_text(edit((mocap_dir / name).read_text()))
    return path


def _error(path: Path, **kwargs) -> str:
    with pytest.raises(CaptureError) as err:
        load_capture(path, **kwargs)
    message = str(err.value)
    assert str(path) in message
    return message


def test_truncated_in_the_middle_of_a_motion_line(mocap_dir, tmp_path):
    path = _broken(mocap_dir, tmp_path, lambda t: t[: len(t) // 2])
    message = _error(path)
    assert "truncated" in message and f"{path}:" in message and "values, the hierarchy declares 48" in message


def test_truncated_at_a_line_end(mocap_dir, tmp_path):
    path = _broken(mocap_dir, tmp_path, lambda t: "\n".join(t.split("\n")[:500]))
    assert "'Frames: 1206' disagrees with the 401 motion lines" in _error(path)


def test_truncated_in_the_hierarchy(mocap_dir, tmp_path):
    path = _broken(mocap_dir, tmp_path, lambda t: t[:900])
    assert "no MOTION section" in _error(path)


def test_unbalanced_hierarchy_names_the_line(mocap_dir, tmp_path):
    path = _broken(
        mocap_dir, tmp_path, lambda t: t.replace("\t\t\tEnd Site\n", "\t\t\tEnd Site\n\t\t\tOFFSET 1 2\n", 1)
    )
    assert f"{path}:15: expected '{{', found 'OFFSET'" in _error(path)


def test_frame_count_disagrees(mocap_dir, tmp_path):
    path = _broken(mocap_dir, tmp_path, lambda t: t.replace("Frames: 1206", "Frames: 1300"))
    assert "'Frames: 1300' disagrees with the 1206 motion lines" in _error(path)
    path = _broken(mocap_dir, tmp_path, lambda t: t.replace("Frames: 1206", "Frames: 12x"))
    assert "frame count '12x' is not a whole number" in _error(path)


def test_non_numeric_motion_value_names_line_and_value(mocap_dir, tmp_path):
    def edit(text: str) -> str:
        lines = text.split("\n")
        values = lines[200].split()
        values[5] = "1.2.3"
        lines[200] = " ".join(values)
        return "\n".join(lines)

    path = _broken(mocap_dir, tmp_path, edit)
    assert f"{path}:201: value 6 ('1.2.3') is not a number" in _error(path)


def test_nan_in_motion_names_the_line(mocap_dir, tmp_path):
    def edit(text: str) -> str:
        lines = text.split("\n")
        lines[150] = "nan " + lines[150].split(" ", 1)[1]
        return "\n".join(lines)

    path = _broken(mocap_dir, tmp_path, edit)
    assert f"{path}:151: motion line has a NaN" in _error(path)


def test_unknown_channel_name(mocap_dir, tmp_path):
    path = _broken(mocap_dir, tmp_path, lambda t: t.replace("Zrotation Yrotation Xrotation", "Zrot Yrot Xrot", 1))
    message = _error(path)
    assert f"{path}:5:" in message and "unknown channel 'Zrot'" in message and "valid: Xposition" in message


def test_missing_joint_is_named(mocap_dir, tmp_path):
    path = _broken(mocap_dir, tmp_path, lambda t: t.replace("JOINT KneeLeft", "JOINT Segment7"))
    message = _error(path)
    assert "cannot find 1 of the 15 joints" in message and "l_knee (nearest: Segment7" in message
    fixed = read_bvh(path, joint_map={"l_knee": "Segment7"})
    assert fixed.meta["family"] == "kinect-nite+matched+joint_map"
    renamed = read_bvh(_broken(mocap_dir, tmp_path, lambda t: t.replace("JOINT KneeLeft", "JOINT KneeL")))
    assert renamed.meta["family"] == "kinect-nite+matched"  # "KneeL" reads as the left knee
    assert renamed.meta["joint_map"]["l_knee"] == ["KneeL"]


def test_zero_frames(mocap_dir, tmp_path):
    path = _broken(mocap_dir, tmp_path, lambda t: t.split("Frames:")[0] + "Frames: 0\nFrame Time: 0.033333\n")
    assert "0 frames of motion; a capture needs at least 2" in _error(path)


def test_one_frame(mocap_dir, tmp_path):
    path = _broken(mocap_dir, tmp_path, lambda t: "\n".join(t.replace("Frames: 1206", "Frames: 1").split("\n")[:100]))
    assert "1 frame of motion; a capture needs at least 2" in _error(path)


def test_cmu_file_with_only_its_tpose_frame(mocap_dir, tmp_path):
    name = "cmu/10_05.bvh"
    path = _broken(
        mocap_dir, tmp_path, lambda t: "\n".join(t.replace("Frames: 437", "Frames: 2").split("\n")[:189]), name
    )
    assert "1 frame of motion after dropping the CMU T-pose frame 0" in _error(path)


def test_bad_frame_time(mocap_dir, tmp_path):
    path = _broken(mocap_dir, tmp_path, lambda t: t.replace("Frame Time: 0.033333", "Frame Time: 0"))
    assert "frame time must be a positive number of seconds" in _error(path)


def test_not_a_bvh_and_missing_file(tmp_path):
    path = tmp_path / "notes.bvh"
    path.write_text("hello\n")
    assert "not a BVH file (expected 'HIERARCHY'" in _error(path)
    with pytest.raises(CaptureError, match="cannot read file"):
        load_capture(tmp_path / "absent.bvh")
