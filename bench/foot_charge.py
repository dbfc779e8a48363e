"""What the feet's fitness charge costs (``sim.foot_fitness``): one ``ours`` generation with and without it.

For each motion (catalogue entries), the ``ours`` problem (8 worlds per candidate, early stop, fall check) evaluates the
same 50 candidates (the start plus sigma0 0.06 noise) with the charge and without it, alternately, ``--reps`` times;
prints the median wall time of each and their ratio, side by side in one run (the machine's own reference).

Run: ``python bench/foot_charge.py [--motions leg,retire] [--reps 3]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.catalogue import entries, load, request  # noqa: E402
from nao_workbench.optim.run import OptimizationRun  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--motions", default="leg,retire")
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args()
    names = args.motions.split(",")
    print(f"{time.strftime('%Y-%m-%d %H:%M')}: 50 candidates x 8 worlds per generation, median of {args.reps}")
    for e in [x for x in entries() if x["name"] in names]:
        motion = load(e)
        problem = OptimizationRun(motion, request(e).config()).problem
        x = problem.x0()[None] + np.random.default_rng(1).normal(0.0, 0.06, (50, problem.dim))
        charge = problem.foot_charge
        times: dict[bool, list[float]] = {True: [], False: []}
        for _ in range(args.reps):
            for on in (True, False):
                problem.foot_charge = charge if on else None
                t = time.perf_counter()
                problem.evaluate(x)
                times[on].append(time.perf_counter() - t)
        problem.foot_charge = charge
        assert charge is not None
        rows = problem.evaluate(x).replay  # one row per candidate; the generation charges P x K rows
        rows = rows.rows(np.repeat(np.arange(rows.batch_size), problem.replays))
        alone = []
        for _ in range(args.reps):
            t = time.perf_counter()
            charge.charges(rows, problem._foot_phases, problem.engine.model)
            alone.append(time.perf_counter() - t)
        on, off, own = statistics.median(times[True]), statistics.median(times[False]), statistics.median(alone)
        print(
            f"{e['name']:10s} {len(problem._foot_phases)} foot phases: with the charge {on:.2f} s, without {off:.2f} s,"
            f" ratio {on / off:.3f}; the charge alone on {rows.batch_size} rows x {rows.num_frames} frames {own:.3f} s"
            f" ({own / off:.1%} of a generation without it)"
        )


if __name__ == "__main__":
    main()
