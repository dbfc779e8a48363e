"""Export for RCSSServerMJ league agents: a T1 / K1 motion file (JSON) and a standalone agent script beside it.

The motion file (:data:`FORMAT`) holds what an agent needs to play the motion on the league's server
as our replay plays it (:mod:`sim.pd_replay`): the robot and its ``init`` name, the actuator names in
the robot's order, the 20 ms cycle, one q (rad) per cycle, the kp / kd per actuator (the profile's
stand gains, :data:`sim.pd_replay.BOOSTERS`), the stand pose the agent starts from, the beam, and
where it all came from. Every number is the float64 itself (JSON's shortest repr), so
:func:`read_league_motion` returns the exported motion exactly.

The agent script is :mod:`export.league_agent` written out as it is (standard library only; a team
copies the two files and runs ``python3 AGENT.py --motion MOTION.json --port 60000``). It sends the
same bytes as :func:`sim.league_server.play_on_server` for the same trajectory (tests/test_export_league.py
checks both against one recording socket), and :func:`agent_trajectory` is the trajectory it sends.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from nao_workbench.export.errors import ExportError
from nao_workbench.export.league_agent import FORMAT
from nao_workbench.export.league_agent import agent_trajectory as _agent_trajectory
from nao_workbench.sim.files.atomic import atomic_write_bytes
from nao_workbench.sim.files.outputs import check_output_paths
from nao_workbench.sim.league_server import SERVER_PACKAGE
from nao_workbench.sim.pd_replay import (
    AGENT_CYCLE,
    BOOSTER_NAMES,
    DEFAULT_BEAM,
    Beam,
    booster,
    booster_layout,
    load_booster_model,
)

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "AGENT_SCRIPT",
    "LeagueMotion",
    "league_motion",
    "render_league_motion",
    "read_league_motion",
    "agent_trajectory",
    "export_league",
]

FORMAT_VERSION = 1
"""Version of the motion file layout."""
AGENT_SCRIPT = "league_agent.py"
"""The agent script's template in this package (written out unchanged)."""


@dataclass(frozen=True, eq=False)
class LeagueMotion:
    """A joint trajectory for one Booster robot as a league agent plays it.

    Attributes:
        robot: ``"booster-t1"`` or ``"booster-k1"``.
        q: (T, n) joint angles per 20 ms cycle, rad, the robot's actuator order.
        kp: (n,) proportional gains, N m/rad.
        kd: (n,) derivative gains, N m s/rad.
        stand_pose: (n,) the pose the agent starts from, rad.
        beam: where the agent beams the robot.
        provenance: JSON-serialisable facts: what it was made from, by what, the gains' source.
    """

    robot: str
    q: np.ndarray
    kp: np.ndarray
    kd: np.ndarray
    stand_pose: np.ndarray
    beam: Beam = DEFAULT_BEAM
    provenance: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.robot not in BOOSTER_NAMES:
            raise ExportError(f"robot: {self.robot!r} is not a league robot; valid choices: {', '.join(BOOSTER_NAMES)}")
        n = booster(self.robot).num_actuated
        q = np.array(self.q, dtype=float)
        if q.ndim != 2 or q.shape[1] != n or q.shape[0] < 1:
            raise ExportError(f"q: shape {q.shape}, expected (cycles >= 1, {n}) for {self.robot}")
        arrays = {"q": q}
        for name in ("kp", "kd", "stand_pose"):
            a = np.array(getattr(self, name), dtype=float)
            if a.shape != (n,):
                raise ExportError(f"{name}: shape {a.shape}, expected ({n},) for {self.robot}")
            arrays[name] = a
        for name, a in arrays.items():
            if not np.all(np.isfinite(a)):
                raise ExportError(f"{name}: values must be finite")
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        if np.any(arrays["kp"] < 0) or np.any(arrays["kd"] < 0):
            raise ExportError("kp, kd: gains must be >= 0")
        try:
            json.dumps(self.provenance)
        except (TypeError, ValueError) as e:
            raise ExportError(f"provenance: not JSON-serialisable: {e}") from None

    @property
    def num_cycles(self) -> int:
        """Number of cycles T."""
        return int(self.q.shape[0])


def league_motion(
    robot: str,
    q: np.ndarray,
    *,
    kp: np.ndarray | None = None,
    kd: np.ndarray | None = None,
    beam: Beam = DEFAULT_BEAM,
    provenance: dict[str, Any] | None = None,
) -> LeagueMotion:
    """A :class:`LeagueMotion` of (T, n) angles (rad, 50 Hz) with the profile's stand pose and gains unless given.

    ``q`` outside the MJCF joint ranges is an :class:`ExportError` naming the joint (the server would
    drive it into the joint limit).
    """
    if robot not in BOOSTER_NAMES:
        raise ExportError(f"robot: {robot!r} is not a league robot; valid choices: {', '.join(BOOSTER_NAMES)}")
    prof = booster(robot)
    layout = booster_layout(load_booster_model(prof))
    q = np.asarray(q, dtype=float)
    if q.ndim == 2 and q.shape[1] == prof.num_actuated and np.all(np.isfinite(q)):
        bad = (q < layout.lower - 1e-9) | (q > layout.upper + 1e-9)
        if bad.any():
            t, j = (int(i[0]) for i in np.nonzero(bad))
            raise ExportError(
                f"q: {layout.joints[j]} ({layout.actuators[j]}) is {q[t, j]:.4f} rad at cycle {t}, outside its range "
                f"[{layout.lower[j]:.4f}, {layout.upper[j]:.4f}]"
            )
    facts = {
        "made_by": "nao-workbench export.league",
        "server": SERVER_PACKAGE,
        "gains": "given" if kp is not None or kd is not None else prof.gains_source,
        **(provenance or {}),
    }
    return LeagueMotion(
        robot=prof.name,
        q=q,
        kp=np.asarray(prof.kp if kp is None else kp, dtype=float),
        kd=np.asarray(prof.kd if kd is None else kd, dtype=float),
        stand_pose=np.asarray(prof.stand_pose, dtype=float),
        beam=beam,
        provenance=facts,
    )


def render_league_motion(motion: LeagueMotion) -> str:
    """The motion file's text (JSON, one cycle per line)."""
    prof = booster(motion.robot)
    layout = booster_layout(load_booster_model(prof))
    head = {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "robot": motion.robot,
        "server_model": prof.server_model,
        "actuators": list(layout.actuators),
        "joints": list(layout.joints),
        "joint_sensors": list(layout.joint_sensors),
        "cycle_s": AGENT_CYCLE,
        "units": {"q": "rad", "kp": "N m/rad", "kd": "N m s/rad", "cycle_s": "s", "beam": "m, m, deg"},
        "kp": motion.kp.tolist(),
        "kd": motion.kd.tolist(),
        "stand_pose": motion.stand_pose.tolist(),
        "beam": {"x": float(motion.beam.x), "y": float(motion.beam.y), "theta_deg": float(motion.beam.theta)},
        "provenance": motion.provenance,
    }
    body = json.dumps(head, indent=1)[:-2]  # without the closing "\n}"
    rows = ",\n  ".join(json.dumps(row) for row in motion.q.tolist())
    return f'{body},\n "q": [\n  {rows}\n ]\n}}\n'


def read_league_motion(path: str | os.PathLike[str]) -> LeagueMotion:
    """Read a motion file back (exactly what :func:`render_league_motion` wrote); a bad file is an :class:`ExportError`."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ExportError(f"{path}: cannot read a league motion file: {e}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ExportError(f"{path}: not a league motion file (format must be {FORMAT!r})")
    if data.get("version") != FORMAT_VERSION:
        raise ExportError(f"{path}: version {data.get('version')!r}; this reader reads version {FORMAT_VERSION}")
    try:
        robot = data["robot"]
        layout = booster_layout(load_booster_model(robot))
        if list(data["actuators"]) != list(layout.actuators):
            raise ExportError(f"{path}: actuators {data['actuators']} are not {robot}'s {list(layout.actuators)}")
        if not math.isclose(float(data["cycle_s"]), AGENT_CYCLE):
            raise ExportError(f"{path}: cycle_s {data['cycle_s']!r}; the server's cycle is {AGENT_CYCLE} s")
        beam = data["beam"]
        return LeagueMotion(
            robot=robot,
            q=np.array(data["q"], dtype=float),
            kp=np.array(data["kp"], dtype=float),
            kd=np.array(data["kd"], dtype=float),
            stand_pose=np.array(data["stand_pose"], dtype=float),
            beam=Beam(float(beam["x"]), float(beam["y"]), float(beam["theta_deg"])),
            provenance=data.get("provenance", {}),
        )
    except ExportError:
        raise
    except Exception as e:  # a missing field, a wrong type, an unknown robot
        raise ExportError(f"{path}: not a valid league motion file: {type(e).__name__}: {e}") from None


def agent_trajectory(motion: LeagueMotion, ramp_s: float = 1.0, hold_s: float = 1.0) -> np.ndarray:
    """(cycles, n) q the agent script commands (its defaults: 1 s from the stand pose to frame 0, 1 s hold), rad."""
    spec = {"stand_pose": motion.stand_pose.tolist(), "q": motion.q.tolist(), "cycle_s": AGENT_CYCLE}
    return np.array(_agent_trajectory(spec, ramp_s, hold_s), dtype=float)


def agent_script_text() -> str:
    """The standalone agent script (:mod:`export.league_agent`'s source)."""
    return (resources.files("nao_workbench.export") / AGENT_SCRIPT).read_text(encoding="utf-8")


def export_league(motion: LeagueMotion, out: str | os.PathLike[str], *, force: bool = False) -> tuple[Path, Path]:
    """Write ``OUT.json`` (the motion) and ``OUT_agent.py`` (the agent) beside it; never overwrites without ``force``.

    Returns the two paths.
    """
    base = Path(out)
    base = base.with_suffix("") if base.suffix == ".json" else base
    motion_path, script_path = base.with_suffix(".json"), base.with_name(base.name + "_agent.py")
    check_output_paths([motion_path, script_path], force=force, error=ExportError)
    atomic_write_bytes(motion_path, render_league_motion(motion).encode("utf-8"))
    atomic_write_bytes(script_path, agent_script_text().encode("utf-8"))
    script_path.chmod(script_path.stat().st_mode | 0o111)
    return motion_path, script_path
