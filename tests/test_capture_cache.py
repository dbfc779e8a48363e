"""A capture file read twice is parsed once; a file rewritten in place is read again, whatever its clock says."""

from __future__ import annotations

import os

import numpy as np

from nao_workbench.mapping import capture
from nao_workbench.mapping.capture import read_capture
from nao_workbench.mapping.skeleton import SKELETON_JOINTS


def _write_csv(path, shift: float) -> None:
    cols = ",".join(f"{j}_{a}" for j in SKELETON_JOINTS for a in "xyz")
    rows = []
    for t in range(10):
        p = np.zeros((len(SKELETON_JOINTS), 3))
        p[:, 2] = np.linspace(0.1, 1.7, len(SKELETON_JOINTS)) + shift
        p[:, 0] = 0.01 * t
        rows.append(",".join(f"{v:.4f}" for v in p.ravel()))
    path.write_text(f"time,{cols}\n" + "\n".join(f"{t / 30:.4f},{r}" for t, r in enumerate(rows)) + "\n")


def test_a_second_read_is_the_cached_one_and_a_rewrite_is_read_again(tmp_path, monkeypatch):
    calls: list[str] = []
    real = capture._read_file
    monkeypatch.setattr(capture, "_read_file", lambda *a: calls.append(str(a[0])) or real(*a))
    f = tmp_path / "take.csv"
    _write_csv(f, 0.0)
    a = read_capture(f)
    a.meta["touched"] = True  # a caller's change to its copy does not reach the cache
    b = read_capture(f)
    assert len(calls) == 1 and "touched" not in b.meta
    np.testing.assert_array_equal(a.positions, b.positions)
    stat = os.stat(f)
    _write_csv(f, 0.5)  # same size, and the old modification time put back: only the content differs
    os.utime(f, ns=(stat.st_atime_ns, stat.st_mtime_ns))
    assert os.path.getsize(f) == stat.st_size
    c = read_capture(f)
    assert len(calls) == 2 and not np.allclose(c.positions, a.positions)
    g = tmp_path / "copy.csv"
    g.write_bytes(f.read_bytes())
    assert read_capture(g).source.endswith("copy.csv") and len(calls) == 3  # another path, its own name
