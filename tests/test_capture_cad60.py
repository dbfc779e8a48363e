"""CAD-60 skeleton text reader: round trip through a generator, and malformed files.

There are no real CAD-60 files in ``../shared``; the generator below writes the layout of the
mocap README from a known skeleton (a real CMU clip resampled to 30 Hz).
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from nao_workbench.mapping.bvh import read_bvh
from nao_workbench.mapping.cad60 import CAD60_JOINTS, CAD60_VALUES_PER_LINE, cad60_columns, read_cad60
from nao_workbench.mapping.capture import load_capture
from nao_workbench.mapping.errors import CaptureError
from nao_workbench.mapping.preprocess import resample
from nao_workbench.mapping.skeleton import SKELETON_JOINTS, Skeleton

J = {name: k for k, name in enumerate(SKELETON_JOINTS)}


def cad60_text(
    positions: np.ndarray,
    *,
    confidence: np.ndarray | None = None,
    frame_numbers: list[int] | None = None,
    mirrored: bool = False,
    trailing_comma: bool = True,
) -> str:
    """CAD-60 text for (T, 15, 3) positions (m, z up; ours): NiTE mm, y up, z depth: (x, y, z) = (y, z, -x)."""
    frames = positions.shape[0]
    confidence = np.ones((frames, 15)) if confidence is None else confidence
    frame_numbers = list(range(1, frames + 1)) if frame_numbers is None else frame_numbers
    nite = np.stack([positions[..., 1], positions[..., 2], -positions[..., 0]], axis=-1) * 1000.0
    if mirrored:
        nite[..., 0] *= -1
    lines = []
    for t in range(frames):
        row = np.zeros(CAD60_VALUES_PER_LINE)
        row[0] = frame_numbers[t]
        for i in range(11):  # identity orientations with confidence 1
            row[1 + 14 * i : 10 + 14 * i] = np.eye(3).ravel()
            row[10 + 14 * i] = 1
        for joint in SKELETON_JOINTS:
            xyz, conf = cad60_columns(joint)
            row[xyz] = nite[t, J[joint]]
            row[conf] = confidence[t, J[joint]]
        text = ",".join(f"{int(v)}" if k == 0 else f"{v:.4f}" for k, v in enumerate(row))
        lines.append(text + ("," if trailing_comma else ""))
    return "\n".join(lines + ["END", ""])


@lru_cache(maxsize=1)
def known_skeleton(bvh_path: str) -> Skeleton:
    """A real skeleton at 30 Hz: CMU 10_05 (a kick, knees bending), 3.6 s."""
    return resample(read_bvh(bvh_path), 30.0)


@pytest.fixture()
def known(mocap_dir: Path) -> Skeleton:
    return known_skeleton(str(mocap_dir / "cmu/10_05.bvh"))


def write(tmp_path: Path, text: str, name: str = "0512164529.txt") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


# ---------------------------------------------------------------------------------- layout
def test_column_layout_matches_the_readme():
    assert CAD60_VALUES_PER_LINE == 171
    assert cad60_columns("head") == ([11, 12, 13], 14)
    assert cad60_columns("r_knee") == ([11 + 14 * 10, 12 + 14 * 10, 13 + 14 * 10], 14 + 14 * 10)
    assert cad60_columns("l_hand") == ([155, 156, 157], 158)
    assert cad60_columns("r_foot") == ([167, 168, 169], 170)
    assert (
        CAD60_JOINTS[5] == "r_shoulder"
        and CAD60_JOINTS[7] == "l_hip"
        and sorted(CAD60_JOINTS) == sorted(SKELETON_JOINTS)
    )


# ------------------------------------------------------------------------------ round trip
@pytest.mark.parametrize("trailing_comma", [True, False])
def test_round_trip(known, tmp_path, trailing_comma):
    path = write(tmp_path, cad60_text(known.positions, trailing_comma=trailing_comma))
    skel = read_cad60(path)
    assert skel.num_frames == known.num_frames and skel.fps == 30.0 and skel.start_time == 0.0
    assert skel.meta["units"] == "mm" and skel.meta["mirroring"]["mirrored"] is False
    shift = skel.meta["floor"]["shift_m"]
    np.testing.assert_allclose(skel.positions + [0, 0, shift], known.positions, atol=1e-6)
    assert abs(shift) < 0.01  # the known skeleton already has its lowest ankle at z = 0


def test_mirrored_recording_is_unmirrored(known, tmp_path):
    path = write(tmp_path, cad60_text(known.positions, mirrored=True))
    skel = read_cad60(path)
    assert skel.meta["mirroring"]["mirrored"] is True
    np.testing.assert_allclose(skel.positions + [0, 0, skel.meta["floor"]["shift_m"]], known.positions, atol=1e-6)


def test_load_capture_gives_50_hz_and_fills_dropouts(known, tmp_path):
    confidence = np.ones((known.num_frames, 15))
    confidence[40:43, J["l_hand"]] = 0  # 0.1 s lost
    numbers = [n for n in range(1, known.num_frames + 2) if n != 61]  # frame 61 missing from the file
    positions = np.array(known.positions)
    positions[40:43, J["l_hand"]] = 0.0  # NiTE writes anything at confidence 0
    path = write(tmp_path, cad60_text(positions, confidence=confidence, frame_numbers=numbers[: known.num_frames]))
    raw = read_cad60(path)
    assert raw.meta["inserted_missing_frames"] == 1 and raw.num_frames == known.num_frames + 1
    skel = load_capture(path)
    assert skel.fps == 50.0 and np.all(np.isfinite(skel.positions))
    filled = skel.meta["filled_dropouts"]
    assert filled["l_hand"][0] == pytest.approx([40 / 30, 42 / 30])
    assert all(
        span == [pytest.approx(60 / 30)] * 2 for name, spans in filled.items() for span in spans if name != "l_hand"
    )
    hand = skel.joint("l_hand")[np.abs(skel.times - 41 / 30) < 0.02]
    assert np.all(np.linalg.norm(hand, axis=1) > 0.3)  # interpolated, not the written zeros


def test_source_fps_option(known, tmp_path):
    path = write(tmp_path, cad60_text(known.positions[:20]))
    assert load_capture(path, source_fps=15.0).duration == pytest.approx(19 / 15, abs=0.02)


# ----------------------------------------------------------------------------- malformed
def _error(path: Path) -> str:
    with pytest.raises(CaptureError) as err:
        load_capture(path)
    message = str(err.value)
    assert str(path) in message
    return message


def test_wrong_value_count_names_the_line(known, tmp_path):
    lines = cad60_text(known.positions[:10]).split("\n")
    lines[3] = lines[3].rsplit(",", 3)[0] + ","  # two values short
    path = write(tmp_path, "\n".join(lines))
    assert f"{path}:4: 169 values, a CAD-60 skeleton line has 171" in _error(path)


def test_truncated_file(known, tmp_path):
    text = cad60_text(known.positions[:10])
    path = write(tmp_path, text[: len(text) // 2])
    assert "values, a CAD-60 skeleton line has 171" in _error(path)
    path = write(tmp_path, text.replace("END\n", ""))
    assert "no END line" in _error(path)


def test_non_numeric_value_names_line_and_column(known, tmp_path):
    lines = cad60_text(known.positions[:10]).split("\n")
    fields = lines[2].split(",")
    fields[12] = "abc"
    lines[2] = ",".join(fields)
    path = write(tmp_path, "\n".join(lines))
    assert f"{path}:3: value 13 ('abc') is not a number" in _error(path)


def test_frame_numbers_must_increase(known, tmp_path):
    path = write(tmp_path, cad60_text(known.positions[:5], frame_numbers=[1, 2, 3, 3, 4]))
    assert f"{path}:4: frame number 3 does not follow 3" in _error(path)


def test_zero_or_one_frame(known, tmp_path):
    assert "0 frame(s); a capture needs at least 2" in _error(write(tmp_path, "END\n"))
    assert "1 frame(s); a capture needs at least 2" in _error(write(tmp_path, cad60_text(known.positions[:1])))


def test_data_after_end(known, tmp_path):
    path = write(tmp_path, cad60_text(known.positions[:4]) + "1,2,3\n")
    assert f"{path}:6: data after the END line" in _error(path)


def test_confidence_out_of_range(known, tmp_path):
    confidence = np.ones((5, 15))
    confidence[2, J["neck"]] = 2
    path = write(tmp_path, cad60_text(known.positions[:5], confidence=confidence))
    assert f"{path}:3: confidence of neck is 2" in _error(path)


def test_joint_never_tracked(known, tmp_path):
    confidence = np.ones((20, 15))
    confidence[:, J["r_foot"]] = 0
    path = write(tmp_path, cad60_text(known.positions[:20], confidence=confidence))
    assert "joint r_foot never measured" in _error(path)


def test_long_dropout_names_the_joint_and_span(known, tmp_path):
    confidence = np.ones((40, 15))
    confidence[10:20, J["r_elbow"]] = 0  # 10 frames = 0.33 s
    path = write(tmp_path, cad60_text(known.positions[:40], confidence=confidence))
    message = _error(path)
    assert "joint r_elbow drops out for 10 frames (0.333 s) from 0.333 to 0.633 s" in message
    assert "longer than the 0.2 s" in message
    assert load_capture(path, max_gap_s=0.4).num_frames > 2
