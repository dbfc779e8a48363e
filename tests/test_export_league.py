"""Export for league agents (``export/league.py``): the motion file, its reader, and the standalone agent script,
played on the real RCSSServerMJ (skips with the set-up line when its venv is missing; ``.ci/run`` sets it up)."""

from __future__ import annotations

import ast
import json
import socket
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from nao_workbench.export.errors import ExportError
from nao_workbench.export.league import (
    FORMAT,
    agent_trajectory,
    export_league,
    league_motion,
    read_league_motion,
)
from nao_workbench.mapping.booster import map_to_booster
from nao_workbench.mapping.capture import load_capture
from nao_workbench.sim.league_server import (
    SETUP_COMMAND,
    LeagueServer,
    ServerEnvironment,
    ServerNotInstalled,
    league_server,
    play_on_server,
    server_environment,
)
from nao_workbench.sim.pd_replay import (
    AGENT_CYCLE,
    BOOSTER_NAMES,
    PDReplayEngine,
    booster,
    booster_layout,
    load_booster_model,
)

# Our replay against the server, as docs/league-server.md measured it: the server's truncation (0.001 m, 0.01 deg),
# bounded at twice that for the two MuJoCo versions (tests/test_league_server.py uses the same bounds).
HEIGHT_GAP_LIMIT = 0.002  # m
JOINT_GAP_LIMIT = 0.02  # deg
# Tracking of the file's q by the joints the server reports (state after command k against q[k]), over the motion
# and the hold, measured 2026-12-20 on the arm wave below: T1 max 3.15 deg (right shoulder roll while the arm
# rises, mean 0.24 deg over all joints and cycles), K1 max 2.50 deg (the same joint, mean 0.24 deg).
TRACKING_LIMIT_DEG = 4.0


def arm_wave(robot: str, cycles: int = 150) -> np.ndarray:
    """The stand pose; the right arm raised sideways by 0.8 rad over 1 s, its elbow waving at 0.5 Hz (no self-contact)."""
    layout = booster_layout(load_booster_model(robot))
    t = AGENT_CYCLE * np.arange(cycles)
    x = np.clip(t / 1.0, 0.0, 1.0)
    fade = x * x * (3 - 2 * x)
    q = np.repeat(np.array(booster(robot).stand_pose)[None], cycles, axis=0)
    q[:, layout.actuators.index("rae2")] -= 0.8 * fade
    q[:, layout.actuators.index("rae4")] = fade * (0.8 + 0.5 * np.sin(2 * np.pi * 0.5 * t))
    return q


def _export(tmp_path: Path, robot: str, name: str = "wave") -> tuple[Path, Path]:
    motion = league_motion(robot, arm_wave(robot), provenance={"source": "tests: arm wave"})
    return export_league(motion, tmp_path / f"{name}-{robot}")


@pytest.mark.parametrize("robot", BOOSTER_NAMES)
def test_motion_file_reads_back_exactly(tmp_path, robot):
    motion = league_motion(robot, arm_wave(robot) + 1e-13 / 3, provenance={"source": "x", "seed": 1})
    path, script = export_league(motion, tmp_path / "m.json")
    assert (path.name, script.name) == ("m.json", "m_agent.py")
    back = read_league_motion(path)
    for name in ("q", "kp", "kd", "stand_pose"):
        assert np.array_equal(getattr(back, name), getattr(motion, name)), name
    assert (back.robot, back.beam, back.provenance) == (motion.robot, motion.beam, motion.provenance)
    data = json.loads(path.read_text())
    layout = booster_layout(load_booster_model(robot))
    assert data["format"] == FORMAT and data["cycle_s"] == 0.02 and data["actuators"] == list(layout.actuators)
    assert data["kp"] == list(booster(robot).kp) and data["stand_pose"] == list(booster(robot).stand_pose)
    with pytest.raises(ExportError, match="exist: .*m.json.*use --force"):
        export_league(motion, tmp_path / "m")
    export_league(motion, tmp_path / "m", force=True)


@pytest.mark.parametrize("robot", BOOSTER_NAMES)
def test_a_mapped_capture_exports(tmp_path, mocap_dir, robot):
    skeleton = load_capture(mocap_dir / "cmu/CMU_13_29.bvh", start=22.9, end=24.75, fps=50)
    mapped = map_to_booster(skeleton, robot)
    path, _ = export_league(league_motion(robot, mapped.angles, provenance={"source": mapped.source}), tmp_path / "leg")
    back = read_league_motion(path)
    assert np.array_equal(back.q, mapped.angles) and back.provenance["source"].endswith("CMU_13_29.bvh")


def test_bad_files_and_motions_are_clear_errors(tmp_path):
    with pytest.raises(ExportError, match="valid choices: booster-t1, booster-k1"):
        league_motion("nao", np.zeros((3, 22)))
    with pytest.raises(ExportError, match=r"shape \(3, 22\), expected \(cycles >= 1, 23\)"):
        league_motion("booster-t1", np.zeros((3, 22)))
    q = arm_wave("booster-k1", 5)
    q[2, booster_layout(load_booster_model("booster-k1")).actuators.index("lle4")] = -0.5
    with pytest.raises(ExportError, match=r"Left_Knee_Pitch \(lle4\) is -0.5000 rad at cycle 2, outside its range"):
        league_motion("booster-k1", q)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": FORMAT, "version": 1, "robot": "booster-t1"}))
    with pytest.raises(ExportError, match="not a valid league motion file: KeyError"):
        read_league_motion(bad)
    bad.write_text("{")
    with pytest.raises(ExportError, match="cannot read"):
        read_league_motion(bad)


def test_agent_script_imports_only_the_standard_library(tmp_path):
    _, script = _export(tmp_path, "booster-t1")
    names = set()
    for node in ast.walk(ast.parse(script.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            names.add((node.module or "").split(".")[0])
    assert names - {"__future__"} <= set(sys.stdlib_module_names), names


# ------------------------------------------------------------------------- the same bytes as sim/league_server.py


class RecordingServer:
    """A stand-in agent port: records every message and answers each with a perception of the layout's joints."""

    def __init__(self, sensors: tuple[str, ...]):
        self.sensors, self.messages = sensors, []
        self._listen = socket.create_server(("127.0.0.1", 0))
        self.port = self._listen.getsockname()[1]
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        conn, _ = self._listen.accept()
        with conn:
            cycle = 0
            while True:
                head = conn.recv(4, socket.MSG_WAITALL)
                if len(head) < 4:
                    return
                self.messages.append(conn.recv(int.from_bytes(head, "big"), socket.MSG_WAITALL))
                joints = "".join(f"(HJ (n {s})(ax 0.0)(vx 0.0))" for s in self.sensors)
                text = (
                    f"(time (now {cycle * 0.02:.2f}))(GS (t 0.00) (pm BeforeKickOff))"
                    f"(quat (n torso_quat) (q 1.0 0.0 0.0 0.0))(pos (n torso_pos) (p -2.0 0.0 0.67)){joints}"
                ).encode()
                conn.sendall(len(text).to_bytes(4, "big") + text)
                cycle += 1

    def close(self) -> None:
        self._thread.join(timeout=10)
        self._listen.close()


def _as_server(port: int) -> LeagueServer:
    env = ServerEnvironment(Path("."), Path("rcssservermj"), ("K1", "T1"))
    return LeagueServer("127.0.0.1", port, 0, Path("."), 0, (), env)


@pytest.mark.parametrize("robot", BOOSTER_NAMES)
def test_agent_script_sends_the_same_bytes_as_our_client(tmp_path, robot):
    path, script = _export(tmp_path, robot)
    motion = read_league_motion(path)
    sensors = booster_layout(load_booster_model(robot)).joint_sensors
    ours = RecordingServer(sensors)
    play_on_server(_as_server(ours.port), robot, agent_trajectory(motion), motion.kp, motion.kd, team="Team")
    ours.close()
    theirs = RecordingServer(sensors)
    done = subprocess.run(
        [sys.executable, "-I", "-S", str(script), "--motion", str(path), "--port", str(theirs.port)],
        check=False,
        capture_output=True,
        text=True,
        timeout=60,
    )
    theirs.close()
    assert done.returncode == 0, done.stderr
    assert len(ours.messages) == len(theirs.messages) == 1 + agent_trajectory(motion).shape[0] + 1
    assert ours.messages[0] == theirs.messages[0] == f"(init {booster(robot).server_model} Team 1)".encode()
    assert ours.messages == theirs.messages
    assert "t =  1.00 s  torso height 0.670 m" in done.stdout


# ------------------------------------------------------------------------------------------ the real server


@pytest.fixture(scope="module")
def server():
    try:
        env = server_environment()
    except ServerNotInstalled as e:
        pytest.skip(f"{e}. CI sets it up: {SETUP_COMMAND}")
    with league_server(environment=env) as s:
        yield s


def _record(path: Path) -> tuple[np.ndarray, np.ndarray]:
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    assert [r["cycle"] for r in rows] == list(range(len(rows)))
    return np.array([r["torso_pos"][2] for r in rows]), np.array([r["q"] for r in rows])


@pytest.mark.parametrize("robot", BOOSTER_NAMES)
def test_agent_script_plays_the_file_on_the_real_server(tmp_path, server: LeagueServer, robot):
    path, script = _export(tmp_path, robot)
    motion = read_league_motion(path)
    record = tmp_path / "record.jsonl"
    done = subprocess.run(
        [
            sys.executable,
            "-I",
            "-S",
            str(script),
            "--motion",
            str(path),
            "--port",
            str(server.agent_port),
            "--record",
            str(record),
        ],
        check=False,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, f"{done.stdout}\n{done.stderr}\n{server.log_tail()}"
    assert "stands" in done.stdout.splitlines()[-1], done.stdout
    height, q = _record(record)
    sent = agent_trajectory(motion)
    assert height.shape == (sent.shape[0],) and q.shape == sent.shape
    assert height[25:].min() > 0.5, f"{robot}: torso height min {height[25:].min():.3f} m after 0.5 s"
    # tracking: the joints the server reports against the file's q, over the motion and the hold
    ramp = round(1.0 / AGENT_CYCLE)
    track = np.degrees(np.abs(q[ramp:] - sent[ramp:]))
    worst = np.unravel_index(track.argmax(), track.shape)
    assert track.max() <= TRACKING_LIMIT_DEG, (
        f"{robot}: tracking max {track.max():.2f} deg ({motion.robot} joint {worst[1]}, cycle {ramp + worst[0]}), "
        f"mean {track.mean():.3f} deg"
    )
    # the same commands in our replay: the documented gap
    ours = PDReplayEngine(robot, nthread=1).replay(sent, motion.kp, motion.kd)
    dh = np.abs(ours.torso_height[0] - height)
    dj = np.degrees(np.abs(ours.joint_angles[0] - q))
    assert dh.max() <= HEIGHT_GAP_LIMIT and dj.max() <= JOINT_GAP_LIMIT, (
        f"{robot}: ours vs the server: height gap {dh.max():.4f} m, joint gap {dj.max():.4f} deg"
    )
