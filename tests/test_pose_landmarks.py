"""MediaPipe landmarks -> OpenNI joints, without MediaPipe: axes, derived joints, dropouts, swaps, switches, cache.

The landmarks here are built from a real skeleton (CMU 10_05, a kick) put into MediaPipe's camera
axes, so the geometry is a human's; the video tests (test_capture_video.py) run the model itself.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from nao_workbench.mapping import pose_cache
from nao_workbench.mapping.bvh import read_bvh
from nao_workbench.mapping.errors import CaptureError
from nao_workbench.mapping.pose_landmarks import (
    DROPOUT_VISIBILITY,
    LANDMARKS,
    NUM_LANDMARKS,
    camera_to_z_up,
    facing_deg,
    fix_left_right_swaps,
    landmarks_to_openni,
    person_switches,
    stand_on_floor,
)
from nao_workbench.mapping.preprocess import knee_bend_score
from nao_workbench.mapping.skeleton import SKELETON_JOINTS

J = {name: k for k, name in enumerate(SKELETON_JOINTS)}
L = {name: k for k, name in enumerate(LANDMARKS)}

# where each landmark sits for a skeleton (joint name, or a small offset from one)
_FROM_JOINT = {
    "left_shoulder": "l_shoulder", "right_shoulder": "r_shoulder", "left_elbow": "l_elbow", "right_elbow": "r_elbow",
    "left_wrist": "l_hand", "right_wrist": "r_hand", "left_hip": "l_hip", "right_hip": "r_hip",
    "left_knee": "l_knee", "right_knee": "r_knee", "left_ankle": "l_foot", "right_ankle": "r_foot",
}  # fmt: skip


def z_up_to_camera(p: np.ndarray) -> np.ndarray:
    """Inverse of camera_to_z_up: (X, Y, Z) -> (x, y, z) = (Y, -Z, -X)."""
    return np.stack([p[..., 1], -p[..., 2], -p[..., 0]], axis=-1)


def landmarks_of(positions: np.ndarray, visibility: float = 0.9) -> tuple[np.ndarray, np.ndarray]:
    """(T, 33, 4) world and image landmarks of (T, 15, 3) z-up positions (ears beside the head)."""
    t = positions.shape[0]
    pts = np.zeros((t, NUM_LANDMARKS, 3))
    for lm, joint in _FROM_JOINT.items():
        pts[:, L[lm]] = positions[:, J[joint]]
    across = positions[:, J["l_shoulder"]] - positions[:, J["r_shoulder"]]
    across /= np.linalg.norm(across, axis=1, keepdims=True)
    for k, name in enumerate(LANDMARKS):
        if name not in _FROM_JOINT:  # face, hands, feet details: near the head / the hands
            pts[:, k] = positions[:, J["head"]]
    pts[:, L["left_ear"]] = positions[:, J["head"]] + 0.08 * across
    pts[:, L["right_ear"]] = positions[:, J["head"]] - 0.08 * across
    hips = 0.5 * (pts[:, L["left_hip"]] + pts[:, L["right_hip"]])
    world = np.concatenate([z_up_to_camera(pts - hips[:, None]), np.full((t, NUM_LANDMARKS, 1), visibility)], axis=2)
    image = np.array(world)
    image[..., 0] = 0.5 + 0.2 * world[..., 0]  # a camera 2.5 m away, roughly
    image[..., 1] = 0.5 + 0.2 * world[..., 1]
    return world, image


@pytest.fixture(scope="module")
def kick(mocap_dir) -> np.ndarray:
    return read_bvh(mocap_dir / "cmu" / "10_05.bvh").positions[::4]


def test_camera_axes_turn_to_z_up_as_a_rotation():
    m = camera_to_z_up(np.eye(3))  # rows: images of the camera's x, y, z axes
    assert np.allclose(m, [[0, 1, 0], [0, 0, -1], [-1, 0, 0]])
    assert np.isclose(np.linalg.det(m), 1.0)  # proper: a true body stays a true body


def test_joints_from_landmarks_keep_the_body(kick):
    world, image = landmarks_of(kick)
    positions, confidence = landmarks_to_openni(world, image)
    hips = 0.5 * (kick[:, J["l_hip"]] + kick[:, J["r_hip"]])
    expected = kick - hips[:, None]
    for name in ("l_hand", "r_knee", "l_foot", "r_shoulder"):
        assert np.allclose(positions[:, J[name]], expected[:, J[name]], atol=1e-9), name
    neck = 0.5 * (expected[:, J["l_shoulder"]] + expected[:, J["r_shoulder"]])
    assert np.allclose(positions[:, J["neck"]], neck)
    assert np.allclose(positions[:, J["torso"]], 0.5 * neck, atol=1e-9)  # midway between neck and hip centre
    assert np.allclose(positions[:, J["head"]], expected[:, J["head"]], atol=1e-9)
    assert np.allclose(confidence, 0.9)
    assert knee_bend_score(positions) > 0.5  # a true body, not its mirror image


def test_dropouts_no_person_low_visibility_outside_the_picture(kick):
    world, image = landmarks_of(kick[:6])
    world[2] = np.nan  # no person
    image[2] = np.nan
    world[3, L["left_wrist"], 3] = DROPOUT_VISIBILITY / 2  # not seen
    world[4, L["right_knee"], 3] = 0.2  # hidden, inferred: kept with its confidence
    image[5, L["left_ankle"], 1] = 1.3  # below the picture
    positions, confidence = landmarks_to_openni(world, image)
    assert np.all(confidence[2] == 0) and np.all(np.isnan(positions[2]))
    assert confidence[3, J["l_hand"]] == 0 and np.isnan(positions[3, J["l_hand"]]).all()
    assert confidence[4, J["r_knee"]] == pytest.approx(0.2) and np.isfinite(positions[4, J["r_knee"]]).all()
    assert confidence[5, J["l_foot"]] == 0
    assert (confidence > 0).sum() == 6 * 15 - 15 - 2


def test_each_frame_stands_on_its_lower_ankle(kick):
    world, image = landmarks_of(kick)
    positions, _ = landmarks_to_openni(world, image)
    positions[7, J["l_foot"]] = np.nan
    positions[7, J["r_foot"]] = np.nan
    grounded, report = stand_on_floor(positions)
    lower = np.min(np.delete(grounded, 7, axis=0)[:, [J["l_foot"], J["r_foot"]], 2], axis=1)
    assert np.allclose(lower, 0.0)
    assert np.isfinite(grounded[7]).sum() == 13 * 3  # shifted like its neighbour
    assert report["shift_m"][0] <= report["shift_m"][1]


def test_short_left_right_swaps_are_undone(kick):
    world, image = landmarks_of(kick[:60])
    assert np.all(np.abs(facing_deg(world) - facing_deg(world)[0]) < 60)  # the kick faces one way
    swapped = np.array(world)
    mirror = [L[n.replace("left_", "right_")] if "left_" in n else L[n.replace("right_", "left_")] if "right_" in n else k
              for k, n in enumerate(LANDMARKS)]  # fmt: skip
    swapped[20:24] = world[20:24][:, mirror]
    swapped_image = np.array(image)
    swapped_image[20:24] = image[20:24][:, mirror]
    fixed, fixed_image, runs = fix_left_right_swaps(swapped, swapped_image, 30.0)
    assert runs == [[20, 23]]
    assert np.allclose(fixed, world) and np.allclose(fixed_image, image)
    untouched, _, none = fix_left_right_swaps(world, image, 30.0)
    assert none == [] and np.allclose(untouched, world)


def test_a_jump_across_the_image_is_another_person(kick):
    _, image = landmarks_of(kick[:30])
    assert person_switches(image, 16 / 9) == []
    image[15:, :, 0] += 0.4  # the hips jump 0.4 widths in one frame: someone else
    assert person_switches(image, 16 / 9) == [15]


def test_cache_entries_are_keyed_atomic_and_survive_damage(tmp_path):
    a, b = tmp_path / "a.bin", tmp_path / "b.bin"
    a.write_bytes(b"video bytes")
    b.write_bytes(b"other bytes")
    key = pose_cache.cache_key(pose_cache.content_hash([a]), {"x": 1})
    assert key != pose_cache.cache_key(pose_cache.content_hash([b]), {"x": 1})
    assert key != pose_cache.cache_key(pose_cache.content_hash([a]), {"x": 2})
    folder = tmp_path / "cache"
    assert pose_cache.load_entry(folder, key) is None
    pose_cache.store_entry(folder, key, {"world": np.arange(6.0)})
    assert np.array_equal(pose_cache.load_entry(folder, key)["world"], np.arange(6.0))
    assert [p.name for p in folder.iterdir()] == [f"{key}.npz"]  # no temporary file left behind
    (folder / f"{key}.npz").write_bytes(b"PK\x03\x04 damaged")
    assert pose_cache.load_entry(folder, key) is None  # recomputed, not a crash


def test_cache_folder_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(pose_cache.CACHE_ENV, str(tmp_path / "c"))
    assert pose_cache.pose_cache_dir() == tmp_path / "c" / "pose"
    monkeypatch.delenv(pose_cache.CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "x"))
    assert pose_cache.pose_cache_dir() == tmp_path / "x" / "nao-workbench" / "pose"


def test_a_video_without_the_extra_names_the_extra(tmp_path, monkeypatch):
    from nao_workbench.mapping.capture import load_capture

    video = tmp_path / "clip.mp4"
    video.write_bytes(b"\x00\x00\x00\x18ftypmp42" + bytes(100))
    for name in [n for n in sys.modules if n.startswith("mediapipe.")]:  # an earlier test may have imported it
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "mediapipe", None)  # import mediapipe raises ImportError
    with pytest.raises(CaptureError, match=r"clip\.mp4: reading videos needs the 'video' extra") as e:
        load_capture(video)
    assert "nao-motion-workbench[video]" in str(e.value)
