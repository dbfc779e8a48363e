"""Robust, not only standing: the success test with its margin on the catalogue's leg, kick and balance.

For each motion and seed, side by side in one run:

* ``ours`` (every candidate judged in 8 worlds: the nominal one and 7 perturbed by the real-robot
  sizes of :class:`sim.perturb.PerturbationConfig`) and ``ours-nominal`` (one nominal replay per
  candidate, the method until 2026-12-19), CMA-ES, sigmoid N = 8, population 50, sigma0 0.06, each
  motion's catalogue budget (``examples/paper-tables.toml``);
* after every generation that improves the best motion (and does not fall), the success test
  (:func:`optim.success.assess`): one nominal replay first, then, if that passes, the margin test
  (50 perturbed replays, criterion 4). The run stops at its first result that passes the whole test
  (the time to success, the test's replays included), else at its budget;
* the stopped result is replayed in **100** other perturbed worlds (a seed no run or verdict uses):
  the share that stands, and the share that stands and keeps the motion;
* the baselines (the captured motion, stand-still, hold-frame-0, the least-squares fit) are judged by
  the same test, margin included, first: a success means nothing if they pass; for a method with gyro
  feedback (``ours-feedback``) also with the law its runs start from, so the law alone is a baseline.

Run: ``python bench/robust.py [--motions leg,kick,balance] [--seeds 10] [--first-seed 1] [--methods ours,ours-nominal]``.
Prints one line per run and a table per method; the figures of 2026-12-19 are in ``docs/results/robust.md``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from nao_workbench.optim.experiments.grid import load_grid, load_motions  # noqa: E402
from nao_workbench.optim.methods import apply_method, get_method  # noqa: E402
from nao_workbench.optim.run import OptimizationRun, RunConfig  # noqa: E402
from nao_workbench.optim.success import SuccessCriteria, assess  # noqa: E402
from nao_workbench.sim.motion import Motion  # noqa: E402
from nao_workbench.sim.perturb import PerturbedReplayEngine  # noqa: E402

CATALOGUE = Path(__file__).resolve().parents[1] / "examples" / "paper-tables.toml"
HELD_OUT = SuccessCriteria(margin_replays=100, margin_seed=777)
"""The 100-world check of a result: another seed than the verdict's (20261219) and the runs' own."""


def catalogue(names: list[str]) -> dict[str, tuple[Motion, int]]:
    spec = load_grid(CATALOGUE)
    loaded = load_motions(spec, sole_parallel=get_method("ours").sole_parallel)
    return {e.name: (m, e.evals or spec.budget_evals or 3000) for e, m, _ in loaded if e.name in names}


def run_once(
    motion: Motion, method: str, seed: int, budget: int, engine: PerturbedReplayEngine, config: RunConfig | None = None
) -> dict:
    """One run stopped at its first success (see the module docstring); ``config`` replaces the settings built from
    ``method``, ``seed`` and ``budget`` (the command line's, :meth:`optim.request.RunRequest.config`)."""
    config = config or apply_method(
        RunConfig(basis="sigmoid", num_params=8, algorithm="cmaes", budget_evals=budget, seed=seed), method
    )
    config = replace(config, stop_at_success=True)  # the run checks each improved best (OptimizationRun._passes)
    run = OptimizationRun(motion, config, engine=engine)
    t0 = time.perf_counter()
    res = run.run()
    wall = time.perf_counter() - t0
    final = res.assessment["verdicts"]["result"]
    held = assess(
        motion,
        {"result": res.best_motion.angles},
        engine=engine,
        fit=run.problem.model.traces(),
        criteria=HELD_OUT,
        margin_for=("result",),
        feedback=res.best_motion.feedback,
    ).verdicts["result"]
    return {
        "method": method,
        "seed": seed,
        "t": None if run.first_success is None else run.first_success[1],
        "evals": None if run.first_success is None else run.first_success[0],
        "t1": None if run.first_nominal_success is None else run.first_nominal_success[1],
        "final_evals": res.evaluations,
        "grown_at": res.grown_at,
        "restarted_at": list(res.restarted_at),
        "wall": wall,
        "check_s": run.check_s,
        "success": bool(final["success"]),
        "margin": final["margin_share"],
        "held_pass": held.margin_share,
        "held_stand": held.standing_share,
        "joint": res.joint_error,
        "kept": final["kept_ratio"],
        "reasons": final["reasons"],
        "evals_per_s": res.evaluations / max(wall, 1e-9),
    }


def baselines(motion: Motion, engine: PerturbedReplayEngine, method: str) -> dict[str, tuple[bool, float]]:
    """The baselines judged by the success test, with the gyro law ``method``'s runs start from (if any)."""
    config = apply_method(RunConfig(budget_evals=50, seed=1), method)
    problem = OptimizationRun(motion, config, engine=engine).problem
    a = assess(
        motion, {"captured": motion.angles}, engine=engine, fit=problem.model.traces(), feedback=problem.feedback
    )
    return {k: (v.success, v.margin_share or 0.0) for k, v in a.verdicts.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--motions", default="leg,kick,balance")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--methods", default="ours,ours-nominal")
    args = ap.parse_args()
    names = args.motions.split(",")
    motions = catalogue(names)
    engine = PerturbedReplayEngine()
    print(
        f"{time.strftime('%Y-%m-%d %H:%M')}, {engine.workers} worker threads; margin test: 50 worlds, seed 20261219;"
        f" held-out check: 100 worlds, seed 777",
        flush=True,
    )
    rows: dict[tuple[str, str], list[dict]] = {}
    for name in names:
        motion, budget = motions[name]
        for method in dict.fromkeys(
            ("ours" if get_method(m).feedback == "off" else m) for m in args.methods.split(",")
        ):
            b = baselines(motion, engine, method)
            print(
                f"{name}: baselines (success, margin){'' if method == 'ours' else ' with ' + method + ' feedback'}: "
                + ", ".join(f"{k} {'yes' if s else 'no'} {m:.0%}" for k, (s, m) in b.items()),
                flush=True,
            )
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            for method in args.methods.split(","):
                r = run_once(motion, method, seed, budget, engine)
                rows.setdefault((name, method), []).append(r)
                t = "-" if r["t"] is None else f"{r['t']:.1f} s / {r['evals']} evals"
                t += "" if r["t1"] is None else f" (one-replay success {r['t1']:.1f} s)"
                print(
                    f"  {name} {method:13s} seed {seed:2d}: success {'yes' if r['success'] else 'no '} margin "
                    f"{r['margin']:.0%}, 100 other worlds: pass {r['held_pass']:.0%} stand {r['held_stand']:.0%};"
                    f" first success {t}; {r['final_evals']} evals in {r['wall']:.1f} s ({r['evals_per_s']:.0f}/s)"
                    f"{'' if r['success'] else ' - ' + '; '.join(r['reasons'])}",
                    flush=True,
                )
    print(
        "\n| motion | method | runs | success (margin) | mean margin | 100 other worlds: pass / stand (min) |"
        " median time to first success | median time to first one-replay success | evals/s |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for (name, method), rs in rows.items():
        times = [r["t"] for r in rs if r["t"] is not None]
        med = f"{statistics.median(times):.1f} s ({len(times)} of {len(rs)})" if times else "-"
        ones = [r["t1"] for r in rs if r["t1"] is not None]
        med1 = f"{statistics.median(ones):.1f} s ({len(ones)} of {len(rs)})" if ones else "-"
        wins = [r for r in rs if r["success"]]
        held = f"{statistics.mean(r['held_pass'] for r in rs):.0%} / {statistics.mean(r['held_stand'] for r in rs):.0%}"
        if wins:
            held += f" (successes' min pass {min(r['held_pass'] for r in wins):.0%})"
        print(
            f"| {name} | {method} | {len(rs)} | {len(wins)}/{len(rs)} | {statistics.mean(r['margin'] for r in rs):.0%} |"
            f" {held} | {med} | {med1} | {statistics.mean(r['evals_per_s'] for r in rs):.0f} |"
        )


if __name__ == "__main__":
    main()
