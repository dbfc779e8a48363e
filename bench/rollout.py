"""Physics throughput of the Nao model: raw single-thread mj_step vs the batched evaluator.

Prints, measured in one run:
* single-thread raw ``mj_step`` steps/s of this model (C loop, standing servo);
* the batched evaluator's physics steps/s on all cores, 50 candidates of a 5 s motion plus the
  0.5 s settle and 0.5 s hold;
* parallel efficiency = batched / (raw x cores), against the goal of 0.85;
* simulated seconds per wall second.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from bench._common import timed  # noqa: E402
from sim.model import load_model, standing_qpos  # noqa: E402
from sim.rollout import ReplayEngine  # noqa: E402


def squat_motions(n: int, frames: int, seed: int = 0) -> np.ndarray:
    """(n, frames, 22) gentle squats and arm swings around the stand pose (none falls)."""
    m = load_model()
    stand = m.key_qpos[m.key("stand").id][7:]
    rng = np.random.default_rng(seed)
    t = np.arange(frames) / 50.0
    out = np.tile(stand, (n, frames, 1))
    for i in range(n):
        a, w = rng.uniform(0.1, 0.3), rng.uniform(1.0, 3.0)
        s = a * (1 - np.cos(w * t))
        for side in (10, 16):
            out[i, :, side + 2] -= s
            out[i, :, side + 3] += 2 * s
            out[i, :, side + 4] -= s
        out[i, :, 2] += 1.2 * np.sin(w * t)
        out[i, :, 6] += 1.2 * np.sin(w * t + 1)
    return out


def main() -> None:
    cores = os.cpu_count() or 1
    m = load_model()
    d = mujoco.MjData(m)
    nstep = 20000

    def raw() -> None:
        d.qpos[:] = standing_qpos(m)
        d.qvel[:] = 0
        d.ctrl[:] = 0
        mujoco.mj_step(m, d, nstep=nstep)

    raw_t, raw_load = timed(raw, repeats=5)
    raw_rate = nstep / raw_t

    engine = ReplayEngine(nthread=0)
    motions = squat_motions(50, 250)
    cycles = engine.episode_cycles(250)
    steps = 50 * cycles * engine.physics_steps_per_frame
    engine.replay(motions)  # warm-up (builds the batch)
    batch_t, batch_load = timed(lambda: engine.replay(motions), repeats=5)
    batch_rate = steps / batch_t
    eff = batch_rate / (raw_rate * cores)
    sim_s = 50 * cycles * 0.02
    print(f"cores: {cores}; physics timestep {m.opt.timestep} s ({engine.physics_steps_per_frame} steps per 20 ms cycle)")
    print(f"raw mj_step, 1 thread:            {raw_rate:10.0f} steps/s   (other load {raw_load:.2f} cores)")
    print(f"batched evaluator, all cores:     {batch_rate:10.0f} steps/s   (50 x {cycles * 0.02:.1f} s episodes in {batch_t:.3f} s; other load {batch_load:.2f} cores)")
    print(f"batched / raw:                    {batch_rate / raw_rate:10.2f}")
    print(f"parallel efficiency:              {eff:10.2f}   (goal >= 0.85)")
    print(f"simulated seconds per wall second:{sim_s / batch_t:10.1f}")


if __name__ == "__main__":
    main()
