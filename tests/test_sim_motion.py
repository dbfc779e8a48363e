"""`Motion` and its project file format: round trip, versioning, validation errors."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from nao_workbench.sim.errors import MotionError
from nao_workbench.sim.joints import JOINT_NAMES
from nao_workbench.sim.motion import MOTION_FILE_VERSION, SKELETON_JOINTS, Motion


def sample(frames: int = 40) -> Motion:
    rng = np.random.default_rng(0)
    return Motion(
        angles=rng.uniform(-0.5, 0.5, (frames, 22)),
        name="sample",
        source="synthetic",
        torso=rng.normal(0, 0.1, (frames, 2)),
        skeleton=rng.normal(0, 0.5, (frames, len(SKELETON_JOINTS), 3)),
        meta={"segment": {"start": 1.0, "end": 1.78}, "note": "ünïcode"},
    )


def test_round_trip_through_a_file_is_exact(tmp_path):
    m = sample()
    path = m.save(tmp_path / "sub" / "m.npz")
    back = Motion.load(path)
    assert np.array_equal(back.angles, m.angles) and np.array_equal(back.torso, m.torso)
    assert np.array_equal(back.skeleton, m.skeleton)
    assert (back.name, back.source, back.fps, back.meta) == (m.name, m.source, m.fps, m.meta)
    assert not list((tmp_path / "sub").glob("*.tmp")), "the atomic write left a temporary file"


def test_optional_parts_may_be_absent(tmp_path):
    m = Motion(np.zeros((3, 22)))
    back = Motion.load(m.save(tmp_path / "m.npz"))
    assert back.torso is None and back.skeleton is None and back.num_frames == 3
    assert back.duration == pytest.approx(0.04) and back.times[-1] == pytest.approx(0.04)


def _header(data: bytes) -> dict:
    with np.load(io.BytesIO(data)) as z:
        return json.loads(bytes(z["header"]).decode())


def test_header_is_versioned_and_self_describing():
    h = _header(sample().to_bytes())
    assert h["version"] == MOTION_FILE_VERSION and h["joints"] == list(JOINT_NAMES)
    assert h["units"]["angles"] == "rad" and h["skeleton_joints"] == list(SKELETON_JOINTS)


def _rewrite_header(data: bytes, **changes) -> bytes:
    with np.load(io.BytesIO(data)) as z:
        arrays = {k: z[k] for k in z.files}
    header = json.loads(bytes(arrays["header"]).decode())
    header.update(changes)
    arrays["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


@pytest.mark.parametrize(
    "data, message",
    [
        (b"not a zip", "not a motion file"),
        (_rewrite_header(sample().to_bytes(), version=99), "version 99 is not supported"),
        (_rewrite_header(sample().to_bytes(), format="something else"), "format tag"),
        (_rewrite_header(sample().to_bytes(), joints=list(JOINT_NAMES[:-1])), "joint list"),
    ],
)
def test_bad_files_name_the_file_and_the_problem(tmp_path, data, message):
    path = tmp_path / "bad.npz"
    path.write_bytes(data)
    with pytest.raises(MotionError, match=message) as e:
        Motion.load(path)
    assert str(path) in str(e.value)


def test_truncated_file_is_a_clear_error(tmp_path):
    data = sample().to_bytes()
    path = tmp_path / "cut.npz"
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(MotionError, match="cut.npz"):
        Motion.load(path)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(angles=np.zeros((5, 21))), "shape"),
        (dict(angles=np.zeros((0, 22))), "no frames"),
        (dict(angles=np.full((5, 22), np.nan)), "NaN"),
        (dict(angles=np.zeros((5, 22)), fps=0.0), "fps"),
        (dict(angles=np.zeros((5, 22)), torso=np.zeros((4, 2))), "torso"),
        (dict(angles=np.zeros((5, 22)), skeleton=np.zeros((5, 14, 3))), "skeleton"),
        (dict(angles=np.zeros((5, 22)), meta={"x": object()}), "JSON"),
    ],
)
def test_invalid_motions_are_rejected(kwargs, message):
    with pytest.raises(MotionError, match=message):
        Motion(**kwargs)


def test_out_of_range_report_names_the_joints():
    a = np.zeros((4, 22))
    a[2, JOINT_NAMES.index("LKneePitch")] = 3.0
    report = Motion(a).out_of_range()
    assert list(report) == ["LKneePitch"] and report["LKneePitch"] == pytest.approx(3.0 - np.radians(130))
