"""A run ends at its first result that passes the whole success test; ``--full-budget`` spends the budget."""

from __future__ import annotations

from dataclasses import replace

import pytest


@pytest.mark.slow
@pytest.mark.needs_shared
def test_a_run_ends_at_its_first_success_and_the_full_budget_spends_it(leg_lift, tmp_path):
    """The paper's leg lift (the catalogue's ``leg``, seed 1) passes the test within its first generations: the run
    ends there, unstopped, with the success it was stopped for; asked for the whole budget, the same run spends it
    and records when it first passed."""
    from nao_workbench.optim.request import RunRequest, parse_command_line
    from nao_workbench.optim.run import OptimizationRun
    from nao_workbench.optim.store import RunStore

    m = leg_lift
    cfg = RunRequest("x.bvh", budget_evals=300, seed=1).config()
    assert cfg.stop_at_success
    run = OptimizationRun(m, cfg)
    res = run.run()
    assert run.first_success is not None and run.first_nominal_success is not None
    assert res.evaluations == run.first_success[0] < 300
    assert res.success and not res.stopped
    assert run.first_nominal_success[0] <= run.first_success[0] and run.check_s > 0
    store = RunStore(tmp_path / "runs")
    rid = store.create_run(m, cfg)
    store.finish_run(rid, res)
    rec = store.get_run(rid)
    assert rec.status == "finished" and rec.config.stop_at_success

    full = parse_command_line(["x.bvh", "--budget", "150", "--seed", "1", "--full-budget"])
    assert full.full_budget and "--full-budget" in full.argv()
    whole = OptimizationRun(m, replace(full.config(), budget_evals=150))
    res = whole.run()
    assert res.evaluations == 150 and not res.stopped and not res.ended_at_success
    # it still tests its improving bests while its worlds may grow, until the first success, and judges its final best
    assert whole.first_success is not None and whole.first_success[0] < 150
    assert res.success is not None and res.assessment["verdicts"]["result"]["margin_replays"] == 50


def test_a_stored_run_from_before_the_setting_spent_its_whole_budget():
    from nao_workbench.optim.request import RunRequest
    from nao_workbench.optim.run import RunConfig, RunConfigError

    stored = RunRequest("demo:kick").config().to_dict()
    assert stored["stop_at_success"]
    del stored["stop_at_success"]
    assert not RunConfig.from_dict(stored).stop_at_success
    with pytest.raises(RunConfigError, match="stop_at_success must be true or false"):
        RunConfig(stop_at_success="yes")  # type: ignore[arg-type]


@pytest.mark.slow
@pytest.mark.needs_shared
def test_a_start_that_passes_ends_the_run_before_its_first_generation(mocap_dir, tmp_path):
    """The paper's side lean (the catalogue's ``side``) needs no stabilising: its led capture, the start of the search,
    passes the whole test, so the run ends there at 0 evaluations with it as the result (it spent 950 evaluations,
    68 s, on seed 2 when only an improved best was tested), and the store keeps such a run."""
    import numpy as np

    from nao_workbench.mapping.retarget import MappingOptions, map_capture
    from nao_workbench.optim.request import RunRequest
    from nao_workbench.optim.run import OptimizationRun
    from nao_workbench.optim.store import RunStore

    m = map_capture(mocap_dir / "cmu/CMU_13_29.bvh", start=4.4, end=6.4, options=MappingOptions(sole_parallel=True))
    cfg = RunRequest("x.bvh", seed=2).config()
    run = OptimizationRun(m, cfg)
    res = run.run()
    assert res.ended_at_success and res.success and res.evaluations == 0 and run.first_success[0] == 0
    assert np.array_equal(res.best_params, run.problem.x0()) and res.history == ()
    assert res.assessment["verdicts"]["result"]["margin_share"] >= 0.96
    store = RunStore(tmp_path / "runs")
    rid = store.create_run(m, cfg)
    store.finish_run(rid, res)
    assert store.get_run(rid).status == "finished" and store.generations(rid) == []
