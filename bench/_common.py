"""Helpers for the bench scripts: timing with the machine's load from other processes recorded."""

from __future__ import annotations

import os
import time
from collections.abc import Callable


def _busy_jiffies() -> tuple[float, float]:
    """(all-CPU busy seconds, this process's CPU seconds) so far."""
    with open("/proc/stat") as f:
        parts = f.readline().split()[1:]
    vals = [int(v) for v in parts]
    idle = vals[3] + (vals[4] if len(vals) > 4 else 0)
    busy = (sum(vals) - idle) / os.sysconf("SC_CLK_TCK")
    t = os.times()
    return busy, t.user + t.system + t.children_user + t.children_system


def timed(fn: Callable[[], object], repeats: int = 3) -> tuple[float, float]:
    """Best wall time of ``repeats`` calls, and the other processes' mean CPU load during them (cores)."""
    best, other = float("inf"), 0.0
    for _ in range(repeats):
        b0, p0 = _busy_jiffies()
        t0 = time.perf_counter()
        fn()
        dt = time.perf_counter() - t0
        b1, p1 = _busy_jiffies()
        best = min(best, dt)
        other = max(other, max(0.0, (b1 - b0) - (p1 - p0)) / dt)
    return best, other
