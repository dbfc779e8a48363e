"""Pure pieces of the web app's review texts and plots (issue 23), without a server: the verdict in words,
what a result kept of the captured motion and what not, export warnings, notification text, the overlaid learning curves' data and the comparison's framing."""

from __future__ import annotations

import numpy as np

from nao_workbench.mapping.demo import demo_motion
from nao_workbench.optim.methods import apply_method
from nao_workbench.optim.run import RunConfig
from nao_workbench.optim.store import RunRecord
from nao_workbench.workbench.app import notification_text
from nao_workbench.workbench.panels.results import overlay_plot
from nao_workbench.workbench.panels.view import free_share
from nao_workbench.workbench.scene import CAMERA_FOV, frame_pose, view_axes
from nao_workbench.workbench.verdict import (
    export_warnings,
    feasibility_text,
    kept_items,
    kept_text,
    verdict_line,
    verdict_summary,
)


def _rec(**kw) -> RunRecord:
    base = RunRecord.__new__(RunRecord)
    fields = {f: None for f in RunRecord.__dataclass_fields__}
    fields.update(
        id="r1",
        status="finished",
        label=None,
        fallen=False,
        fallen_extended=False,
        success=True,
        kept_ratio=0.11,
        assessment=None,
    )
    fields.update(kw)
    for k, v in fields.items():
        object.__setattr__(base, k, v)
    return base


def test_a_failing_verdict_gives_its_reasons_and_reads_the_ratio_as_an_error_ratio():
    why = "RHipRoll keeps 58% of its captured range (< 65%)"
    rec = _rec(success=False, assessment={"verdicts": {"result": {"reasons": [why]}}})
    text = verdict_summary(rec)
    assert "fails the success test: " + why in text and "error ratio 0.11" in text and "kept" not in text
    assert "label **unlabelled**" in verdict_line(rec)


def test_a_fallen_run_says_it_falls_and_its_ratio_is_moot():
    rec = _rec(
        fallen=True,
        success=False,
        kept_ratio=0.17,
        assessment={"verdicts": {"result": {"reasons": ["falls during the motion or hold"], "fall_time": 1.24}}},
    )
    assert "falls in simulation at 1.24 s" in verdict_summary(rec) and "moot: it falls" in verdict_summary(rec)
    warn = export_warnings(
        _rec(fallen=True, success=False, label="success", assessment={"verdicts": {"result": {"fall_time": 1.24}}})
    )
    assert any("already falls in simulation at 1.24 s" in w for w in warn)
    assert export_warnings(_rec()) == []


def test_a_closed_loop_result_says_it_plays_with_its_feedback():
    closed = _rec(config=apply_method(RunConfig(), "ours-feedback"))
    assert "closed loop: plays with its balance feedback" in verdict_summary(closed)
    assert "closed loop" not in verdict_summary(_rec(config=RunConfig()))


def test_notification_text_has_no_markdown_and_is_short():
    assert (
        notification_text("exported `a.csv.zip`: run is **unlabelled**, *check* 2*3")
        == "exported a.csv.zip: run is unlabelled, check 2*3"
    )
    assert len(notification_text("x " * 500)) < 300


def test_overlay_one_series_per_run_a_lone_generation_is_a_point_and_decades_are_ticked():
    plot = overlay_plot(
        ["a", "b"], [(np.array([50.0]), np.array([1.44])), (np.array([8.0, 16.0, 24.0]), np.array([0.5, 0.05, 0.01]))]
    )
    assert plot is not None
    assert [s["label"] for s in plot.series] == ["evaluations", "a", "b"]
    assert plot.series[1]["width"] == 0 and plot.series[1]["points"]["show"]
    assert plot.data[0][0] == 0 and len(plot.data) == 3
    assert plot.axes[1]["values"] == ("0.01", "0.1", "1", "10") and plot.scales["y"]["range"] == (-2.0, 1.0)
    assert overlay_plot(["a"], [(np.zeros(0), np.zeros(0))]) is None


def test_frame_pose_puts_the_box_inside_the_free_part_of_the_view():
    lo, hi = np.array([-0.2, -1.0, 0.0]), np.array([0.2, 0.2, 0.76])
    free = free_share(1600)
    for preset in ("front", "side", "top", "reset"):
        pos, look = frame_pose(preset, lo, hi, aspect=1.6, free=free)
        fwd, right, up = view_axes(preset)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        v = corners - pos
        t = np.tan(CAMERA_FOV / 2)
        x = ((v @ right) / (v @ fwd) / (t * 1.6) + 1) / 2
        y = (v @ up) / (v @ fwd) / t
        assert np.allclose((look - pos) / np.linalg.norm(look - pos), fwd)
        assert free[0] <= x.min() and x.max() <= free[1] and np.abs(y).max() <= 1, preset


def _assessment(reference: dict, features: dict, **criteria) -> dict:
    """A stored assessment (the keys :meth:`optim.success.Assessment.as_dict` writes that the kept list reads)."""
    return {"reference": reference, "criteria": criteria, "verdicts": {"result": {"features": features}}}


def test_the_kept_list_judges_every_leg_joint_the_feet_and_the_lean_as_the_success_test_does():
    """Issue 21 part 3: every captured leg joint moving > 20 deg is judged on either leg (the moving leg's three only,
    before), the ankles are not (the mapping's, not the capture's), the torso-frame swing lift gave way to the
    world-frame lift of each lifted phase, and the lean is judged whether or not a leg moves."""
    feet = [
        {"foot": "left", "lifted": False, "start": 0.0, "end": 1.84, "height": 0.014, "slide": 0.0},
        {"foot": "right", "lifted": True, "start": 0.64, "end": 1.66, "height": 0.105, "slide": 0.0},
    ]
    ref = {"moving_leg": "right", "swing_peak": 0.13, "lean_peak": 0.6, "flight": [], "walks": False, "feet": feet}
    ranges = {"RHipPitch": 0.96, "RKneePitch": 0.58, "LHipPitch": 0.1, "RAnklePitch": 0.2}
    feats = {
        "range_ratio": ranges,
        "swing_ratio": 0.88,
        "lean_ratio": 0.7,
        "foot_height": [0.05, 0.09],
        "foot_slide": [0.012, 0.0],
    }
    kept, lost = kept_items(_assessment(ref, feats))
    assert kept == [
        "RHipPitch range 96 %",  # RAnklePitch is not judged
        "left foot slide 0.00-1.84 s 12 mm",
        "right foot lift 0.64-1.66 s 86 %",  # 9 cm of the 10.5 cm the captured pose lifts it in the world
        "lean 70 %",  # judged beside a moving leg
    ]
    assert lost == [
        "RKneePitch range 58 % (< 65 %)",
        "LHipPitch range 10 % (< 65 %)",  # the other leg is judged too
        "left foot planted 0.00-1.84 s 36 mm (> 20 mm)",  # it rose 36 mm above what the capture asks
    ]
    assert kept_text(_assessment(ref, {**feats, "foot_slide": [0.09, 0.0]})).endswith(
        "left foot slide 0.00-1.84 s 90 mm (> 60 mm)"
    )
    low = [{**feet[0]}, {**feet[1], "height": 0.04}]  # a lift under 5 cm (robot scale) is not judged
    loose = _assessment({**ref, "feet": low}, {**feats, "foot_height": [0.02, 0.0]}, min_range_ratio=0.05)
    assert kept_items(loose) == (
        [
            "RHipPitch range 96 %",
            "RKneePitch range 58 %",
            "LHipPitch range 10 %",
            "left foot planted 0.00-1.84 s 6 mm",
            "left foot slide 0.00-1.84 s 12 mm",
            "lean 70 %",
        ],
        [],
    )
    assert kept_text(_assessment(ref, feats), fallen=True).endswith("(> 20 mm); moot: it falls")


def test_the_kept_list_says_the_lean_the_flights_and_a_walk():
    ref = {"moving_leg": None, "swing_peak": 0.0, "lean_peak": 0.6, "flight": [[1.43, 1.9], [2.5, 2.9]], "walks": False}
    kept, lost = kept_items(_assessment(ref, {"lean_ratio": 0.74, "airborne": [0.6, 0.1]}))
    assert kept == ["lean 74 %", "flight 1.43-1.90 s (feet off the floor)"]
    assert lost == ["flight 2.50-2.90 s (feet stayed on the floor)"]
    jumps = [[1.0 + 2 * k, 1.4 + 2 * k] for k in range(10)]
    walk = {**ref, "lean_peak": 0.1, "flight": jumps, "walks": True, "contacts": {"travel": 3.14, "steps": 21}}
    kept, lost = kept_items(_assessment(walk, {"lean_ratio": 0.2, "airborne": []}))
    assert kept == [] and lost == [
        "10 flights, 1.00-1.40 s to 19.00-19.40 s (feet stayed on the floor)",  # ten jumps in short
        "the walk (3.14 m in 21 steps; a replay stays in place)",
    ]
    assert kept_text(None) == "" and kept_items({"verdicts": {}}) == ([], [])


def test_the_kept_list_of_a_real_assessment_matches_its_reasons():
    """The kick demo replayed as captured and with the kicking leg at half height: every item not kept is one of
    the success test's reasons, and the Results line says both lists."""
    from nao_workbench.optim.success import SuccessCriteria, assess
    from nao_workbench.sim.joints import joint_index

    m = demo_motion("kick")
    half = np.array(m.angles)
    for j in ("RHipPitch", "RHipRoll", "RKneePitch"):
        half[:, joint_index(j)] *= 0.5
    a = assess(m, {"result": m.angles, "half": half}, criteria=SuccessCriteria(margin_replays=0)).as_dict()
    for name in ("result", "half"):
        kept, lost = kept_items(a, name)
        reasons = a["verdicts"][name]["reasons"]
        # the kept list and the reasons come from the same stored checks (the rules live once, optim.success.checks)
        motion_reasons = [c["reason"] for c in a["verdicts"][name]["checks"] if c["kind"] == "motion" and not c["kept"]]
        assert len(lost) == len(motion_reasons) and set(motion_reasons) <= set(reasons), (name, lost, reasons)
        for item, reason in zip(lost, motion_reasons, strict=True):
            assert item.split(" ")[0] in reason or item.split(" ")[0].lower() in reason, (item, reason)
        assert kept or lost
    assert kept_items(a, "half")[1], "the half kick keeps its whole range"
    rec = _rec(
        success=False,
        fallen=a["verdicts"]["half"]["fallen"],
        assessment={**a, "verdicts": {"result": a["verdicts"]["half"]}},
    )
    line = verdict_line(rec)
    assert "of the captured motion, " in line and "not kept: " in line


def test_the_page_says_what_the_robot_cannot_do_of_a_loaded_motion(mocap_dir):
    """The command line's notes before a search, for the Motion tab: the catalogue kick spins 364 deg on its stance
    foot; the note says so, with the feasible segment as the page's fields; a demo motion has nothing to say."""
    from nao_workbench.mapping.retarget import MappingOptions
    from nao_workbench.mapping.source import SourceSpec, load_source

    kick = load_source(
        SourceSpec(
            str(mocap_dir / "bandai-namco" / "dataset-1_kick_normal_001.bvh"),
            start=1.2,
            end=3.4,
            mapping=MappingOptions(sole_parallel=True),
        )
    )
    text = feasibility_text(kick)
    assert text.startswith("**⚠ the robot cannot reproduce this:** turns 36") and "HipYawPitch" in text, text
    assert "feasible segment: Segment start 2.52 s, Segment end 3.40 s" in text and "--start" not in text
    assert feasibility_text(demo_motion("leg_lift")) == ""
