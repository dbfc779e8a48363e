"""``nao-workbench demo``: a headless physics replay of a built-in motion, printed as a summary."""

from __future__ import annotations

import argparse
import time

import numpy as np

from nao_workbench.sim.joints import JOINT_NAMES
from nao_workbench.sim.model import load_model
from nao_workbench.sim.rollout import ReplayEngine


def add_parser(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> argparse.ArgumentParser:
    p = sub.add_parser("demo", help="replay a built-in squat and a leg lift in physics and print what happened")
    p.add_argument("--seconds", type=float, default=4.0, help="motion length, s (default 4)")
    return p


def run(args: argparse.Namespace) -> int:
    from nao_workbench.sim.errors import WorkbenchError

    if not 0.1 <= args.seconds <= 60:
        raise WorkbenchError(f"--seconds must be within 0.1..60, got {args.seconds}")
    m = load_model()
    stand = m.key_qpos[m.key("stand").id][7:]
    frames = int(round(args.seconds * 50))
    t = np.arange(frames) / 50.0
    squat = np.tile(stand, (frames, 1))
    s = 0.25 * (1 - np.cos(2 * np.pi * t / args.seconds))
    for leg in ("L", "R"):
        squat[:, JOINT_NAMES.index(f"{leg}HipPitch")] -= s
        squat[:, JOINT_NAMES.index(f"{leg}KneePitch")] += 2 * s
        squat[:, JOINT_NAMES.index(f"{leg}AnklePitch")] -= s
    lift = np.tile(stand, (frames, 1))
    lift[:, JOINT_NAMES.index("RHipPitch")] -= np.clip(3 * t, 0, 1.4)
    lift[:, JOINT_NAMES.index("RKneePitch")] += np.clip(3 * t, 0, 1.4)
    t0 = time.perf_counter()
    r = ReplayEngine().replay(np.stack([squat, lift]))
    wall = time.perf_counter() - t0
    for i, name in enumerate(("squat", "right-leg lift without weight shift")):
        state = f"FELL at {r.fall_time[i]:.2f} s" if r.fallen[i] else "stayed up"
        print(f"{name:38s} {state:16s} lowest torso {r.torso_height[i].min():.3f} m")
    print(f"replayed 2 x {args.seconds + 1.0:.1f} s of physics in {wall:.2f} s wall")
    return 0
