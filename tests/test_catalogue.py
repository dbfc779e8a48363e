"""The motion catalogue (examples/catalogue.toml): what each entry says the robot cannot do is what the capture shows."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from nao_workbench.mapping.source import load_source
from nao_workbench.optim.request import RunRequest
from nao_workbench.sim.contacts import FEASIBILITY_KINDS, motion_feasibility

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
ENTRIES = tomllib.loads((EXAMPLES / "catalogue.toml").read_text())["motions"]
PAPER = tomllib.loads((EXAMPLES / "paper-motions.toml").read_text())["motions"]


def test_the_catalogue_holds_the_paper_four_and_a_dozen_more_with_reasons():
    names = [e["name"] for e in ENTRIES]
    assert len(names) == len(set(names)) >= 16
    assert [(e["name"], e["path"], e["start"], e["end"]) for e in ENTRIES[:4]] == [
        (p["name"], p["path"], p["start"], p["end"]) for p in PAPER
    ]
    paths = {e["path"].split("mocap/")[1] for e in ENTRIES}
    assert {"cmu/01_01.bvh", "cmu-iclone/002_06.bvh", "bandai-namco/dataset-1_walk_normal_001.bvh"} <= paths
    for e in ENTRIES:
        assert len(e["reason"]) > 40 and e["end"] > e["start"], e["name"]
        assert set(e["cannot"]) <= set(FEASIBILITY_KINDS), e["name"]
    runnable = [e for e in ENTRIES if not set(e["cannot"]) & {"flight", "spin", "walk"}]
    assert len(runnable) >= 12  # bench/catalogue.py runs these


@pytest.mark.parametrize("entry", ENTRIES, ids=lambda e: e["name"])
def test_what_an_entry_cannot_do_is_what_the_feasibility_check_finds(mocap_dir, entry):
    path = (EXAMPLES / entry["path"]).resolve()
    motion = load_source(RunRequest(str(path), start=entry["start"], end=entry["end"]).source_spec())
    f = motion_feasibility(motion)
    assert list(f.kinds) == entry["cannot"], (entry["name"], f.problems)
    assert bool(f.problems) == bool(entry["cannot"])
