"""The ranges' fitness charge: nothing for a replay that keeps each moving joint's range, a shrunken range costs."""

from __future__ import annotations

import numpy as np
import pytest
from replay_rows import replay_of

from nao_workbench.sim.joints import NUM_JOINTS, joint_index
from nao_workbench.sim.range_fitness import RangeCharge


def _angles(angles: np.ndarray):
    B, F, _ = angles.shape
    return replay_of(np.concatenate([np.zeros((B, F, 7)), angles], axis=2))


def test_a_kept_range_costs_nothing_and_a_shrunken_one_costs():
    t = np.linspace(0.0, np.pi, 60)
    swing = 0.8 * np.sin(t)  # the captured knee: 0.8 rad of range
    full = np.zeros((60, NUM_JOINTS))
    k, a = joint_index("RKneePitch"), joint_index("RAnklePitch")
    full[:, k], full[:, a] = swing, -swing
    half, frozen, most = full.copy(), full.copy(), full.copy()
    half[:, k] *= 0.5
    frozen[:, k] = 0.0
    most[:, k] *= 0.8  # above the charge's free share (0.75)
    ranges = {"RKneePitch": float(np.ptp(swing)), "RAnklePitch": float(np.ptp(swing))}
    c = RangeCharge().charges(_angles(np.stack([full, half, frozen, most])), ranges)
    np.testing.assert_allclose(c, [0.0, (0.25 / 0.75) ** 2, 1.0, 0.0], atol=1e-9)
    frozen[:, a] = 0.0  # ankles are not judged by the success test: not charged either
    assert RangeCharge().charges(_angles(frozen[None]), ranges)[0] == pytest.approx(1.0)
    assert RangeCharge(weight=0.0).charges(_angles(frozen[None]), ranges)[0] == 0.0
    assert RangeCharge().charges(_angles(frozen[None]), {})[0] == 0.0


def test_bad_settings_name_the_field():
    with pytest.raises(ValueError, match="RangeCharge.range_share must be within"):
        RangeCharge(range_share=0.0)
    with pytest.raises(ValueError, match="RangeCharge.weight must be a finite number"):
        RangeCharge(weight=float("inf"))


def test_the_problem_charges_a_frozen_leg_and_not_the_capture(mocap_dir):
    """On the retiré (CMU 05_14), the problem with the charge knows the capture's moving leg joints; the captured
    traces cost the same with and without it (they keep every range), the legs frozen at frame 0 cost more."""
    from nao_workbench.mapping.retarget import MappingOptions, map_capture
    from nao_workbench.optim.basis import BasisSpec
    from nao_workbench.optim.problem import StabilisationProblem
    from nao_workbench.sim.joints import LEG_JOINTS

    m = map_capture(mocap_dir / "cmu/05_14.bvh", start=2.3, end=3.4, options=MappingOptions(sole_parallel=True))
    spec = BasisSpec("sigmoid", 8)
    plain = StabilisationProblem(m, spec)
    charged = StabilisationProblem(m, spec, engine=plain.engine, range_charge=RangeCharge())
    assert "RKneePitch" in charged._moving_ranges and all(r > np.deg2rad(20) for r in charged._moving_ranges.values())
    assert charged._lean_peak > np.deg2rad(10)  # the dancer leans: her lean is charged too
    captured = np.asarray(m.angles)
    frozen = captured.copy()
    legs = [joint_index(j) for j in LEG_JOINTS]
    frozen[:, legs] = captured[0, legs]
    a, b = plain.evaluate_targets(np.stack([captured, frozen])), charged.evaluate_targets(np.stack([captured, frozen]))
    extra = b.terms.total - a.terms.total
    assert extra[0] < 0.01 * RangeCharge().weight * len(charged._moving_ranges)
    assert extra[1] > 0.5 * RangeCharge().weight * len(charged._moving_ranges), extra


def test_ours_charges_the_ranges_and_a_run_stored_before_reads_as_ours_no_ranges(mocap_dir):
    from dataclasses import replace

    from nao_workbench.mapping.retarget import MappingOptions, map_capture
    from nao_workbench.optim.methods import apply_method
    from nao_workbench.optim.run import OptimizationRun, RunConfig, RunConfigError

    m = map_capture(mocap_dir / "cmu/05_14.bvh", start=2.3, end=3.4, options=MappingOptions(sole_parallel=True))
    ours = RunConfig(budget_evals=50, seed=1)
    assert ours.method() == "ours" and ours.range_charge and ours.elitist
    problem = OptimizationRun(m, replace(ours, robust_replays=0)).problem
    assert problem.range_charge is not None and problem._moving_ranges
    assert problem.foot_charge is not None and problem.foot_charge.lift_weight == 1.0
    before = apply_method(ours, "ours-no-ranges")
    assert (
        not before.range_charge and OptimizationRun(m, replace(before, robust_replays=0)).problem.range_charge is None
    )
    stored = before.to_dict()
    del stored["range_charge"], stored["lift_weight"], stored["elitist"]  # a record written before the settings
    assert RunConfig.from_dict(stored).method() == "ours-no-ranges"
    with pytest.raises(RunConfigError, match="lift_weight must be within 0..100"):
        RunConfig(lift_weight=-1.0)
    with pytest.raises(RunConfigError, match="range_charge must be true or false"):
        RunConfig(range_charge=1)  # type: ignore[arg-type]


def test_a_lean_kept_costs_nothing_and_one_left_out_costs():
    """A capture leaning 30 deg: a replay leaning as much costs nothing, one upright costs the whole weight, one at a
    third of the lean costs ((0.6 - 1/3) / 0.6)^2; a capture leaning under 10 deg has no lean charged."""
    F, lean = 40, np.deg2rad(30.0)
    r = _angles(np.zeros((3, F, NUM_JOINTS)))
    r.torso_rpy[0, 10:20, 1] = lean  # pitched forward as far as captured, for a quarter of the motion
    r.torso_rpy[2, 10:20, 0] = lean / 3  # rolled a third as far
    c = RangeCharge().charges(r, {}, lean_peak=lean)
    np.testing.assert_allclose(c, [0.0, 1.0, ((0.6 - 1 / 3) / 0.6) ** 2], atol=1e-9)
    assert not RangeCharge().charges(r, {}, lean_peak=np.deg2rad(9.0)).any()
    assert not RangeCharge(lean_share=0.0).charges(r, {}, lean_peak=lean).any()
    with pytest.raises(ValueError, match=r"RangeCharge.lean_share must be within \[0, 1\]"):
        RangeCharge(lean_share=1.5)


def test_ours_keeps_the_best_candidate_in_cma_es_population():
    """``elitist`` turns pycma's CMA_elitist on for CMA-ES (the user's own pycma setting wins); PSO and xNES get the
    options as given; a record stored before the setting reads as not elitist."""
    from nao_workbench.optim.methods import apply_method
    from nao_workbench.optim.optimizers import make_optimizer
    from nao_workbench.optim.run import RunConfig, optimizer_options

    cfg = RunConfig(budget_evals=50)
    assert cfg.elitist and optimizer_options(cfg) == {"pycma_options": {"CMA_elitist": True}}
    es = make_optimizer("cmaes", np.zeros(4), 0.06, popsize=8, **optimizer_options(cfg)).es  # type: ignore[attr-defined]
    assert es.opts["CMA_elitist"] is True
    own = RunConfig(budget_evals=50, elitist=True, options={"pycma_options": {"CMA_elitist": "initial"}})
    assert optimizer_options(own) == {"pycma_options": {"CMA_elitist": "initial"}}
    assert optimizer_options(RunConfig(budget_evals=50, algorithm="pso", elitist=True)) == {}
    assert not apply_method(cfg, "ours-no-ranges").elitist
    stored = cfg.to_dict()
    del stored["elitist"]
    assert not RunConfig.from_dict(stored).elitist
