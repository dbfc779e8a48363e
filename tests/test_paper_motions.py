"""The whole-motion catalogue and the paper-tables grid: real segments that start and end standing."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from nao_workbench.mapping.capture import load_capture
from nao_workbench.mapping.frames import joint_positions
from nao_workbench.optim.experiments.grid import load_grid

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _catalogue() -> list[dict]:
    return tomllib.loads((EXAMPLES / "paper-motions.toml").read_text())["motions"]


def test_catalogue_names_the_four_paper_motions_with_reasons():
    cat = _catalogue()
    assert [m["name"] for m in cat] == ["leg", "kick", "balance", "side"]
    for m in cat:
        assert len(m["reason"]) > 100 and m["paper"] and m["end"] > m["start"]


def test_grid_spec_uses_the_catalogue_segments_and_budgets(mocap_dir):
    spec = load_grid(EXAMPLES / "paper-tables.toml")
    cat = {m["name"]: m for m in _catalogue()}
    assert [e.name for e in spec.motions] == list(cat)
    for e in spec.motions:
        c = cat[e.name]
        assert (e.start, e.end, e.evals) == (c["start"], c["end"], c["evals"])
        assert e.path == (EXAMPLES / c["path"]).resolve()
    assert spec.models == (("sigmoid", 8), ("polynomial", 5))
    assert spec.methods == ("ours", "paper") and len(spec.seeds) >= 10
    assert spec.size == 4 * 2 * 3 * len(spec.seeds) * 2


@pytest.mark.parametrize("entry", _catalogue(), ids=lambda m: m["name"])
def test_segments_start_and_end_with_both_feet_down(mocap_dir, entry):
    path = (EXAMPLES / entry["path"]).resolve()
    whole = load_capture(path, fps=50)
    lf, rf = (joint_positions(whole.positions, n)[:, 2] for n in ("l_foot", "r_foot"))
    floor = np.percentile(np.minimum(lf, rf), 2)
    seg = load_capture(path, start=entry["start"], end=entry["end"], fps=50)
    slf, srf = (joint_positions(seg.positions, n)[:, 2] - floor for n in ("l_foot", "r_foot"))
    for ends in (slice(0, 3), slice(-3, None)):  # the first and last 0.06 s (the arabesque starts at once)
        assert slf[ends].max() < 0.08 and srf[ends].max() < 0.08, (entry["name"], slf[ends], srf[ends])
    lift = np.maximum(slf, srf).max()
    if entry["name"] in ("leg", "kick", "balance"):
        assert lift > 0.4  # the whole lift / kick / arabesque is inside the segment
    else:
        assert lift < 0.08  # the side lean keeps both feet down
