"""Server-side cost of one displayed frame of the workbench (robot + ghost + skeleton), no browser.

Builds the scene on a local viser server (port 0), precomputes the track of a demo motion's
physics replay, then times ``Scene.show(i)`` (one ``server.atomic()`` block of handle
assignments) over a few hundred frames, cycling through the replay so every frame changes the
poses. Prints mean and p95 ms per frame update against the 5 ms goal, and the precompute time.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
import viser  # noqa: E402

from bench._common import _busy_jiffies  # noqa: E402
from nao_workbench.mapping.demo import demo_motion  # noqa: E402
from nao_workbench.workbench.scene import Scene  # noqa: E402
from nao_workbench.workbench.workspace import Workspace  # noqa: E402

GOAL_MS = 5.0


def main(frames: int = 600) -> int:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        scene = Scene(server)
        ws = Workspace()
        ws.set_motion(demo_motion("kick"))
        t0 = time.perf_counter()
        track = ws.track("captured")
        pre = time.perf_counter() - t0
        scene.set_track(track)
        nb = len(scene.robot.frames)
        print(f"track precompute (replay + kinematics of {track.num_frames} frames): {pre * 1e3:.0f} ms")
        ok = True
        for ghost, what in ((False, f"{nb} robot bodies + skeleton"), (True, f"{nb} robot + {nb} ghost bodies + skeleton")):
            scene.set_ghost_visible(ghost)
            for i in range(20):  # warm-up
                scene.show(i)
            times = np.empty(frames)
            b0, p0 = _busy_jiffies()
            w0 = time.perf_counter()
            for k in range(frames):
                i = k % track.num_frames
                t = time.perf_counter()
                scene.show(i)
                times[k] = time.perf_counter() - t
            wall = time.perf_counter() - w0
            b1, p1 = _busy_jiffies()
            other = max(0.0, (b1 - b0) - (p1 - p0)) / wall
            ms = times * 1e3
            mean, p95 = float(ms.mean()), float(np.percentile(ms, 95))
            print(f"frame update, {what} ({frames} frames): mean {mean:.3f} ms, p95 {p95:.3f} ms, max {ms.max():.3f} ms "
                  f"(goal <= {GOAL_MS:g} ms); other processes' load {other:.2f} cores")
            ok = ok and mean <= GOAL_MS
        print("OK" if ok else "ABOVE GOAL")
        return 0 if ok else 1
    finally:
        server.stop()


if __name__ == "__main__":
    sys.exit(main())
