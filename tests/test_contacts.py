"""The contact schedule of real captures: jumps are flights, a walk walks, the catalogue does neither; the verdict says so."""

from __future__ import annotations

import numpy as np
import pytest

from nao_workbench.mapping.retarget import MappingOptions, map_capture
from nao_workbench.optim.success import SuccessCriteria, assess
from nao_workbench.sim.contacts import (
    JOINT_LIMIT_NOTE,
    contact_schedule,
    feasibility,
    feasibility_notes,
    joint_limit_excursions,
)
from nao_workbench.sim.rollout import ReplayEngine

JUMPS = (  # shared/mocap/README.md: flight phases of CMU 01_01 (both feet more than 8 cm up), s
    (1.86, 2.27), (3.54, 3.88), (4.94, 5.33), (6.51, 6.93), (10.69, 11.12),
    (12.87, 13.26), (14.78, 15.21), (18.43, 18.82), (20.24, 20.65), (21.91, 22.33),
)  # fmt: skip
CATALOGUE = {
    "leg": ("cmu/CMU_13_29.bvh", 22.9, 24.75),
    "kick": ("bandai-namco/dataset-1_kick_normal_001.bvh", 1.2, 3.4),
    "balance": ("cmu/05_14.bvh", 4.0, 5.3),
    "squat-and-scoop": ("cmu-iclone/002_06.bvh", None, None),
    "windmill": ("cmu/CMU_13_29.bvh", 16.0, 22.0),
}


def _map(mocap_dir, f, a=None, b=None):
    return map_capture(mocap_dir / f, start=a, end=b, options=MappingOptions(sole_parallel=True))


def test_the_ten_jumps_are_ten_flights(mocap_dir):
    m = _map(mocap_dir, "cmu/01_01.bvh")
    c = contact_schedule(m.skeleton, m.fps)
    t0 = m.meta["segment"]["first_frame_s"]
    got = [(p.start + t0, p.end + t0) for p in c.flight]
    assert len(got) == len(JUMPS)
    for (a, b), (x, y) in zip(got, JUMPS, strict=True):
        assert abs(a - x) < 0.1 and abs(b - y) < 0.1, (a, b, x, y)
    assert all(0.2 < p.peak < 0.4 for p in c.flight)  # feet 0.24-0.36 m up
    assert c.walks  # ten jumps of 0.5 m forward travel 3 m


def test_a_walk_walks_and_the_catalogue_neither_walks_nor_flies(mocap_dir):
    walk = _map(mocap_dir, "bandai-namco/dataset-1_walk_normal_001.bvh")
    c = contact_schedule(walk.skeleton, walk.fps)
    assert c.walks and c.travel > 7.0 and c.steps >= 8 and not c.flight
    problems, segment = feasibility(c, walk.duration)
    assert len(problems) == 1 and "travels" in problems[0] and segment is None
    for name, seg in CATALOGUE.items():
        m = _map(mocap_dir, *seg)
        c = contact_schedule(m.skeleton, m.fps)
        assert not c.flight and not c.walks, (name, c.flight, c.travel, c.steps)
        assert feasibility(c, m.duration) == ([], None) or name == "kick"  # the kick spins (the test below)
    kick = contact_schedule(*(lambda m: (m.skeleton, m.fps))(_map(mocap_dir, *CATALOGUE["kick"])))
    assert not kick.lifts["left"] and len(kick.lifts["right"]) == 1 and kick.lifts["right"][0].peak > 0.6


def test_tracker_jitter_is_no_lift():
    rng = np.random.default_rng(0)
    skel = np.zeros((200, 15, 3))
    skel[:, [9, 12], 2] = 0.9  # hips
    skel[:, 9, 1], skel[:, 12, 1] = 0.1, -0.1
    skel[:, 11, 1], skel[:, 14, 1] = 0.1, -0.1
    skel[:, [11, 14], 2] = 0.08 + rng.normal(0, 0.02, (200, 2))  # Kinect-like jitter of the ankles, 2 cm
    skel[50, 11, 2] += 0.3  # a one-frame pop
    c = contact_schedule(skel, 50.0)
    assert not c.lifts["left"] and not c.lifts["right"] and not c.flight and not c.walks


def test_a_jump_is_never_a_plain_success_and_optimize_says_so_first(mocap_dir):
    m = _map(mocap_dir, "cmu/01_01.bvh", 1.5, 2.6)
    v = assess(m, {"captured": m.angles}, engine=ReplayEngine(nthread=1), criteria=SuccessCriteria(margin_replays=0))
    assert v.reference.flight and all(not x.success for x in v.verdicts.values())
    for x in v.verdicts.values():
        assert any(r.startswith("flight ") and "not reproduced: the feet stayed on the floor" in r for r in x.reasons)
    lines = feasibility_notes(m)
    assert any("flight 1.8" in line and "cannot jump" in line for line in lines), lines
    assert any("never a plain success" in line for line in lines)
    kick = _map(mocap_dir, *CATALOGUE["kick"])
    assert not any("never a plain success" in line for line in feasibility_notes(kick))  # no flight, no walk


def test_a_capture_that_spins_on_its_feet_is_said_before_the_search(mocap_dir):
    """The catalogue kick (Bandai 1.2-3.4 s) turns a full circle on its left foot in about 1 s: its hips' heading ranges
    over 364 deg. The note says the turn, when, and the Nao's HipYawPitch reach; the side lean (its trunk twists 108 deg
    over both feet) and a skeleton standing still say nothing; one turning 360 deg in place is a spin."""
    kick = _map(mocap_dir, *CATALOGUE["kick"])
    c = contact_schedule(kick.skeleton, kick.fps)
    assert (
        c.spins and np.degrees(c.turn) == pytest.approx(364, abs=10) and c.as_dict()["turn_span"] == list(c.turn_span)
    )
    lines = feasibility_notes(kick)
    assert any(
        line.startswith("note: the robot cannot reproduce this: turns 36") and "HipYawPitch" in line for line in lines
    )
    assert "(1.6" in lines[0] and lines[-1].startswith("note: feasible segment: --start 2.5"), lines
    side = _map(mocap_dir, "cmu/CMU_13_29.bvh", 4.4, 6.4)
    assert not contact_schedule(side.skeleton, side.fps).spins
    still = np.zeros((100, 15, 3))
    still[:, 9, 1], still[:, 12, 1] = 0.1, -0.1  # hips 20 cm apart
    assert not contact_schedule(still, 50.0).spins and contact_schedule(still, 50.0).turn == 0.0
    a = np.linspace(0.0, 2 * np.pi, 100)
    turning = still.copy()
    turning[:, 9, :2] = np.column_stack([-0.1 * np.sin(a), 0.1 * np.cos(a)])
    turning[:, 12, :2] = -turning[:, 9, :2]
    c = contact_schedule(turning, 50.0)
    assert c.spins and np.degrees(c.turn) == pytest.approx(360, abs=1)
    assert any("turns 360 deg" in p for p in feasibility(c, 2.0)[0])


@pytest.mark.parametrize("frames", [2, 3, 6])
def test_short_motions_have_a_schedule(frames):
    c = contact_schedule(np.zeros((frames, 15, 3)), 50.0)
    assert c.lifted.shape == (frames, 2) and not c.flight and c.travel == 0.0


def test_joint_limits_the_robot_lacks_are_said_with_their_frames_and_a_feasible_segment(mocap_dir):
    """Issue 21 part 5: the arabesque asks 27 deg of hip extension beyond LHipPitch's range while the leg is up behind;
    the note names the joint, the excursion and the frames (capture clock), and the segment after them. The leg lift's
    clamps (elbows only) and the side twist's hips (10 deg, under the 15 deg bound) say nothing."""
    arabesque = _map(mocap_dir, *CATALOGUE["balance"])
    ((joint, excursion, spans),) = joint_limit_excursions(arabesque)
    assert joint == "LHipPitch" and np.degrees(excursion) == pytest.approx(26.6, abs=0.5)
    assert spans[0][0] == pytest.approx(0.14, abs=0.03) and spans[-1][1] == pytest.approx(0.58, abs=0.03)
    lines = feasibility_notes(arabesque)
    assert "LHipPitch beyond the robot's range by up to 27 deg (4.14-4.58 s)" in lines[0], lines
    assert lines[1] == "note: feasible segment: --start 4.58 --end 5.30"
    assert not any("never a plain success" in line for line in lines)  # a limit is said; the test judges the motion
    assert feasibility_notes(_map(mocap_dir, *CATALOGUE["leg"])) == []
    side = _map(mocap_dir, "cmu/CMU_13_29.bvh", 4.4, 6.4)
    assert 0 < side.meta["mapping"]["clamp"]["LHipPitch"]["max_excursion_deg"] < np.degrees(JOINT_LIMIT_NOTE)
    assert joint_limit_excursions(side) == [] and feasibility_notes(side) == []
