"""``nao-workbench demo``: the demo motions mapped and replayed headless."""

from __future__ import annotations

from nao_workbench.workbench.cli import main


def test_demo_replays_the_named_demo_motion(capsys):
    assert main(["demo", "kick"]) == 0
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if ln.startswith("kick"))
    assert "captured:" in line and "fit:" in line
    assert "FALLS" in line  # the mapped kick is not balanced for the Nao: optimisation is needed
    assert "replayed" in out


def test_demo_names_the_valid_motions_on_a_typo(capsys):
    assert main(["demo", "kik"]) == 2
    err = capsys.readouterr().err
    assert "unknown demo motion(s) kik" in err and "leg_lift" in err
