"""Skeleton validation, trimming, dropout filling, smoothing, resampling, and load_capture's dispatch."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nao_workbench.mapping.capture import CAPTURE_FORMATS, detect_format, load_capture
from nao_workbench.mapping.errors import CaptureError
from nao_workbench.mapping.preprocess import (
    PreprocessConfig,
    fill_dropouts,
    knee_bend_score,
    place_on_floor,
    preprocess,
    resample,
    smooth,
    trim,
    unmirror,
)
from nao_workbench.mapping.skeleton import SKELETON_JOINTS, Skeleton, frame_rate, y_up_to_z_up

J = {name: k for k, name in enumerate(SKELETON_JOINTS)}


def skeleton_from_signal(signal: np.ndarray, fps: float, **kwargs) -> Skeleton:
    """Every coordinate of every joint follows ``signal`` (T,), offset per joint so joints differ."""
    offsets = np.arange(45, dtype=float).reshape(15, 3)
    return Skeleton(positions=signal[:, None, None] + offsets[None], fps=fps, source="signal", **kwargs)


# -------------------------------------------------------------------------------- Skeleton
def test_skeleton_validation_names_the_source():
    good = np.zeros((3, 15, 3))
    with pytest.raises(CaptureError, match=r"^clip.bvh: skeleton positions must have shape \(frames, 15, 3\)"):
        Skeleton(positions=np.zeros((3, 14, 3)), fps=30, source="clip.bvh")
    with pytest.raises(CaptureError, match="clip.bvh: a skeleton needs at least 2 frames, got 1"):
        Skeleton(positions=np.zeros((1, 15, 3)), fps=30, source="clip.bvh")
    with pytest.raises(CaptureError, match="a skeleton needs at least 2 frames, got 0"):
        Skeleton(positions=np.zeros((0, 15, 3)), fps=30, source="clip.bvh")
    with pytest.raises(CaptureError, match="fps must be a positive number"):
        Skeleton(positions=good, fps=0, source="clip.bvh")
    nan = good.copy()
    nan[1, J["l_knee"], 0] = np.nan
    with pytest.raises(
        CaptureError, match="NaN or infinite where confidence is not 0 \\(joints l_knee; first at frame 1\\)"
    ):
        Skeleton(positions=nan, fps=30, source="clip.bvh")
    conf = np.ones((3, 15))
    conf[1, J["l_knee"]] = 0
    assert Skeleton(positions=nan, fps=30, confidence=conf).num_frames == 3  # a dropout awaiting filling
    with pytest.raises(CaptureError, match="confidence values must lie in \\[0, 1\\]"):
        Skeleton(positions=good, fps=30, confidence=conf * 2)
    with pytest.raises(CaptureError, match="meta is not JSON-serialisable"):
        Skeleton(positions=good, fps=30, meta={"x": object()})


def test_skeleton_views_and_immutability():
    skel = Skeleton(positions=np.zeros((11, 15, 3)), fps=50, start_time=2.0)
    assert skel.num_frames == 11 and skel.duration == pytest.approx(0.2)
    np.testing.assert_allclose(skel.times, 2.0 + np.arange(11) / 50)
    assert skel.joint("r_foot").shape == (11, 3)
    with pytest.raises(ValueError):
        skel.positions[0, 0, 0] = 1.0
    with pytest.raises(CaptureError, match="unknown skeleton joint 'foot'; valid: head, neck"):
        skel.joint("foot")


def test_y_up_to_z_up_is_a_proper_rotation():
    axes = y_up_to_z_up(np.eye(3))
    assert np.linalg.det(axes) == pytest.approx(1.0)
    np.testing.assert_array_equal(y_up_to_z_up([0.0, 1.0, 0.0]), [0.0, 0.0, 1.0])  # up stays up
    np.testing.assert_array_equal(y_up_to_z_up([0.0, 0.0, 1.0]), [1.0, 0.0, 0.0])  # BVH +z (CMU facing) -> +x


def test_frame_rate_snaps_short_written_periods():
    assert (
        frame_rate(0.0083333) == 120.0 and frame_rate(0.0333333) == 30.0 and frame_rate(1 / 29.5) == pytest.approx(29.5)
    )


# -------------------------------------------------------------------------------- resample
def test_resample_120_to_50_hz_keeps_times_and_values():
    t = np.arange(121) / 120
    skel = skeleton_from_signal(np.sin(2 * np.pi * t), 120.0, start_time=1 / 120)
    out = resample(skel, 50.0)
    assert out.fps == 50.0 and out.num_frames == 51
    assert out.start_time == pytest.approx(1 / 120) and out.duration == pytest.approx(1.0)
    np.testing.assert_allclose(out.positions[:, 0, 0], np.sin(2 * np.pi * (out.times - 1 / 120)), atol=1e-4)
    assert out.meta["resampled"]["method"] == "pchip"


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(-1, 1).map(lambda v: round(v, 4)), min_size=6, max_size=40),
    st.sampled_from([7.0, 29.0, 50.0, 120.0]),
)
def test_resample_never_overshoots_its_neighbouring_samples(values, fps_out):
    """PCHIP: between two samples the curve stays within their values."""
    signal = np.array(values)
    skel = skeleton_from_signal(signal, 30.0)
    out = resample(skel, fps_out)
    u = np.arange(out.num_frames) * 30.0 / fps_out
    lo = np.minimum(signal[np.floor(u).astype(int)], signal[np.minimum(np.ceil(u).astype(int), len(signal) - 1)])
    hi = np.maximum(signal[np.floor(u).astype(int)], signal[np.minimum(np.ceil(u).astype(int), len(signal) - 1)])
    x = out.positions[:, 0, 0]
    assert np.all(x >= lo - 1e-12) and np.all(x <= hi + 1e-12)


def test_resample_step_has_no_ringing():
    step = np.r_[np.zeros(15), np.ones(15)]
    out = resample(skeleton_from_signal(step, 30.0), 50.0)
    assert out.positions[:, 0, 0].min() >= 0.0 and out.positions[:, 0, 0].max() <= 1.0


def test_resample_refuses_nan():
    conf = np.ones((10, 15))
    conf[3, 0] = 0
    positions = np.zeros((10, 15, 3))
    positions[3, 0] = np.nan
    with pytest.raises(CaptureError, match="fill dropouts first"):
        resample(Skeleton(positions=positions, fps=30, confidence=conf, source="x.csv"), 50)


# ------------------------------------------------------------------------------- dropouts
def test_fill_short_dropout_linearly_and_report_it():
    t = np.arange(30) / 30
    skel = skeleton_from_signal(t, 30.0)
    positions = np.array(skel.positions)
    positions[10:14, J["l_elbow"]] = np.nan  # 4 frames = 0.133 s
    conf = np.ones((30, 15))
    conf[10:14, J["l_elbow"]] = 0
    conf[20, J["neck"]] = 0  # confidence 0 also counts
    positions[20, J["neck"]] = 99.0
    filled = fill_dropouts(Skeleton(positions=positions, fps=30, confidence=conf, source="x"))
    np.testing.assert_allclose(filled.positions, skel.positions, atol=1e-12)
    assert filled.meta["filled_dropouts"] == {
        "neck": [[pytest.approx(20 / 30)] * 2],
        "l_elbow": [[pytest.approx(1 / 3), pytest.approx(13 / 30)]],
    }
    assert filled.confidence[20, J["neck"]] == 0  # still marked as not measured


def test_dropouts_at_the_ends_hold_the_nearest_value():
    positions = np.tile(np.arange(10.0)[:, None, None], (1, 15, 3))
    positions[:2, J["head"]] = np.nan
    positions[-1, J["head"]] = np.nan
    conf = np.where(np.isnan(positions[..., 0]), 0.0, 1.0)
    filled = fill_dropouts(Skeleton(positions=positions, fps=30, confidence=conf, source="x"))
    np.testing.assert_array_equal(filled.joint("head")[:, 0], [2, 2, 2, 3, 4, 5, 6, 7, 8, 8])


def test_long_dropout_and_never_measured_joint_are_named():
    positions = np.zeros((40, 15, 3))
    conf = np.ones((40, 15))
    conf[5:12, J["r_knee"]] = 0  # 7 frames = 0.233 s
    with pytest.raises(
        CaptureError, match="clip.txt: joint r_knee drops out for 7 frames \\(0.233 s\\) from 0.167 to 0.367 s"
    ):
        fill_dropouts(Skeleton(positions=positions, fps=30, confidence=conf, source="clip.txt"))
    assert (
        fill_dropouts(Skeleton(positions=positions, fps=30, confidence=conf, source="clip.txt"), 0.25).num_frames == 40
    )
    conf[:, J["l_hand"]] = 0
    conf[:, J["torso"]] = 0
    with pytest.raises(CaptureError, match="clip.txt: joints torso, l_hand never measured"):
        fill_dropouts(Skeleton(positions=positions, fps=30, confidence=conf, source="clip.txt"))


# -------------------------------------------------------------------------------- smoothing
def test_smoothing_removes_jitter_keeps_slow_motion_without_lag():
    fps = 30.0
    t = np.arange(300) / fps
    slow = 0.3 * np.sin(2 * np.pi * 1.0 * t)
    jitter = 0.02 * np.random.default_rng(0).standard_normal(t.shape)
    out = smooth(skeleton_from_signal(slow + jitter, fps), 6.0).positions[:, 0, 0]
    inner = slice(30, -30)
    assert np.std(out[inner] - slow[inner]) < 0.7 * np.std(jitter)  # white jitter: 6 of its 15 Hz pass
    assert np.argmax(np.correlate(out[inner], slow[inner], "full")) == len(slow[inner]) - 1  # zero lag
    with pytest.raises(CaptureError, match="between 0 and the Nyquist frequency 15 Hz"):
        smooth(skeleton_from_signal(slow, fps), 20.0)


# --------------------------------------------------------------------------------- trimming
def test_trim_uses_the_source_clock():
    skel = skeleton_from_signal(np.arange(100.0), 10.0, start_time=0.5)
    part = trim(skel, 2.0, 3.0)
    assert part.start_time == pytest.approx(2.0) and part.num_frames == 11
    assert part.positions[0, 0, 0] == pytest.approx(15.0)
    with pytest.raises(
        CaptureError,
        match="signal: start=20.0 s, end=30.0 s keeps 0 frame\\(s\\) of the clip, which spans 0.500-10.400 s",
    ):
        trim(skel, 20.0, 30.0)
    with pytest.raises(CaptureError, match="start \\(3.0 s\\) must be before end \\(2.0 s\\)"):
        PreprocessConfig(start=3.0, end=2.0)


def test_preprocess_pipeline_reports_each_step():
    skel = skeleton_from_signal(np.sin(np.arange(90) / 10), 30.0)
    out = preprocess(skel, PreprocessConfig(start=0.5, end=2.5, smooth_hz=6.0))
    assert (
        out.fps == 50.0
        and out.start_time == pytest.approx(0.5, abs=1 / 30)
        and out.duration == pytest.approx(2.0, abs=0.04)
    )
    assert {"trim_s", "filled_dropouts", "smoothing", "resampled"} <= set(out.meta)
    json.dumps(out.meta)


# ---------------------------------------------------------------------------- floor, mirror
def test_floor_at_the_lowest_ankle_robust_to_pops():
    positions = np.zeros((200, 15, 3))
    positions[..., 2] = 0.3
    positions[:, [J["l_foot"], J["r_foot"]], 2] = -1.0
    positions[7, J["l_foot"], 2] = -3.0  # one tracking pop
    placed, report = place_on_floor(positions)
    assert report["shift_m"] == pytest.approx(-1.0, abs=0.03)
    assert placed[0, J["head"], 2] == pytest.approx(1.3, abs=0.03)
    np.testing.assert_array_equal(placed[..., :2], positions[..., :2])


def test_unmirror_flips_only_mirror_images():
    # a standing body facing +x with its knees bent forward (+x), left on +y
    body = np.zeros((1, 15, 3))
    for side, y in (("l", 0.1), ("r", -0.1)):
        body[0, J[f"{side}_hip"]] = [0, y, 0.9]
        body[0, J[f"{side}_knee"]] = [0.1, y, 0.5]
        body[0, J[f"{side}_foot"]] = [0, y, 0.1]
    body[0, J["neck"]] = [0, 0, 1.45]
    assert knee_bend_score(body) == pytest.approx(1.0)
    kept, report = unmirror(body)
    assert report["mirrored"] is False and np.array_equal(kept, body)
    mirror = body * [1, -1, 1]
    assert knee_bend_score(mirror) == pytest.approx(-1.0)
    fixed, report = unmirror(mirror)
    assert report["mirrored"] is True
    np.testing.assert_allclose(fixed, body)
    straight = body.copy()
    straight[0, [J["l_knee"], J["r_knee"]], 0] = 0.0
    assert unmirror(straight)[1]["mirrored"] is None  # legs never bend: undecided, kept


# ------------------------------------------------------------------------------- dispatch
def test_format_detection_by_content_then_extension(mocap_dir, tmp_path):
    bvh_as_txt = tmp_path / "capture.txt"
    bvh_as_txt.write_bytes((mocap_dir / "cmu/10_05.bvh").read_bytes())
    assert detect_format(bvh_as_txt) == "bvh"
    assert load_capture(bvh_as_txt).meta["family"] == "cmu"
    odd = tmp_path / "capture.dat"
    odd.write_text("1 2 3\n")
    with pytest.raises(CaptureError) as err:
        load_capture(odd)
    message = str(err.value)
    assert str(odd) in message and "supported:" in message
    assert all(description in message for description in CAPTURE_FORMATS.values())


def test_options_that_do_not_apply_are_refused(tmp_path, mocap_dir):
    from nao_workbench.mapping.tabular import write_csv

    path = write_csv(tmp_path / "c.csv", skeleton_from_signal(np.zeros(5), 30.0))
    with pytest.raises(CaptureError, match="joint_map applies to BVH files only"):
        load_capture(path, joint_map={"head": "Head"})
    with pytest.raises(CaptureError, match="source_fps applies to CAD-60 files, videos and image folders only"):
        load_capture(mocap_dir / "cmu/10_05.bvh", source_fps=30.0)
    with pytest.raises(CaptureError, match=f"{path}: preprocess: fps must be a positive number"):
        load_capture(path, fps=0)
