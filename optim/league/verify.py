"""The proof: a league result played on the real RCSSServerMJ, beside our own replay of the same commands.

:func:`verify_result` starts ``rcssservermj`` headless in sync mode from its own venv
(:func:`sim.league_server.league_server`; the process group never outlives the call), beams the robot and
plays the result's whole episode (:mod:`optim.league.episode`: ramp, settle, motion, hold, 2 s fall check)
as an agent (:func:`sim.league_server.play_on_server`), then replays the same commands with
:class:`sim.pd_replay.PDReplayEngine` and reports, for the server and for our replay: stands or falls
(anywhere in the episode, by the robot's fall criteria), the joint tracking error (12 leg joints against
the capture, motion + hold, rad^2) and the torso error; and the **sim-to-sim gap** per frame: torso height
(m) and joint angles (rad) of the server against ours, over the whole episode and over the scored frames.
The server's perceptions are truncated (0.001 m, 0.01 deg); ours are compared as they are.

Errors are :class:`sim.league_server.LeagueServerError` subclasses with their own messages: the server's
venv missing (with the set-up line), a server that fails to start (its command and log), a lost connection,
a refused ``init``.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from nao_workbench.optim.league.problem import LeagueProblem, ReplayScores, score_replays
from nao_workbench.optim.league.result import VERIFY_JSON, problem_cfg_from_dict, read_result, result_motion, write_json
from nao_workbench.sim.league_server import SERVER_PACKAGE, ServerCfg, ServerEnvironment, league_server, play_on_server
from nao_workbench.sim.pd_replay import PDReplayEngine, PDTrace, is_fallen

__all__ = ["verify_result", "trace_verdict"]


def _fall(robot: str, trace: PDTrace) -> tuple[bool, int]:
    down = is_fallen(robot, trace.torso_pos[0], trace.torso_quat[0])
    return bool(down.any()), int(np.argmax(down)) if down.any() else -1


def trace_verdict(problem: LeagueProblem, trace: PDTrace, *, stopped: bool = False) -> dict[str, Any]:
    """Stands or falls, when, and the joint and torso errors of one replay of the episode (B = 1)."""
    fallen, cycle = _fall(problem.robot.name, trace)
    flagged = replace(trace, fallen=np.array([fallen]), fall_cycle=np.array([cycle]), diverged=np.array([False]))
    s: ReplayScores = score_replays(flagged, problem.motion, problem.window, problem.features, stopped=stopped)
    ft = float(s.fall_time[0])
    return {
        "stands": not fallen,
        "fall_time": None if not math.isfinite(ft) else round(ft, 3),
        "joint_error": float(s.joint[0]),
        "torso_error": float(s.torso[0]),
        "kept_range": {j: float(v) for j, v in zip(problem.features.moving_joints, s.kept_range[0])},
        "min_torso_height": float(trace.torso_height[0].min()),
    }


def _gap(ours: PDTrace, theirs: PDTrace, frames: slice, legs: list[int]) -> dict[str, float]:
    h = np.abs(ours.torso_height[0, frames] - theirs.torso_height[0, frames])
    q = np.abs(ours.joint_angles[0, frames] - theirs.joint_angles[0, frames])
    return {
        "height_max_m": float(h.max()),
        "height_mean_m": float(h.mean()),
        "joint_max_rad": float(q.max()),
        "joint_mean_rad": float(q.mean()),
        "leg_joint_max_rad": float(q[:, legs].max()),
        "frames": int(h.size),
    }


def verify_result(
    folder: str | os.PathLike[str],
    *,
    server: ServerCfg | None = None,
    environment: ServerEnvironment | None = None,
    write: bool = True,
) -> dict[str, Any]:
    """Play the result in ``folder`` on the real server and beside our replay (the module docstring).

    With ``write`` the report is also written to ``folder/verify.json`` (atomically). Returns the report.
    """
    meta, arrays = read_result(folder)
    motion = result_motion(meta, arrays)
    cfg = problem_cfg_from_dict(meta["cfg"]["problem"])
    engine = PDReplayEngine(motion.robot, nthread=1)
    try:
        problem = LeagueProblem(motion, cfg, seed=int(meta["cfg"]["seed"]), engine=engine)
        episode = np.asarray(arrays["episode"], dtype=float)
        t0 = time.monotonic()
        with league_server(server, environment) as running:
            theirs = play_on_server(running, motion.robot, episode)
        server_s = time.monotonic() - t0
        ours = engine.replay(episode)
    finally:
        engine.close()
    legs = list(problem.features.leg_columns)
    on_server, our_replay = trace_verdict(problem, theirs), trace_verdict(problem, ours)
    report: dict[str, Any] = {
        "server": SERVER_PACKAGE,
        "robot": motion.robot,
        "cycles": int(episode.shape[0]),
        "server_wall_s": round(server_s, 2),
        "on_server": on_server,
        "our_replay": our_replay,
        "gap": {
            "episode": _gap(ours, theirs, slice(None), legs),
            "scored": _gap(ours, theirs, problem.window.scored, legs),
        },
        "result_verdict": meta.get("verdict"),
    }
    report["agree"] = on_server["stands"] == our_replay["stands"]
    if write:
        write_json(Path(folder) / VERIFY_JSON, report)
    return report
