"""CSV and NPZ joint-position files: writers and readers round trip; malformed files are named errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from nao_workbench.mapping.capture import detect_format, load_capture
from nao_workbench.mapping.errors import CaptureError
from nao_workbench.mapping.skeleton import SKELETON_JOINTS, Skeleton
from nao_workbench.mapping.tabular import CSV_POSITION_COLUMNS, read_csv, read_npz, write_csv, write_npz

J = {name: k for k, name in enumerate(SKELETON_JOINTS)}


def sample(frames: int = 30, fps: float = 30.0, *, confidence: bool = False) -> Skeleton:
    """A smooth synthetic skeleton: a standing T of joints swaying sideways at 1 Hz."""
    t = np.arange(frames) / fps
    base = np.array(
        [
            [0, 0, 1.6],
            [0, 0, 1.45],
            [0, 0, 1.2],
            [0, 0.18, 1.45],
            [0, 0.45, 1.45],
            [0, 0.7, 1.45],
            [0, -0.18, 1.45],
            [0, -0.45, 1.45],
            [0, -0.7, 1.45],
            [0, 0.1, 0.95],
            [0.02, 0.1, 0.5],
            [0, 0.1, 0.0],
            [0, -0.1, 0.95],
            [0.02, -0.1, 0.5],
            [0, -0.1, 0.0],
        ]
    )
    positions = base[None] + 0.05 * np.sin(2 * np.pi * t)[:, None, None] * np.array([0.0, 1.0, 0.0])
    conf = np.clip(0.5 + 0.5 * np.cos(t)[:, None] * np.ones(15), 0, 1) if confidence else None
    return Skeleton(positions=positions, fps=fps, confidence=conf, source="sample", start_time=0.5)


def test_csv_round_trip(tmp_path):
    for skel in (sample(), sample(confidence=True)):
        path = write_csv(tmp_path / "clip.csv", skel)
        back = read_csv(path)
        np.testing.assert_allclose(back.positions, skel.positions, atol=1e-6)
        assert back.fps == pytest.approx(skel.fps) and back.start_time == pytest.approx(skel.start_time)
        if skel.confidence is None:
            assert back.confidence is None
        else:
            np.testing.assert_allclose(back.confidence, skel.confidence, atol=1e-6)
        assert detect_format(path) == "csv"


def test_npz_round_trip(tmp_path):
    for skel in (sample(), sample(confidence=True)):
        path = write_npz(tmp_path / "clip.npz", skel)
        back = read_npz(path)
        np.testing.assert_array_equal(back.positions, skel.positions)
        assert back.fps == skel.fps and back.start_time == skel.start_time
        assert detect_format(path) == "npz"


def test_csv_in_cm_y_up_with_columns_in_any_order(tmp_path):
    skel = sample()
    columns = ["time", *CSV_POSITION_COLUMNS][::-1]
    y_up = skel.positions[..., [1, 2, 0]] * 100.0  # (x, y, z)_z-up = (z, x, y)_y-up
    table = {"time": skel.times}
    for k, name in enumerate(CSV_POSITION_COLUMNS):
        table[name] = y_up.reshape(skel.num_frames, -1)[:, k]
    lines = [",".join(columns)] + [",".join(f"{table[c][t]:.5f}" for c in columns) for t in range(skel.num_frames)]
    path = tmp_path / "ycm.csv"
    path.write_text("\r\n".join(lines) + "\r\n")
    back = read_csv(path, units="cm", up="y")
    np.testing.assert_allclose(back.positions, skel.positions, atol=1e-6)


def test_npz_times_units_and_joint_order(tmp_path):
    skel = sample()
    order = list(SKELETON_JOINTS)[::-1]
    path = tmp_path / "mm.npz"
    np.savez(path, positions=skel.positions[:, ::-1] * 1000, times=skel.times, joints=np.array(order), units="mm")
    back = read_npz(path)
    np.testing.assert_allclose(back.positions, skel.positions, atol=1e-9)
    assert back.fps == pytest.approx(30.0) and back.start_time == pytest.approx(0.5)


def test_empty_cells_are_dropouts_that_load_capture_fills(tmp_path):
    skel = sample(60)
    path = write_csv(tmp_path / "gaps.csv", skel)
    lines = path.read_text().split("\n")
    for row in (12, 13, 14):  # data rows 10-12 (after a comment and the header): head_x, head_y, head_z
        cells = lines[row].split(",")
        cells[1:4] = ["", "nan", ""]
        lines[row] = ",".join(cells)
    path.write_text("\n".join(lines))
    raw = read_csv(path)
    assert raw.confidence is not None and np.all(raw.confidence[10:13, J["head"]] == 0)
    loaded = load_capture(path)
    assert np.all(np.isfinite(loaded.positions))
    assert loaded.meta["filled_dropouts"]["head"] == [[pytest.approx(0.5 + 10 / 30), pytest.approx(0.5 + 12 / 30)]]


def test_missing_rows_become_dropouts(tmp_path):
    path = write_csv(tmp_path / "skip.csv", sample(30))
    lines = path.read_text().split("\n")
    del lines[10]
    path.write_text("\n".join(lines))
    raw = read_csv(path)
    assert raw.num_frames == 30 and raw.meta["inserted_missing_frames"] == 1
    assert np.all(np.isnan(raw.positions[8]))


# ----------------------------------------------------------------------------- malformed
def _error(fn, path: Path) -> str:
    with pytest.raises(CaptureError) as err:
        fn(path)
    message = str(err.value)
    assert str(path) in message
    return message


def test_csv_missing_column_is_named(tmp_path):
    path = write_csv(tmp_path / "c.csv", sample())
    path.write_text(path.read_text().replace("l_knee_y,", "l_knee_why,"))
    message = _error(read_csv, path)
    assert f"{path}:2: CSV header lacks column l_knee_y" in message


def test_csv_bad_rows_name_the_line(tmp_path):
    path = write_csv(tmp_path / "c.csv", sample())
    good = path.read_text().split("\n")
    lines = list(good)
    lines[5] = lines[5].rsplit(",", 1)[0]
    path.write_text("\n".join(lines))
    assert f"{path}:6: 45 values, the header has 46 columns" in _error(read_csv, path)
    lines = list(good)
    cells = good[7].split(",")
    cells[3] = "one"
    lines[7] = ",".join(cells)
    path.write_text("\n".join(lines))
    assert f"{path}:8: column 'head_z': 'one' is not a number" in _error(read_csv, path)


def test_csv_times_off_the_grid(tmp_path):
    path = write_csv(tmp_path / "c.csv", sample())
    lines = path.read_text().split("\n")
    cells = lines[9].split(",")
    cells[0] = f"{float(cells[0]) + 0.015:.6f}"
    lines[9] = ",".join(cells)
    path.write_text("\n".join(lines))
    assert f"{path}:10: time" in _error(read_csv, path) and "off the regular grid" in _error(read_csv, path)
    lines[9] = "0.1," + lines[9].split(",", 1)[1]
    path.write_text("\n".join(lines))
    assert "times must be finite and increasing" in _error(read_csv, path)


def test_csv_zero_or_one_frame(tmp_path):
    path = write_csv(tmp_path / "c.csv", sample())
    lines = path.read_text().split("\n")
    path.write_text("\n".join(lines[:3]))
    assert "1 frame(s); a capture needs at least 2" in _error(read_csv, path)
    path.write_text("\n".join(lines[:2]))
    assert "0 frame(s); a capture needs at least 2" in _error(read_csv, path)
    path.write_text("")
    assert "empty CSV" in _error(read_csv, path)


def test_csv_all_nan_joint_is_named(tmp_path):
    path = write_csv(tmp_path / "c.csv", sample())
    lines = path.read_text().split("\n")
    for k in range(2, len(lines) - 1):
        cells = lines[k].split(",")
        cells[1 + 3 * J["r_hand"] : 4 + 3 * J["r_hand"]] = ["nan"] * 3
        lines[k] = ",".join(cells)
    path.write_text("\n".join(lines))
    assert "joint r_hand never measured (all NaN or confidence 0)" in _error(load_capture, path)


def test_npz_malformed(tmp_path):
    path = tmp_path / "bad.npz"
    np.savez(path, pos=np.zeros((5, 15, 3)), fps=30.0)
    assert "lacks the 'positions' array" in _error(read_npz, path)
    np.savez(path, positions=np.zeros((5, 14, 3)), fps=30.0)
    assert "must have shape (frames, 15, 3), got (5, 14, 3)" in _error(read_npz, path)
    np.savez(path, positions=np.zeros((5, 15, 3)))
    assert "needs 'fps' (Hz) or 'times' (s)" in _error(read_npz, path)
    np.savez(path, positions=np.zeros((1, 15, 3)), fps=30.0)
    assert "1 frame(s); a capture needs at least 2" in _error(read_npz, path)
    np.savez(path, positions=np.zeros((5, 15, 3)), fps=30.0, joints=np.array(["a"] * 15))
    assert "'joints' must name the 15 joints" in _error(read_npz, path)
    path.write_bytes(b"PK\x03\x04 not really a zip")
    assert "not a readable NPZ file" in _error(read_npz, path)
