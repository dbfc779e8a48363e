"""MediaPipe Pose's 33 landmarks to the 15 OpenNI/NiTE joints of a :class:`mapping.skeleton.Skeleton`.

Pure array work (no MediaPipe import): :mod:`mapping.video` runs the model and calls these.

**Input.** Per frame, MediaPipe's *world* landmarks (metres, origin midway between the hips,
axes of the camera: x to the image's right, y down, z away from the camera; a right-handed
frame) with a visibility score in [0, 1] each, and the *image* landmarks (x, y normalised to
the image width and height, from the top-left corner). Left and right are the person's own.

**Joints** (:data:`OPENNI_FROM_LANDMARKS`; a joint made of several landmarks is their mean):

* head: the mean of the two ears: the centre of the skull, where NiTE puts HEAD (the nose is
  10 cm in front of it);
* neck: the mean of the two shoulders (NiTE's NECK is the shoulder centre);
* torso: the mean of both shoulders and both hips, i.e. midway between neck and pelvis centre
  (NiTE's TORSO is the centre of the trunk);
* shoulders, elbows, hips, knees: the landmark of that name;
* hands: the wrists (as the Kinect BVH files and the CMU mapping use the wrist for HAND);
* feet: the ankles (OpenNI's FOOT is the ankle in every reader of this project).

**Axes** (:func:`camera_to_z_up`): (x, y, z)_camera -> (-z, x, -y): up is -y, forward (towards
the camera) is -z, a proper rotation (determinant +1), so a true body stays a true body. A person
facing the camera faces +x with their left on +y, as a Kinect or CAD-60 subject facing the
sensor does (checked on the sports2d demo: facing the camera in frames 10-65, the left wrist
lies on the image's right and at +y; side-on with the left side hidden, visibility low, in
frames 105-150, the facing direction is +y, to the image's right, as the images show).

**Confidence** (:func:`landmarks_to_openni`): a joint's confidence is the least visibility of
its landmarks. MediaPipe still places landmarks that are hidden (behind the body: visibility
0.1-0.5); like a Kinect's "inferred" joints those positions are kept with their low confidence.
A joint is a dropout (NaN, confidence 0) where no person was found in the frame, where its
visibility is below :data:`DROPOUT_VISIBILITY`, or where a landmark lies outside the picture
by more than :data:`OUTSIDE_MARGIN` of its size (the model then guesses a limb it cannot see).

**Floor** (:func:`stand_on_floor`): world landmarks are hip-centred in every frame, so a video
gives no global translation: each frame is shifted up so that its lower ankle lies at z = 0,
the level the other readers give the floor. A flight phase (a jump's airborne frames) therefore
shows the feet on the floor, the body's shape kept.

**Left-right swaps** (:func:`fix_left_right_swaps`): for a few frames MediaPipe may label the
whole body the other way round (the sports2d demo: frames 68-71, while the arms come down in a
jumping jack): the facing direction then turns by 150-180 degrees from one frame to the next and
back, which no body does (:data:`SWAP_TURN_DEG` in one frame at 30 fps is 2700 deg/s). Each such
turn toggles the labelling; the labelling that holds for fewer frames gets its left and right
landmarks exchanged back.

**One person** (:func:`person_switches`): MediaPipe tracks one person; when they leave or are
hidden, it may pick up someone else. A switch shows as the hip centre jumping across the image
between two frames; :func:`person_switches` finds them.
"""

from __future__ import annotations

import numpy as np

from nao_workbench.mapping.skeleton import SKELETON_JOINTS

__all__ = [
    "LANDMARKS",
    "NUM_LANDMARKS",
    "OPENNI_FROM_LANDMARKS",
    "DROPOUT_VISIBILITY",
    "OUTSIDE_MARGIN",
    "SWITCH_TORSO_LENGTHS",
    "SWAP_TURN_DEG",
    "MAX_SWAP_S",
    "camera_to_z_up",
    "facing_deg",
    "fix_left_right_swaps",
    "landmarks_to_openni",
    "stand_on_floor",
    "person_switches",
]

LANDMARKS: tuple[str, ...] = (
    "nose",
    "left_eye_inner", "left_eye", "left_eye_outer",
    "right_eye_inner", "right_eye", "right_eye_outer",
    "left_ear", "right_ear",
    "mouth_left", "mouth_right",
    "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow",
    "left_wrist", "right_wrist",
    "left_pinky", "right_pinky",
    "left_index", "right_index",
    "left_thumb", "right_thumb",
    "left_hip", "right_hip",
    "left_knee", "right_knee",
    "left_ankle", "right_ankle",
    "left_heel", "right_heel",
    "left_foot_index", "right_foot_index",
)  # fmt: skip
"""MediaPipe Pose's 33 landmarks, in its order (``mediapipe.solutions.pose.PoseLandmark``)."""

NUM_LANDMARKS = len(LANDMARKS)

OPENNI_FROM_LANDMARKS: dict[str, tuple[str, ...]] = {
    "head": ("left_ear", "right_ear"),
    "neck": ("left_shoulder", "right_shoulder"),
    "torso": ("left_shoulder", "right_shoulder", "left_hip", "right_hip"),
    "l_shoulder": ("left_shoulder",),
    "l_elbow": ("left_elbow",),
    "l_hand": ("left_wrist",),
    "r_shoulder": ("right_shoulder",),
    "r_elbow": ("right_elbow",),
    "r_hand": ("right_wrist",),
    "l_hip": ("left_hip",),
    "l_knee": ("left_knee",),
    "l_foot": ("left_ankle",),
    "r_hip": ("right_hip",),
    "r_knee": ("right_knee",),
    "r_foot": ("right_ankle",),
}
"""Each OpenNI joint (:data:`SKELETON_JOINTS`) as the mean of these MediaPipe landmarks."""

DROPOUT_VISIBILITY = 0.05
"""Visibility below which a landmark's position is not used (a dropout). MediaPipe's hidden but
inferred landmarks score 0.1-0.5 (the far elbow of a person seen side-on: 0.09-0.3 for 2 s in the
sports2d demo) and are kept, with that confidence."""

OUTSIDE_MARGIN = 0.05
"""A landmark further outside the image than this share of its width or height is a dropout."""

SWITCH_TORSO_LENGTHS = 1.0
"""A hip centre that moves more than this many torso lengths (shoulder centre to hip centre, in
the image) from one frame to the next marks a switch to another person (a flip moves it about
0.3 torso lengths per frame at 30 fps)."""

SWAP_TURN_DEG = 90.0
"""A change of facing direction above this from one frame to the next is a left-right label swap."""

MAX_SWAP_S = 0.5
"""A detection gap longer than this, s, ends a block of frames whose labelling is judged together."""

_INDEX = {name: k for k, name in enumerate(LANDMARKS)}
_SOURCES = [[_INDEX[n] for n in OPENNI_FROM_LANDMARKS[j]] for j in SKELETON_JOINTS]
_FEET = [SKELETON_JOINTS.index("l_foot"), SKELETON_JOINTS.index("r_foot")]
_MIRRORED = [_INDEX[n.replace("left_", "right_")] if n.startswith("left_") else
             _INDEX[n.replace("right_", "left_")] if n.startswith("right_") else k
             for k, n in enumerate(LANDMARKS)]  # fmt: skip


def camera_to_z_up(points: np.ndarray) -> np.ndarray:
    """(..., 3) points in MediaPipe's camera axes (x right, y down, z away) to z up: (-z, x, -y).

    A proper rotation: up is -y, forward (towards the camera) is -z; a person facing the camera
    faces +x, their left on +y.
    """
    p = np.asarray(points, dtype=float)
    return np.stack([-p[..., 2], p[..., 0], -p[..., 1]], axis=-1)


def landmarks_to_openni(world: np.ndarray, image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, 15, 3) joint positions (m, z up, hip-centred) and (T, 15) confidence from landmarks.

    Args:
        world: (T, 33, 4) world landmarks x, y, z (m, camera axes) and visibility; NaN rows
            where no person was found.
        image: (T, 33, 4) image landmarks x, y (normalised to the image size), z, visibility.

    Dropouts (see the module docstring) have NaN positions and confidence 0.
    """
    world = np.asarray(world, dtype=float)
    image = np.asarray(image, dtype=float)
    found = np.all(np.isfinite(world[..., :4]), axis=(1, 2))
    lo, hi = -OUTSIDE_MARGIN, 1.0 + OUTSIDE_MARGIN
    with np.errstate(invalid="ignore"):
        inside = np.all((image[..., :2] >= lo) & (image[..., :2] <= hi), axis=-1)
    visibility = np.where(found[:, None], np.nan_to_num(world[..., 3]), 0.0)
    points = camera_to_z_up(world[..., :3])
    positions = np.stack([points[:, idx].mean(axis=1) for idx in _SOURCES], axis=1)
    confidence = np.stack([visibility[:, idx].min(axis=1) for idx in _SOURCES], axis=1)
    seen = np.stack([inside[:, idx].all(axis=1) for idx in _SOURCES], axis=1)
    usable = found[:, None] & seen & (confidence >= DROPOUT_VISIBILITY)
    confidence = np.where(usable, np.clip(confidence, DROPOUT_VISIBILITY, 1.0), 0.0)
    positions = np.where(usable[..., None], positions, np.nan)
    return positions, confidence


def stand_on_floor(positions: np.ndarray) -> tuple[np.ndarray, dict]:
    """Shift each frame of (T, 15, 3) hip-centred z-up positions up so its lower ankle is at z = 0.

    Frames where neither ankle is measured take the shift of the nearest frame that has one.
    Returns the positions and a report (the rule, and the shift's range in m).
    """
    feet_z = positions[:, _FEET, 2]
    measured = np.isfinite(feet_z).any(axis=1)
    if not measured.any():
        return positions, {"rule": "no ankle measured: positions kept", "shift_m": [0.0, 0.0]}
    lowest = np.full(len(positions), np.nan)
    lowest[measured] = np.nanmin(feet_z[measured], axis=1)
    frames = np.arange(len(positions))
    lowest = np.interp(frames, frames[measured], lowest[measured])
    shifted = np.array(positions)
    shifted[..., 2] -= lowest[:, None]
    return shifted, {
        "rule": "per frame, the lower ankle (foot joint) at z = 0 (video landmarks are hip-centred: no global translation)",
        "shift_m": [round(float(-lowest.max()), 4), round(float(-lowest.min()), 4)],
    }


def person_switches(image: np.ndarray, aspect: float) -> list[int]:
    """Frame indices k where the tracked person changes between frame k-1 and k (or reappears elsewhere).

    Args:
        image: (T, 33, 4) image landmarks (normalised x, y); NaN where no person was found.
        aspect: image width / height (makes normalised x and y the same length).

    The hip centre's move between consecutive found frames, in torso lengths (shoulder centre to
    hip centre in the image, the larger of the two frames'), above :data:`SWITCH_TORSO_LENGTHS`
    per frame of time between them is a switch. A frame after a gap counts the gap's frames.
    """
    image = np.asarray(image, dtype=float)
    xy = image[..., :2] * np.array([aspect, 1.0])
    hips = 0.5 * (xy[:, _INDEX["left_hip"]] + xy[:, _INDEX["right_hip"]])
    shoulders = 0.5 * (xy[:, _INDEX["left_shoulder"]] + xy[:, _INDEX["right_shoulder"]])
    torso = np.linalg.norm(shoulders - hips, axis=1)
    found = np.nonzero(np.all(np.isfinite(hips), axis=1) & np.isfinite(torso) & (torso > 0))[0]
    switches = []
    for a, b in zip(found[:-1], found[1:], strict=True):
        move = float(np.linalg.norm(hips[b] - hips[a]))
        if move > SWITCH_TORSO_LENGTHS * max(torso[a], torso[b]) * (b - a):
            switches.append(int(b))
    return switches


def facing_deg(world: np.ndarray) -> np.ndarray:
    """(T,) facing direction, deg, of (T, 33, 4) world landmarks: the heading of (left - right) x up in z up.

    Left - right is the sum of the hips' and the shoulders' left-minus-right vectors; 0 deg faces
    the camera (+x), 90 deg the image's right (+y). NaN where no person was found.
    """
    p = camera_to_z_up(np.asarray(world, dtype=float)[..., :3])
    across = (p[:, _INDEX["left_hip"]] - p[:, _INDEX["right_hip"]]) + (
        p[:, _INDEX["left_shoulder"]] - p[:, _INDEX["right_shoulder"]]
    )
    # forward = across x up = (across_y, -across_x, 0): a true body's left x up is its front
    return np.degrees(np.arctan2(-across[:, 0], across[:, 1]))


def fix_left_right_swaps(
    world: np.ndarray, image: np.ndarray, fps: float
) -> tuple[np.ndarray, np.ndarray, list[list[int]]]:
    """Exchange left and right landmarks back where MediaPipe swapped them (see the module docstring).

    Every sudden turn (over :data:`SWAP_TURN_DEG` between consecutive found frames) toggles the
    labelling; within each block of frames (blocks split at detection gaps over :data:`MAX_SWAP_S`)
    the labelling that holds for fewer frames is the swapped one and is exchanged back. Returns the
    corrected (T, 33, 4) world and image landmarks and the fixed runs as [first, last] frame indices.
    """
    world = np.asarray(world, dtype=float)
    image = np.asarray(image, dtype=float)
    heading = facing_deg(world)
    found = np.nonzero(np.isfinite(heading))[0]
    fixed_world, fixed_image = np.array(world), np.array(image)
    runs: list[list[int]] = []
    if len(found) < 2:
        return fixed_world, fixed_image, runs
    gaps = np.diff(found) / fps > MAX_SWAP_S
    turn = np.abs((np.diff(heading[found]) + 180.0) % 360.0 - 180.0) > SWAP_TURN_DEG
    block = np.concatenate([[0], np.cumsum(gaps)])
    parity = np.concatenate([[0], np.cumsum(turn & ~gaps)]) % 2
    swapped = np.zeros(len(found), dtype=bool)
    for b in np.unique(block):
        members = block == b
        odd = parity[members]
        swapped[members] = odd == (1 if odd.sum() < len(odd) / 2 else 0)
    for first, last in _runs(swapped):
        a, z = int(found[first]), int(found[last])
        frames = found[first : last + 1]
        fixed_world[frames] = world[frames][:, _MIRRORED]
        fixed_image[frames] = image[frames][:, _MIRRORED]
        runs.append([a, z])
    return fixed_world, fixed_image, runs


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[(first, last)] index ranges of the True runs of a 1-D boolean array."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.nonzero(edges == 1)[0].tolist(), (np.nonzero(edges == -1)[0] - 1).tolist(), strict=True))
