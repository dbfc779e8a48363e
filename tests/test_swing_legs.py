"""The method follows the capture's contact schedule: which leg joints the search leaves as captured, and when."""

from __future__ import annotations

import numpy as np
import pytest

from nao_workbench.mapping.retarget import MappingOptions, map_capture
from nao_workbench.optim.basis import BasisSpec
from nao_workbench.optim.methods import apply_method
from nao_workbench.optim.problem import StabilisationProblem
from nao_workbench.optim.run import OptimizationRun, RunConfig
from nao_workbench.optim.swing_legs import SWING_RAMP, swing_legs
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.joints import JOINT_NAMES, LEG_JOINTS
from nao_workbench.sim.metrics import reference_features

SEGMENTS = {  # examples/catalogue.toml
    "leg": ("cmu/CMU_13_29.bvh", 22.9, 24.75),
    "knees": ("cmu/CMU_13_29.bvh", 22.9, 26.2),
    "windmill": ("cmu/CMU_13_29.bvh", 16.0, 19.0),
    "squat-scoop": ("cmu-iclone/002_06.bvh", 0.5, 3.5),
    "balance": ("cmu/05_14.bvh", 4.0, 5.3),
}


@pytest.fixture(scope="module")
def motions(mocap_dir):
    return {
        k: map_capture(mocap_dir / f, start=a, end=b, options=MappingOptions(sole_parallel=True))
        for k, (f, a, b) in SEGMENTS.items()
    }


def test_one_swinging_foot_keeps_that_legs_hip_and_knee_out_of_the_search(motions):
    for name, prefix in (("leg", "R"), ("balance", "L")):
        s = swing_legs(motions[name])
        assert s.kept == (prefix + "HipPitch", prefix + "HipRoll", prefix + "KneePitch"), name
        assert s.weights is None and s.phased == ()


def test_planted_feet_are_searched_where_the_torso_frame_rule_kept_one(motions):
    """The windmill's deep bend and the squat-and-scoop raise an ankle in the torso frame (the old rule kept that
    planted leg as captured); neither foot leaves the floor, so every leg joint is searched."""
    for name in ("windmill", "squat-scoop"):
        assert reference_features(motions[name]).moving_leg is not None, name  # what the old rule went by
        s = swing_legs(motions[name])
        assert s.legs == () and s.kept == () and s.weights is None, name


def test_both_feet_in_turn_search_each_leg_while_it_stands(motions):
    m = motions["knees"]
    s = swing_legs(m)
    assert s.legs == ("left", "right") and s.kept == () and len(s.phased) == 6
    assert s.weights is not None and s.weights.shape == m.angles.shape
    t = np.arange(m.num_frames) / m.fps
    right, left = (0.64, 1.66), (2.00, 3.02)  # the catalogue's lifted phases (s from the segment start)
    r, lft = JOINT_NAMES.index("RKneePitch"), JOINT_NAMES.index("LHipPitch")
    inside_r = (t > right[0] + 0.05) & (t < right[1] - 0.05)
    inside_l = (t > left[0] + 0.05) & (t < left[1] - 0.05)
    assert np.all(s.weights[inside_r, r] == 0.0) and np.all(s.weights[inside_r, lft] == 1.0)
    assert np.all(s.weights[inside_l, lft] == 0.0) and np.all(s.weights[inside_l, r] == 1.0)
    far = (t < right[0] - SWING_RAMP - 0.05) | ((t > right[1] + SWING_RAMP + 0.05) & (t < left[0] - SWING_RAMP - 0.05))
    assert far.sum() > 10 and np.all(s.weights[far][:, [r, lft]] == 1.0)  # double support: both searched
    others = [i for i, n in enumerate(JOINT_NAMES) if n not in s.phased]
    assert np.all(s.weights[:, others] == 1.0)
    ramp = s.weights[:, r][(t > right[1]) & (t < right[1] + SWING_RAMP)]
    assert np.all(np.diff(ramp) >= 0) and 0 < ramp[len(ramp) // 2] < 1  # fades back in


def test_a_weighted_correction_commands_the_capture_where_its_weight_is_zero(motions):
    m = motions["knees"]
    w = swing_legs(m).weights
    spec = BasisSpec("sigmoid", 8)
    plain = StabilisationProblem(m, spec, residual=True, command_lead=0.08)
    weighted = StabilisationProblem(m, spec, residual=True, command_lead=0.08, correction_weights=w)
    x = weighted.x0() + np.random.default_rng(3).normal(0.0, 0.1, weighted.dim)
    a, b = plain.traces(x[None])[0], weighted.traces(x[None])[0]
    led = weighted.commanded_reference
    lw = weighted._weights
    assert lw is not None
    zero, one = lw == 0.0, lw == 1.0
    assert zero.sum() > 100 and np.allclose(b[zero], led[zero]) and not np.allclose(a[zero], led[zero])
    assert np.allclose(b[one], a[one])
    assert np.allclose(weighted.traces(weighted.x0()[None])[0], led)  # the start is the led capture, as before
    j = JOINT_NAMES.index("RKneePitch")
    assert np.argmin(lw[:, j]) < np.argmin(w[:, j])  # the weights run ahead with the commands


def test_weights_need_a_residual_search_and_the_motions_shape(motions):
    m = motions["knees"]
    w = swing_legs(m).weights
    assert w is not None
    with pytest.raises(WorkbenchError, match="need residual"):
        StabilisationProblem(m, BasisSpec("sigmoid", 8), correction_weights=w)
    with pytest.raises(WorkbenchError, match="shares within 0..1"):
        StabilisationProblem(m, BasisSpec("sigmoid", 8), residual=True, correction_weights=w[:-1])
    with pytest.raises(WorkbenchError, match="shares within 0..1"):
        StabilisationProblem(m, BasisSpec("sigmoid", 8), residual=True, correction_weights=2 * w)


def test_ours_searches_every_leg_joint_of_the_knee_raises_phase_by_phase(motions):
    run = OptimizationRun(motions["knees"], apply_method(RunConfig(budget_evals=50, seed=1), "ours-nominal"))
    assert run.problem.joints == LEG_JOINTS and run.problem._weights is not None
    lift = apply_method(RunConfig(budget_evals=50, seed=1), "ours-nominal")
    leg = OptimizationRun(motions["leg"], lift).problem
    assert "RKneePitch" not in leg.joints and len(leg.joints) == 9 and leg._weights is None


def test_a_motion_without_a_skeleton_keeps_the_torso_frame_rule(motions):
    m = motions["leg"]
    bare = type(m)(m.angles, m.fps, name="bare", torso=m.torso)
    s = swing_legs(bare)
    assert s.legs == ("right",) and "torso frame" in s.reason
