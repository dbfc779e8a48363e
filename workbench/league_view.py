"""A league run in the web app: the Booster T1 / K1 replaying the run's result in our physics, drawn with its own
meshes, and its verdict in words.

:func:`league_track` replays the run folder's episode (``result.npz``: the beam, the agent's 1 s ramp, the settle, the
motion, the hold and the 2 s fall check, exactly what ``league verify`` plays on the server) once, nominally, on the
robot's :class:`sim.pd_replay.PDReplayEngine`, and turns it into a :class:`workbench.track.Track` of the robot's own
model, from the motion's first frame on as a Nao track (one frame per 20 ms cycle; the ramp and settle before it are
the track's settle time; the hold and the fall check after the motion). Per frame, the errors the verdict scores
(:func:`optim.league.problem.frame_errors`, rad^2) over the motion and the hold; 0 in the fall check.
:func:`league_verdict_text` says what the run kept and what the real server said.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from nao_workbench.optim.league.episode import episode_window
from nao_workbench.optim.league.listing import LeagueRunRecord, read_league_run
from nao_workbench.optim.league.problem import frame_errors, motion_features, score_replays
from nao_workbench.optim.league.result import problem_cfg_from_dict, read_result, result_motion
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.pd_replay import AGENT_CYCLE, PDReplayEngine
from nao_workbench.workbench.track import Track

__all__ = ["league_track", "league_verdict_text", "LEAGUE_LABEL"]

LEAGUE_LABEL = "league "
"""A league run's track label: this, then the run folder's name."""


def league_track(folder: str | os.PathLike[str], engine: PDReplayEngine) -> Track:
    """The Track of the league run in ``folder`` replayed on ``engine`` (its robot must be the run's)."""
    meta, arrays = read_result(folder)
    if meta["robot"] != engine.robot.name:
        raise WorkbenchError(f"{folder}: a {meta['robot']} run, not a {engine.robot.name} one")
    motion = result_motion(meta, arrays)
    window = episode_window(problem_cfg_from_dict(meta["cfg"]["problem"]).episode, motion.robot, motion.num_frames)
    features = motion_features(motion)
    trace = engine.replay(np.asarray(arrays["episode"], dtype=float)[None])
    joint, torso = frame_errors(trace, motion, window, features)
    scores = score_replays(trace, motion, window, features, stopped=False)
    shown = slice(window.motion_start, None)  # as a Nao track: from the motion's first frame (ramp and settle before)
    errors = np.zeros((2, trace.torso_pos.shape[1] - window.motion_start))  # 0 after the hold: the fall check
    errors[:, : window.scored_frames] = joint[0], torso[0]
    return Track.build(
        f"{LEAGUE_LABEL}{Path(folder).name}",
        trace.qpos(engine.model)[0, shown],
        targets=None,
        skeleton=None,
        torso_error=errors[1],
        joint_error=errors[0],
        fallen=bool(scores.fallen[0]),
        fall_time=float(scores.fall_time[0]),
        model=engine.model,
        fps=1.0 / AGENT_CYCLE,
        settle_time=window.motion_start * AGENT_CYCLE,
        motion_frames=window.frames,
    )


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{100 * v:.0f} %"


def league_verdict_text(rec: LeagueRunRecord) -> str:
    """Markdown: the run's robot, motion and status, its verdict beside the baselines, and the real server's."""
    head = f"**{rec.robot}**, {rec.motion_name}, seed {rec.seed}, {rec.evals} evaluations ({rec.status})"
    if rec.success is None:
        return f"{head}: not judged yet"
    verdict = "**success**" if rec.success else "**fails** the success test"
    stands = "stands" if rec.stands else "falls"
    first = "" if rec.first_success_evals is None else f"; first success after {rec.first_success_evals} evaluations"
    joint = "-" if rec.joint_error is None else f"{rec.joint_error:.4f}"
    base = ", ".join(rec.baselines_passing) or "none"
    if rec.server_stands is None:
        server = f"not played on the real server yet (`nao-workbench league verify {rec.folder}`)"
    else:
        gap = (
            "" if rec.gap_height_mm is None else f", gap {rec.gap_height_mm:.1f} mm / {rec.gap_joint_rad or 0:.4f} rad"
        )
        agree = "agrees with" if rec.server_agrees else "**disagrees** with"
        server = f"{'stands' if rec.server_stands else 'falls'} on RCSSServerMJ, {agree} our replay{gap}"
    return (
        f"{head}: {verdict} — {stands} in our replay, margin {_pct(rec.margin)}, joint error {joint} rad²"
        f"{first}  \nbaselines passing the same test: {base}  \n{server}"
    )


def read_league_verdict(folder: str | os.PathLike[str]) -> tuple[LeagueRunRecord, str]:
    """A league run folder's record and its verdict in words; an unreadable folder is a :class:`WorkbenchError`."""
    try:
        rec = read_league_run(folder)
    except ValueError as e:
        raise WorkbenchError(str(e)) from None
    return rec, league_verdict_text(rec)
