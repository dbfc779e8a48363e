"""The success test's margin (criterion 4): fixed perturbed worlds, and a motion that stands once but not reliably fails."""

from __future__ import annotations

import numpy as np
import pytest
from export_samples import synthetic_motion

from nao_workbench.optim.run import OptimizationRun, RunConfig, robust_perturbations
from nao_workbench.optim.success import BASELINES, SuccessCriteria, assess, margin_perturbations, verdict_rows
from nao_workbench.sim.joints import joint_indices
from nao_workbench.sim.model import load_model
from nao_workbench.sim.motion import Motion
from nao_workbench.sim.perturb import PerturbationConfig
from nao_workbench.sim.rollout import ReplayEngine

NBODY = load_model().nbody
NOMINAL = SuccessCriteria(margin_replays=0)


def _tipping(amplitude: float) -> Motion:
    """The synthetic crouch with both ankles pitched ``amplitude`` rad forward over its second half."""
    m = synthetic_motion()
    a = m.angles.copy()
    ramp = np.clip((np.arange(m.num_frames) - 20) / 20, 0.0, 1.0)
    a[:, joint_indices(["LAnklePitch", "RAnklePitch"])] += amplitude * ramp[:, None]
    return m.with_angles(a, name="tipping crouch")


def test_the_margin_worlds_are_fixed_real_robot_sized_and_not_a_runs():
    crit = SuccessCriteria()
    a, b = margin_perturbations(crit, 100, NBODY), margin_perturbations(crit, 100, NBODY)
    assert a.size == crit.margin_replays == 50
    for name in ("friction", "mass", "joint_offset", "extra_delay", "push_force", "push_start", "noise_seed"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    sizes = PerturbationConfig()
    assert sizes.joint_offset == 0.01 and sizes.joint_noise == 0.0005 and sizes.mass == 0.05
    assert np.abs(a.joint_offset).max() <= sizes.joint_offset and np.all(np.abs(a.mass - 1) <= sizes.mass)
    np.testing.assert_array_equal(a.noise((10, 22)), b.noise((10, 22)))
    assert 0.0003 < a.noise((200, 22)).std() < 0.0007
    run = robust_perturbations(8, 100, NBODY, seed=1)
    assert (
        run.size == 8 and not np.isin(a.friction, run.friction).any()
    )  # a run never optimises in the verdict's worlds
    assert run.friction[0] == 1.0 and not run.noise((10, 22))[0].any()  # its first world is the nominal one
    other = robust_perturbations(8, 100, NBODY, seed=2)
    assert not np.array_equal(run.friction[1:], other.friction[1:])


@pytest.mark.slow
def test_a_motion_on_the_edge_of_a_fall_stands_once_and_fails_the_margin():
    engine = ReplayEngine()
    lo, hi = 0.0, 0.5
    for _ in range(2):  # two rounds of 16: the last amplitude that stands in the nominal world, within 2 mrad
        amps = np.linspace(lo, hi, 16)
        v = assess(
            synthetic_motion(),
            {str(i): _tipping(x).angles for i, x in enumerate(amps)},
            engine=engine,
            criteria=NOMINAL,
        ).verdicts
        first = next(i for i in range(16) if v[str(i)].fallen_extended)
        lo, hi = float(amps[first - 1]), float(amps[first])
    edge = _tipping(lo)
    once = assess(edge, {"edge": edge.angles}, engine=engine, criteria=NOMINAL).verdicts["edge"]
    assert not once.fallen_extended and once.margin_share is None
    v = assess(
        edge, {"edge": edge.angles, "crouch": _tipping(0.0).angles}, engine=engine, margin_for=("edge", "crouch")
    ).verdicts
    assert v["edge"].standing_share < 0.9 and not v["edge"].success
    assert any("perturbed replays" in r for r in v["edge"].reasons), v["edge"].reasons
    assert v["crouch"].standing_share == 1.0  # far from the edge, every world stands
    assert v["stand_still"].margin_share is None and v["stand_still"].margin_replays == 0  # not asked
    rows = {r["name"]: r for r in verdict_rows(assess(edge, {"edge": edge.angles}, engine=engine).as_dict())}
    assert rows["edge"]["margin_replays"] == 50 and rows["edge"]["margin_share"] == pytest.approx(
        v["edge"].margin_share
    )
    assert rows["stand_still"]["standing_share"] == 1.0 and rows["stand_still"]["margin_share"] == 0.0
    # a run's baselines get the margin only when they pass unperturbed: stand-still keeps none of the motion
    lean = assess(edge, {"edge": edge.angles}, engine=engine, margin_when_passing=BASELINES).verdicts
    assert lean["edge"].margin_share == pytest.approx(v["edge"].margin_share)  # the result's share is the same
    for name in ("stand_still", "hold_frame0"):  # no fit given
        measured = lean[name].margin_share is not None
        assert measured == all(c.kept for c in lean[name].checks if c.key != "margin"), name
    assert lean["stand_still"].margin_share is None and not lean["stand_still"].success


@pytest.mark.slow
def test_a_robust_run_judges_every_candidate_in_its_worlds():
    m = _tipping(0.0)
    engine = ReplayEngine(nthread=1)
    plain = OptimizationRun(m, RunConfig(num_params=4, budget_evals=8, popsize=8, robust_replays=0), engine=engine)
    robust = OptimizationRun(m, RunConfig(num_params=4, budget_evals=8, popsize=8, robust_replays=4), engine=engine)
    assert robust.problem.replays == 4 and plain.problem.replays == 1
    assert robust.problem.episode_time == pytest.approx(4 * plain.problem.episode_time)
    res = robust.run()
    assert res.evaluations == 8 and res.assessment["verdicts"]["result"]["margin_replays"] == 50
    assert res.assessment["verdicts"]["stand_still"]["margin_replays"] == 0  # fails unperturbed: not replayed there
    with pytest.raises(Exception, match="robust_replays must be an integer within 0..64"):
        RunConfig(budget_evals=8, robust_replays=65)
