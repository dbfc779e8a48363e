"""The replay protocol of a Booster motion on the league's server: what every candidate, baseline and proof plays.

From the server's beam (every joint at 0; :func:`sim.pd_replay.beam_qpos`), cycle by cycle (20 ms):

1. **ramp**: the stand pose moving to the motion's frame 0 over ``ramp_s`` (the exported agent's ``--ramp``,
   :func:`export.league.agent_trajectory`: its first command is already 1/R of the way);
2. **settle**: frame 0 held for the robot's settle time (:attr:`sim.pd_replay.BoosterRobot.settle_time`);
3. **motion**: the commanded frames (the capture led by the PD loop's lag, or a candidate's traces);
4. **hold**: the last frame held ``hold_s`` (0.5 s, scored as for the Nao);
5. **fall check**: the last frame held ``check_s`` more (2 s; replayed, never scored, a fall there counts).

Errors are scored over motion + hold; falls count anywhere. :meth:`LeagueEpisodeCfg.league_q` is what an
exported motion file holds (2-5), so the agent script with ``--ramp`` = ``ramp_s`` plays this very episode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.pd_replay import AGENT_CYCLE, BoosterRobot, booster

__all__ = ["LeagueEpisodeCfg", "EpisodeWindow", "episode_window", "episode_commands"]


def _cycles(seconds: float) -> int:
    return int(round(seconds / AGENT_CYCLE))


@dataclass(frozen=True)
class LeagueEpisodeCfg:
    """Durations of the protocol's phases (the module docstring).

    Attributes:
        ramp_s: from the stand pose to frame 0, s (the agent script's ``--ramp`` default, 1 s).
        settle_s: frame 0 held before the motion, s; None: the robot's ``settle_time``.
        hold_s: last frame held and scored, s (the paper's 0.5 s).
        check_s: last frame held after that, replayed and not scored, s (the success test's 2 s).
    """

    ramp_s: float = 1.0
    settle_s: float | None = None
    hold_s: float = 0.5
    check_s: float = 2.0

    def __post_init__(self) -> None:
        for name in ("ramp_s", "settle_s", "hold_s", "check_s"):
            v = getattr(self, name)
            if v is None and name == "settle_s":
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not 0 <= v <= 10:
                raise WorkbenchError(f"LeagueEpisodeCfg.{name} must be a number of seconds in 0..10, got {v!r}")
        if _cycles(self.ramp_s) < 1:
            raise WorkbenchError(f"LeagueEpisodeCfg.ramp_s must be at least one cycle ({AGENT_CYCLE} s)")

    def settle(self, robot: str | BoosterRobot) -> float:
        """The settle time on ``robot``, s."""
        return booster(robot).settle_time if self.settle_s is None else float(self.settle_s)

    def league_q(self, commands: np.ndarray, robot: str | BoosterRobot) -> np.ndarray:
        """(..., S + T + H + X, n): settle, motion, hold and fall check of (..., T, n) commands (what a motion file holds)."""
        c = np.asarray(commands, dtype=float)
        S, H = _cycles(self.settle(robot)), _cycles(self.hold_s) + _cycles(self.check_s)
        first = np.repeat(c[..., :1, :], S, axis=-2)
        last = np.repeat(c[..., -1:, :], H, axis=-2)
        return np.concatenate([first, c, last], axis=-2)


@dataclass(frozen=True)
class EpisodeWindow:
    """Where the phases sit in an episode's cycles (0 = the first command after the beam).

    Attributes:
        motion_start: first cycle of the motion.
        frames: T, motion frames.
        scored_end: one past the last scored cycle (motion + hold).
        cycles: all cycles of the episode (to the end of the fall check).
    """

    motion_start: int
    frames: int
    scored_end: int
    cycles: int

    @property
    def scored(self) -> slice:
        """The scored cycles (motion + hold)."""
        return slice(self.motion_start, self.scored_end)

    @property
    def motion(self) -> slice:
        """The motion's cycles."""
        return slice(self.motion_start, self.motion_start + self.frames)

    @property
    def scored_frames(self) -> int:
        """Number of scored cycles."""
        return self.scored_end - self.motion_start


def episode_window(cfg: LeagueEpisodeCfg, robot: str | BoosterRobot, frames: int) -> EpisodeWindow:
    """The :class:`EpisodeWindow` of a ``frames``-frame motion on ``robot``."""
    start = _cycles(cfg.ramp_s) + _cycles(cfg.settle(robot))
    scored_end = start + frames + _cycles(cfg.hold_s)
    return EpisodeWindow(start, frames, scored_end, scored_end + _cycles(cfg.check_s))


def episode_commands(cfg: LeagueEpisodeCfg, robot: str | BoosterRobot, commands: np.ndarray) -> np.ndarray:
    """(B, C, n) (or (C, n)) the q commanded each cycle of the episode of (B, T, n) (or (T, n)) motion commands, rad.

    The ramp is the agent script's (:func:`export.league.agent_trajectory`): cycle k of R commands
    ``stand + (frame0 - stand) (k + 1) / R``.
    """
    prof = booster(robot)
    c = np.asarray(commands, dtype=float)
    if c.ndim not in (2, 3) or c.shape[-1] != prof.num_actuated or c.shape[-2] < 1:
        raise WorkbenchError(
            f"commands: shape {c.shape}, expected (T, {prof.num_actuated}) or (B, T, n) for {prof.name}"
        )
    R = _cycles(cfg.ramp_s)
    stand = np.asarray(prof.stand_pose, dtype=float)
    steps = (np.arange(R) + 1.0)[:, None]
    ramp = stand + (c[..., :1, :] - stand) * steps / R  # the agent's own order of operations: the same floats
    return np.concatenate([ramp, cfg.league_q(c, prof)], axis=-2)
