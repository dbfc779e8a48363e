"""Optimisation speed on the whole motions of ``examples/paper-motions.toml``, measured side by side:

1. ``speed``: wall seconds per 1000 evaluations of a 5 s motion (a reference figure).
2. ``success``: wall time and evaluations to the first *successful* result (:mod:`optim.success`:
   no fall through motion, hold and 2 s more; the motion kept) on the whole balance and kick
   motions, CMA-ES sigmoid N = 8, the ``ours`` method. The best motion so far is tested after every
   generation that improved it (the test's replays are counted in the wall time, and also reported
   apart). The captured motion and the baselines (stand-still, hold-frame-0, the least-squares fit)
   are judged by the same test first: a time to success means nothing if they pass. Goal (issue 15): <= 60 s on 2 cores (the paper: ~30 min on 4 cores for "mostly stable").
3. ``early-stop``: evaluations per second and the success share over seeds, with and without the
   early stop of fallen candidates (everything else the ``ours`` method), and with the old charge
   rule (:data:`EARLY_STOP_VARIANTS`), CMA-ES and PSO, balance and kick, the runs of one seed interleaved. Goal (issue 15): >= 1.5x evaluations per second with
   no loss in success.

Run: ``python bench/optimize.py [--parts speed,success,early-stop] [--seeds 5] [--budget 1500]``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench._common import squat_episodes as squat_motions  # noqa: E402
from nao_workbench.optim.experiments.grid import load_grid, load_motions  # noqa: E402
from nao_workbench.optim.methods import apply_method, get_method  # noqa: E402
from nao_workbench.optim.run import OptimizationRun, RunConfig  # noqa: E402
from nao_workbench.optim.success import assess  # noqa: E402
from nao_workbench.sim.motion import Motion  # noqa: E402
from nao_workbench.sim.rollout import ReplayEngine  # noqa: E402

CATALOGUE = Path(__file__).resolve().parents[1] / "examples" / "paper-tables.toml"


def whole_motions(method: str) -> dict[str, Motion]:
    spec = load_grid(CATALOGUE)
    return {e.name: m for e, m, _ in load_motions(spec, sole_parallel=get_method(method).sole_parallel)}


def speed(engine: ReplayEngine) -> None:
    five = Motion(squat_motions(1, 250, seed=5)[0], name="squat 5 s")
    run = OptimizationRun(
        five, apply_method(RunConfig(budget_evals=500, seed=1), "paper"), engine=engine
    )  # one replay per evaluation
    t0 = time.perf_counter()
    res = run.run()
    per_1000 = (time.perf_counter() - t0) / res.evaluations * 1000
    print(
        f"5 s motion (+0.5 s settle, +0.5 s hold): {per_1000:.1f} wall s per 1000 evaluations "
        f"({1000 * run.problem.episode_time / per_1000:.0f} simulated s per wall s), {os.cpu_count()} cores"
    )


def time_to_success(motion: Motion, config: RunConfig, engine: ReplayEngine) -> dict:
    """Run until the first generation whose best motion passes the success test (or the budget ends)."""
    run = OptimizationRun(motion, replace(config, stop_at_success=False), engine=engine)  # this bench's own test
    box: dict = {"checks": 0, "check_s": 0.0, "last": None}

    def watch(g) -> None:
        if "t" in box or g.best == box["last"] or g.best_fallen:
            return
        box["last"] = g.best
        t0 = time.perf_counter()
        _, best = run.best_so_far()
        v = assess(motion, {"result": best.angles}, engine=engine, fit=run.problem.model.traces()).verdicts["result"]
        box["checks"] += 1
        box["check_s"] += time.perf_counter() - t0
        if v.success:
            box["t"], box["evals"], box["kept"] = time.perf_counter() - box["t0"], g.evaluations, v.kept_ratio
            run.stop()

    box["t0"] = time.perf_counter()
    res = run.run(watch)
    return {**box, "final_evals": res.evaluations, "final_success": res.success}


EARLY_STOP_VARIANTS = ("on", "held", "off")
"""``on``: early stop with the lying-down charge (:data:`sim.fitness.FALLEN_TORSO_ERROR`, the ``ours``
method); ``held``: early stop charging the frozen state's own error (the rule before 2026-12-16,
kept here to show why it changed); ``off``: every candidate simulated to its end (the paper)."""


def early_stop_table(motions: dict[str, Motion], seeds: int, budget: int, engine: ReplayEngine) -> None:
    print(
        f"\nearly stop of fallen candidates ({seeds} seeds, {budget} evaluations, sigmoid N = 8, the 'ours' method"
        f" otherwise; success = the success test; load average {os.getloadavg()[0]:.1f})"
    )
    print(
        "on: stopped at the fall, the rest charged as lying down; held: stopped, charged the frozen state (old rule);"
        " off: simulated to the end"
    )
    print(f"{'motion':8s} {'algorithm':9s} {'early stop':10s} {'evals/s':>8s} {'success':>8s} {'mean best':>10s}")
    for name in ("balance", "kick"):
        for algo in ("cmaes", "pso"):
            stats: dict[str, list] = {v: [] for v in EARLY_STOP_VARIANTS}
            for seed in range(1, seeds + 1):
                for variant in EARLY_STOP_VARIANTS:  # one seed's runs side by side: the load is shared alike
                    cfg = replace(
                        apply_method(RunConfig(algorithm=algo, budget_evals=budget, seed=seed), "ours"),
                        early_stop=variant != "off",
                    )
                    run = OptimizationRun(motions[name], cfg, engine=engine)
                    if variant == "held":
                        run.problem.fallen_torso = None
                    t0 = time.perf_counter()
                    res = run.run()
                    stats[variant].append(
                        (res.evaluations / (time.perf_counter() - t0), bool(res.success), res.best_error)
                    )
            for variant in EARLY_STOP_VARIANTS:
                s = stats[variant]
                print(
                    f"{name:8s} {algo:9s} {variant:10s} {sum(x[0] for x in s) / len(s):8.1f}"
                    f" {sum(x[1] for x in s):4d}/{len(s):<3d} {sum(x[2] for x in s) / len(s):10.4f}"
                )
            on = sum(x[0] for x in stats["on"]) / seeds
            off = sum(x[0] for x in stats["off"]) / seeds
            print(f"{'':8s} {algo:9s} ratio on/off {on / off:.2f}x", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--parts", default="speed,success,early-stop")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--budget", type=int, default=1500, help="evaluations per run of the early-stop table")
    ap.add_argument("--success-budget", type=int, default=3000, help="evaluations at most per time-to-success run")
    args = ap.parse_args()
    parts = set(args.parts.split(","))
    engine = ReplayEngine()
    print(f"{time.strftime('%Y-%m-%d %H:%M')}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")
    if "speed" in parts:
        speed(engine)
    motions = whole_motions("ours") if parts & {"success", "early-stop"} else {}
    if "success" in parts:
        print("\ntime to the first successful result (CMA-ES sigmoid N = 8, 'ours'; goal <= 60 s)")
        for name in ("balance", "kick"):
            base = assess(motions[name], {"captured": motions[name].angles}, engine=engine).verdicts
            print(
                f"  {name:8s} baselines: "
                + ", ".join(
                    f"{k} {'passes' if v.success else 'fails'} ({'; '.join(v.reasons) or 'stands, motion kept'})"
                    for k, v in base.items()
                )
            )
            for seed in range(1, args.seeds + 1):
                cfg = apply_method(RunConfig(budget_evals=args.success_budget, seed=seed), "ours")
                r = time_to_success(motions[name], cfg, engine)
                if "t" in r:
                    print(
                        f"  {name:8s} seed {seed}: success after {r['t']:6.1f} s wall, {r['evals']} evaluations"
                        f" (kept ratio {r['kept']:.2f}; {r['checks']} success checks took {r['check_s']:.1f} s of it)"
                    )
                else:
                    print(f"  {name:8s} seed {seed}: no success within {r['final_evals']} evaluations")
    if "early-stop" in parts:
        early_stop_table(motions, args.seeds, args.budget, engine)


if __name__ == "__main__":
    main()
