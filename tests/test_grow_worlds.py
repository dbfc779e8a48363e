"""A run whose best stands in its nominal replay and fails the margin judges every candidate in more worlds."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest


@pytest.mark.slow
@pytest.mark.needs_shared
def test_a_best_that_fails_the_margin_grows_the_worlds_once(leg_lift, monkeypatch):
    """The leg lift's first best that stands is taken as failing its margin: the run keeps its 8 worlds, adds 8 drawn
    anew (none of them the margin test's), judges its best again in the 16 and goes on from it, once."""
    from nao_workbench.optim.request import RunRequest
    from nao_workbench.optim.run import OptimizationRun
    from nao_workbench.optim.success import SuccessCriteria, margin_perturbations

    m = leg_lift
    cfg = replace(RunRequest("x.bvh", budget_evals=400, seed=1).config(), budget_evals=400)
    assert cfg.grow_worlds == 16 and cfg.robust_replays == 8 and cfg.stop_at_success
    run = OptimizationRun(m, cfg)
    before = run.problem.perturbations
    assert before.size == 8
    real = OptimizationRun._passes_test
    calls: list[int] = []

    def first_fails_its_margin(self, x, t0, evals):
        calls.append(evals)
        if len(calls) == 1:
            return "fails the margin"
        return real(self, x, t0, evals)

    monkeypatch.setattr(OptimizationRun, "_passes_test", first_fails_its_margin)
    grown: list[tuple[int, float]] = []
    res = run.run(on_generation=lambda g: grown.append((g.evaluations, g.best)))
    after = run.problem.perturbations
    assert after.size == 16 and run.problem.replays == 16
    assert np.array_equal(after.friction[:8], before.friction[:8]) and np.array_equal(after.mass[:8], before.mass[:8])
    margin = margin_perturbations(SuccessCriteria(), m.num_frames, run.problem.engine.model.nbody)
    assert not np.isin(after.friction[8:], margin.friction).any()  # drawn anew, not the test's worlds
    assert not np.isin(after.friction[8:], before.friction).any()
    assert run.grown_at is not None and res.grown_at == run.grown_at[0] == calls[0]
    # the best is judged in the 16 worlds from then on: its error is its mean there, as every later candidate's
    again = run.problem.evaluate(res.best_params[None]).terms.total[0]
    assert res.best_error == pytest.approx(float(again), rel=1e-9)
    assert res.evaluations == 400 or (res.ended_at_success and res.success and len(calls) >= 2)
    # the sim time counts each evaluation's replays: 8 worlds before the growth, 16 after
    per_world = run.problem.episode_time / 16
    assert res.sim_time == pytest.approx(per_world * (8 * calls[0] + 16 * (res.evaluations - calls[0])))


def test_the_worlds_grow_only_when_set_and_fewer():
    from nao_workbench.optim.methods import get_method
    from nao_workbench.optim.run import RunConfig, RunConfigError

    assert get_method("ours").grow_worlds == 16 and get_method("ours-fixed-worlds").grow_worlds == 0
    stored = RunConfig().to_dict()
    del stored["grow_worlds"], stored["restart_after"]  # a record of the method before the worlds grew reads as it ran
    assert RunConfig.from_dict(stored).method() == "ours-fixed-worlds"
    for bad in (-1, 65, True, 2.5):
        with pytest.raises(RunConfigError, match=r"grow_worlds must be an integer within 0\.\.64"):
            RunConfig(grow_worlds=bad)  # type: ignore[arg-type]
    # one nominal replay per candidate: nothing to grow, no error
    assert RunConfig(robust_replays=0).grow_worlds == 16
