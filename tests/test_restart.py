"""A search whose best candidate still falls in every one of its worlds after G generations starts again from its start."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.mark.needs_shared
def test_a_search_whose_best_falls_everywhere_starts_again_and_one_that_stands_does_not(leg_lift, monkeypatch):
    import nao_workbench.optim.run as run_module
    from nao_workbench.optim.run import OptimizationRun, RunConfig

    made: list[tuple[np.ndarray, float, int]] = []
    real = run_module.make_optimizer

    def spy(name, x0, sigma0, **kw):
        made.append((np.array(x0), float(sigma0), int(kw["seed"])))
        return real(name, x0, sigma0, **kw)

    monkeypatch.setattr(run_module, "make_optimizer", spy)
    # seed 3 of the leg lift: the captured start and its first candidates fall in all 8 worlds
    cfg = RunConfig(budget_evals=12, popsize=4, seed=3, restart_after=1)
    run = OptimizationRun(leg_lift, cfg)
    start = run.problem.evaluate(run.problem.x0()[None]).terms
    assert start.fallen_share[0] == 1.0
    res = run.run()
    shares = [run.problem.evaluate(res.best_params[None]).terms.fallen_share[0]]
    assert shares == [1.0]  # the best still falls everywhere: the run restarted after each generation
    assert res.restarted_at == (4, 8) and [e for e, _ in run.restarted_at] == [4, 8] and res.evaluations == 12
    x0 = run.problem.x0()
    assert [seed for *_, seed in made] == [3, 1003, 2003]  # the first optimiser, then one per restart
    assert all(np.array_equal(x, x0) and sigma == cfg.sigma0 for x, sigma, _ in made)  # from the start, at sigma0
    # seed 2: a best that stands in some world in its first generation: never restarted
    made.clear()
    stands = OptimizationRun(leg_lift, RunConfig(budget_evals=12, popsize=4, seed=2, restart_after=1)).run()
    assert stands.restarted_at == () and len(made) == 1


def test_restart_after_is_checked_and_stored_records_read_without_it():
    from nao_workbench.optim.run import RunConfig, RunConfigError

    for bad in (-1, 1001, True, 2.5):
        with pytest.raises(RunConfigError, match=r"restart_after must be an integer within 0\.\.1000 generations"):
            RunConfig(restart_after=bad)  # type: ignore[arg-type]
    from nao_workbench.optim.methods import get_method

    assert RunConfig().restart_after == get_method("ours").restart_after == 15
    assert get_method("ours-no-restart").restart_after == 0 and RunConfig().method() == "ours"
    stored = RunConfig().to_dict()
    del stored["restart_after"]  # a record from before the restarts ran without them, and reads as that method
    assert RunConfig.from_dict(stored).restart_after == 0 and RunConfig.from_dict(stored).method() == "ours-no-restart"
