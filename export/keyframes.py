"""Keyframe reduction of a dense joint trace, and evaluation of NAOqi Bezier keys.

Reduction (per joint, greedy): keys sit on frames of the trace. Between two keys the curve is
the cubic Hermite segment through both key angles with the trace's slopes there (central
differences, rad/s). Starting at frame 0, each segment is extended frame by frame while the
segment stays within ``max_error`` of every trace sample it spans; the first frame that would
break the bound ends the segment one frame earlier, which becomes the next key. The last
frame is always a key. A Hermite segment is exactly the NAOqi Bezier segment with handles at
1/3 of the interval (``dAngle = slope * dTime``), so the bound holds for
``angleInterpolationBezier`` playback at the 50 Hz sample times.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["JointKeys", "reduce_trace", "hermite", "evaluate_bezier_keys"]


@dataclass(frozen=True, eq=False)
class JointKeys:
    """Keys of one joint.

    Attributes:
        frames: (K,) frame indices into the trace, increasing, first 0 and last T - 1.
        angles: (K,) angles at the keys, rad.
        slopes: (K,) slopes at the keys, rad/s.
    """

    frames: np.ndarray
    angles: np.ndarray
    slopes: np.ndarray


def hermite(a0: float, a1: float, m0: float, m1: float, duration: float, u: np.ndarray) -> np.ndarray:
    """Cubic Hermite segment at parameter ``u`` in [0, 1]: angles a0, a1 (rad), slopes m0, m1 (rad/s), duration (s)."""
    u2, u3 = u * u, u * u * u
    return (
        (2 * u3 - 3 * u2 + 1) * a0
        + (u3 - 2 * u2 + u) * duration * m0
        + (-2 * u3 + 3 * u2) * a1
        + (u3 - u2) * duration * m1
    )


def reduce_trace(trace: np.ndarray, fps: float, max_error: float) -> JointKeys:
    """Greedy keyframe reduction (module docstring) of one joint's (T,) trace.

    Args:
        trace: angles, rad.
        fps: rate of the trace, Hz.
        max_error: bound on |segment - trace| at every sample, rad.
    """
    y = np.asarray(trace, dtype=float)
    n = y.shape[0]
    if n == 1:
        return JointKeys(np.array([0]), y.copy(), np.zeros(1))
    slopes = np.gradient(y, 1.0 / fps)
    dt = 1.0 / fps

    def fits(i: int, j: int) -> bool:
        u = np.arange(j - i + 1) / (j - i)
        seg = hermite(y[i], y[j], slopes[i], slopes[j], (j - i) * dt, u)
        return bool(np.max(np.abs(seg - y[i : j + 1])) <= max_error)

    keys = [0]
    i = 0
    while i < n - 1:
        j = i + 1  # a one-frame segment always fits: it only spans its two end samples
        while j + 1 < n and fits(i, j + 1):
            j += 1
        keys.append(j)
        i = j
    frames = np.array(keys, dtype=int)
    return JointKeys(frames, y[frames].copy(), slopes[frames].copy())


def evaluate_bezier_keys(times: Sequence[float], keys: Sequence[Sequence], t: np.ndarray) -> np.ndarray:
    """Angles (rad) at times ``t`` (s) of one joint's NAOqi Bezier keys.

    Each segment is the 2D cubic Bezier in (time, angle) through key s, key s's right handle,
    key s+1's left handle and key s+1; the curve parameter for a time is found by bisection on
    the (monotone) time polynomial, so any handle times inside the interval are honoured.

    Args:
        times: key times, s, strictly increasing.
        keys: ``[angle, [type, dTime, dAngle], [type, dTime, dAngle]]`` per key (left then right
            handle, dTime in s, dAngle in rad), as ``angleInterpolationBezier`` takes them.
        t: query times, s. Before the first key the first angle is held, after the last key the last.
    """
    tk = np.asarray(times, dtype=float)
    ak = np.array([float(k[0]) for k in keys])
    t = np.asarray(t, dtype=float)
    out = np.full(t.shape, ak[-1])  # at and after the last key
    out[t < tk[0]] = ak[0]
    inside = (t >= tk[0]) & (t < tk[-1])
    if len(tk) < 2 or not np.any(inside):
        return out
    q = t[inside]
    s = np.searchsorted(tk, q, side="right") - 1  # segment of each query time
    right_dt = np.array([float(k[2][1]) for k in keys])
    right_da = np.array([float(k[2][2]) for k in keys])
    left_dt = np.array([float(k[1][1]) for k in keys])
    left_da = np.array([float(k[1][2]) for k in keys])
    x0, x3 = tk[s], tk[s + 1]
    x1 = np.clip(x0 + right_dt[s], x0, x3)
    x2 = np.clip(x3 + left_dt[s + 1], x0, x3)
    y0, y3 = ak[s], ak[s + 1]
    y1, y2 = y0 + right_da[s], y3 + left_da[s + 1]
    lo, hi = np.zeros_like(q), np.ones_like(q)
    for _ in range(60):
        u = 0.5 * (lo + hi)
        w = 1 - u
        below = w**3 * x0 + 3 * w * w * u * x1 + 3 * w * u * u * x2 + u**3 * x3 < q
        lo = np.where(below, u, lo)
        hi = np.where(below, hi, u)
    u = 0.5 * (lo + hi)
    w = 1 - u
    out[inside] = w**3 * y0 + 3 * w * w * u * y1 + 3 * w * u * u * y2 + u**3 * y3
    return out
