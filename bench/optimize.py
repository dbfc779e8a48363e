"""Optimisation speed: wall seconds per 1000 evaluations of a 5 s motion, and the wall time to the
first motion that does not fall on the arabesque capture (CMU 05_14, 3.9-4.9 s).

Goal (issue): a stable arabesque within 60 s on the 2-core machine (the paper needed about 30 min on
4 cores). Run: ``python bench/optimize.py [--shared DIR]``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


from bench.rollout import squat_motions  # noqa: E402
from nao_workbench.optim.run import OptimizationRun, RunConfig  # noqa: E402
from nao_workbench.sim.motion import Motion  # noqa: E402
from nao_workbench.sim.rollout import ReplayEngine  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--shared", type=Path, default=Path(__file__).resolve().parents[2] / "shared")
    ap.add_argument("--budget", type=int, default=3000)
    args = ap.parse_args()
    engine = ReplayEngine()

    five = Motion(squat_motions(1, 250, seed=5)[0], name="squat 5 s")
    run = OptimizationRun(five, RunConfig(budget_evals=500, seed=1), engine=engine)
    t0 = time.perf_counter()
    res = run.run()
    per_1000 = (time.perf_counter() - t0) / res.evaluations * 1000
    print(f"5 s motion (+0.5 s settle, +0.5 s hold): {per_1000:.1f} wall s per 1000 evaluations "
          f"({1000 * run.problem.episode_time / per_1000:.0f} simulated s per wall s), {os.cpu_count()} cores")

    from nao_workbench.mapping.retarget import map_capture

    arabesque = map_capture(args.shared / "mocap" / "cmu" / "05_14.bvh", start=3.9, end=4.9)
    first = {}

    def watch(g):
        if not g.best_fallen and "t" not in first:
            first["t"], first["evals"] = g.wall_time, g.evaluations

    run = OptimizationRun(arabesque, RunConfig(budget_evals=args.budget, seed=1), engine=engine)
    res = run.run(watch)
    print(f"arabesque (CMU 05_14, 3.9-4.9 s), CMA-ES sigmoid N=8: captured replay "
          f"{'falls' if res.captured_fallen else 'stands'} (error {res.captured_error:.3f}); least squares "
          f"{'falls' if res.initial_fallen else 'stands'} (error {res.initial_error:.3f})")
    if first:
        print(f"first motion that does not fall: {first['t']:.1f} s wall after {first['evals']} evaluations (goal <= 60 s)")
    else:
        print("no motion that does not fall within the budget")
    print(f"best after {res.evaluations} evaluations: error {res.best_error:.4f} "
          f"({'falls' if res.fallen else 'stands'}), {res.wall_s:.1f} s wall")


if __name__ == "__main__":
    main()
