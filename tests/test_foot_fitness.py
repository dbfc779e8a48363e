"""The feet's fitness charge: nothing for the captured pose in the world, a slide, a rise or a lift left out costs."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from replay_rows import replay_of

from nao_workbench.mapping.retarget import MappingOptions, map_capture
from nao_workbench.optim.methods import apply_method
from nao_workbench.optim.run import OptimizationRun, RunConfig
from nao_workbench.optim.success import capture_pelvis
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.foot_fitness import FootCharge
from nao_workbench.sim.metrics import reference_features, reference_world_qpos


@pytest.fixture(scope="module")
def retire(mocap_dir):
    m = map_capture(mocap_dir / "cmu/05_14.bvh", start=2.3, end=3.4, options=MappingOptions(sole_parallel=True))
    pelvis = capture_pelvis(m)
    return m, reference_world_qpos(m, pelvis=pelvis), reference_features(m, pelvis=pelvis).feet


def test_the_captured_pose_costs_nothing_and_each_departure_costs(retire):
    m, q, phases = retire
    assert [p.lifted for p in phases].count(True) == 1 and any(not p.lifted for p in phases)
    lifted = next(p for p in phases if p.lifted)
    assert lifted.foot == "right" and lifted.height > 0.05  # the retiré's right foot, robot scale
    slid, risen, low = q.copy(), q.copy(), q.copy()
    T = q.shape[0]
    slid[:, 0] += np.linspace(0.0, 0.12, T)  # the whole robot drifts 12 cm: the planted left sole slides
    risen[:, 2] += 0.04 * np.sin(np.linspace(0.0, np.pi, T))  # and 4 cm up: both soles rise
    legs = slice(7 + 10, 7 + 22)
    low[:, legs] = q[0, legs]  # the legs frozen at frame 0: the right foot never lifts
    charge = FootCharge().charges(replay_of(np.stack([q, slid, risen, low])), phases)
    assert charge[0] < 1e-6
    assert charge[1] > 0.1 and charge[2] > 0.1 and charge[3] > 0.05, charge
    # each part alone: the slide is charged once it passes its free allowance, the rise likewise
    small = q.copy()
    small[:, 0] += np.linspace(0.0, 0.005, T)
    assert FootCharge().charges(replay_of(small[None]), phases)[0] < 1e-6
    assert FootCharge(weight=0.0).charges(replay_of(slid[None]), phases)[0] == 0.0
    # the lifted phase and the planted ones have their own weights
    lift_only = FootCharge(weight=0.0).charges(replay_of(low[None]), phases)[0]
    planted_only = FootCharge(lift_weight=0.0).charges(replay_of(low[None]), phases)[0]
    assert lift_only > 0.0 and lift_only + planted_only == pytest.approx(charge[3])
    assert FootCharge(weight=0.0, lift_weight=1.0).charges(replay_of(low[None]), phases)[0] == pytest.approx(
        10 * lift_only
    )


def test_bad_settings_name_the_field():
    with pytest.raises(ValueError, match="FootCharge.slide_bound must be > 0"):
        FootCharge(slide_bound=0.0)
    with pytest.raises(ValueError, match="FootCharge.weight must be a finite number"):
        FootCharge(weight=float("nan"))


def test_ours_charges_the_feet_and_a_run_stored_before_reads_as_ours_no_feet(retire):
    m = retire[0]
    cfg = apply_method(RunConfig(budget_evals=50, seed=1), "ours-nominal")
    assert not cfg.foot_charge and OptimizationRun(m, cfg).problem.foot_charge is None
    ours = RunConfig(budget_evals=50, seed=1)
    assert ours.foot_charge and ours.method() == "ours"
    problem = OptimizationRun(m, replace(ours, robust_replays=0)).problem
    assert problem.foot_charge is not None and len(problem._foot_phases) == len(retire[2])
    stored = apply_method(ours, "ours-no-feet").to_dict()
    for field in ("foot_charge", "lift_weight", "range_charge", "elitist"):
        stored.pop(field)  # a record written before the fields existed
    assert RunConfig.from_dict(stored).method() == "ours-no-feet"
    with pytest.raises(WorkbenchError, match="foot_charge must be true or false"):
        RunConfig(foot_charge="yes")  # type: ignore[arg-type]
