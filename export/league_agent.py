#!/usr/bin/env python3
"""Play a Nao Motion Workbench league motion file on RCSSServerMJ (rcsssmj 0.2.1) as one agent.

Standard library only: copy this file and the motion file (JSON) anywhere and run

    python3 AGENT.py --motion MOTION.json [--host 127.0.0.1] [--port 60000] [--team Team] [--number 1]

against a server started in sync mode (``rcssservermj --sync ...``; the league's agent port is 60000).
The agent sends ``(init <robot> <team> <number>)``, beams the robot, commands the file's stand pose
and moves from it to the motion's first frame over ``--ramp`` s (default 1 s), plays the motion one
20 ms cycle at a time (each reply ends with ``(syn)``), holds the last frame ``--hold`` s (default
1 s), prints the torso height once a second and exits: 0 when the torso ended above ``--fallen-below``
(default half its height after the ramp), 1 when it fell, 2 on a connection or file error.

The protocol (what the server expects; the workbench's own client, ``sim/league_server.py``, sends
the very same bytes, which its tests check): every message is a 4-byte big-endian length and an
ASCII s-expression; per joint and cycle ``(<actuator> <q deg> <dq deg/s> <kp> <kd> <tau>)``; numbers
written as Python's ``repr`` of the float (read back exactly). The reply to perception k acts during
the step after perception k + 1, so the state after command k arrives as perception k + 2.
"""

from __future__ import annotations

import argparse
import json
import math
import socket
import sys

FORMAT = "nao-workbench-league-motion"
"""The ``format`` field of the motion files this agent plays."""


def num(x: float) -> str:
    """A float as text the server parses back exactly."""
    return repr(float(x))


def joint_commands(actuators, q, dq, kp, kd, tau) -> str:
    """``(<actuator> <q_deg> <dq_deg_per_s> <kp> <kd> <tau>)`` per joint; q in rad, dq in rad/s."""
    return "".join(
        f"({a} {num(math.degrees(q[i]))} {num(math.degrees(dq[i]))} {num(kp[i])} {num(kd[i])} {num(tau[i])})"
        for i, a in enumerate(actuators)
    )


def beam_message(x: float, y: float, theta_deg: float) -> str:
    """``(beam <x> <y> <theta_deg>)``."""
    return f"(beam {num(x)} {num(y)} {num(theta_deg)})"


def init_message(robot_model: str, team: str, number: int) -> str:
    """``(init <robot> <team> <number>)``."""
    return f"(init {robot_model} {team} {int(number)})"


def agent_trajectory(motion: dict, ramp_s: float, hold_s: float) -> list[list[float]]:
    """The q (rad) commanded each cycle: the stand pose moving to frame 0 over ``ramp_s``, the motion, the hold."""
    stand, q = motion["stand_pose"], motion["q"]
    ramp = max(0, round(ramp_s / motion["cycle_s"]))
    hold = max(0, round(hold_s / motion["cycle_s"]))
    out = [[s + (f - s) * (k + 1) / ramp for s, f in zip(stand, q[0])] for k in range(ramp)]
    return out + [list(row) for row in q] + [list(q[-1]) for _ in range(hold)]


class Connection:
    """One agent connection: length-prefixed messages both ways."""

    def __init__(self, host: str, port: int, timeout: float):
        self.sock = socket.create_connection((host, port), timeout=timeout)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

    def send(self, message: str) -> None:
        data = message.encode("ascii")
        self.sock.sendall(len(data).to_bytes(4, "big") + data)

    def _exact(self, n: int) -> bytes:
        buf = bytearray()
        while len(buf) < n:
            chunk = self.sock.recv(n - len(buf))
            if not chunk:
                raise ConnectionError("the server closed the connection")
            buf += chunk
        return bytes(buf)

    def receive(self) -> str:
        return self._exact(int.from_bytes(self._exact(4), "big")).decode("ascii", errors="replace")

    def close(self) -> None:
        self.sock.close()


def _expressions(text: str) -> list:
    """Nested lists of atoms from s-expressions."""
    stack: list[list] = [[]]
    atom = ""
    for ch in text:
        if ch in "() \t\r\n":
            if atom:
                stack[-1].append(atom)
                atom = ""
            if ch == "(":
                stack.append([])
            elif ch == ")" and len(stack) > 1:
                done = stack.pop()
                stack[-1].append(done)
        else:
            atom += ch
    return stack[0]


def perception(text: str) -> dict:
    """Time (s), play mode, torso position (m) and joint angles (rad, by sensor name) of a perception."""
    out: dict = {"time": float("nan"), "play_mode": "", "torso_pos": None, "joints": {}}
    for node in _expressions(text):
        if not isinstance(node, list) or not node:
            continue
        fields = {c[0]: c[1:] for c in node[1:] if isinstance(c, list) and c}
        if node[0] == "time":
            out["time"] = float(fields["now"][0])
        elif node[0] == "GS" and "pm" in fields:
            out["play_mode"] = fields["pm"][0]
        elif node[0] == "pos" and fields.get("n") == ["torso_pos"]:
            out["torso_pos"] = [float(v) for v in fields["p"]]
        elif node[0] == "HJ":
            out["joints"][fields["n"][0]] = math.radians(float(fields["ax"][0]))
    return out


def load_motion(path: str) -> dict:
    """The motion file, checked for what this agent uses."""
    with open(path, encoding="utf-8") as f:
        motion = json.load(f)
    if motion.get("format") != FORMAT:
        raise ValueError(f"{path}: not a league motion file (format {motion.get('format')!r}, expected {FORMAT!r})")
    n = len(motion["actuators"])
    for key in ("stand_pose", "kp", "kd"):
        if len(motion[key]) != n:
            raise ValueError(f"{path}: {key} has {len(motion[key])} values for {n} actuators")
    if not motion["q"] or any(len(row) != n for row in motion["q"]):
        raise ValueError(f"{path}: q must be a non-empty list of rows of {n} angles")
    return motion


def play(args: argparse.Namespace) -> int:
    motion = load_motion(args.motion)
    acts, sensors, n = motion["actuators"], motion["joint_sensors"], len(motion["actuators"])
    kp, kd, zero = motion["kp"], motion["kd"], [0.0] * n
    trajectory = agent_trajectory(motion, args.ramp, args.hold)
    beam = motion["beam"]
    cycle = motion["cycle_s"]
    conn = Connection(args.host, args.port, args.timeout)
    record = open(args.record, "w", encoding="utf-8") if args.record else None  # noqa: SIM115 (closed below)
    heights: list[float] = []
    try:
        conn.send(init_message(motion["server_model"], args.team, args.number))
        seen = [perception(conn.receive())]
        for k in range(len(trajectory) + 1):
            msg = beam_message(beam["x"], beam["y"], beam["theta_deg"]) if k == 0 else ""
            if k < len(trajectory):
                msg += joint_commands(acts, trajectory[k], zero, kp, kd, zero)
            conn.send(msg + "(syn)")
            seen.append(perception(conn.receive()))
            if len(seen) > 2:  # the state after command len(seen) - 3
                p = seen[-1]
                frame = len(seen) - 3
                height = p["torso_pos"][2] if p["torso_pos"] else float("nan")
                heights.append(height)
                if record:
                    q = [p["joints"].get(s, float("nan")) for s in sensors]
                    record.write(
                        json.dumps({"cycle": frame, "time": p["time"], "torso_pos": p["torso_pos"], "q": q}) + "\n"
                    )
                if (frame + 1) % round(1.0 / cycle) == 0:
                    print(f"t = {(frame + 1) * cycle:5.2f} s  torso height {height:.3f} m", flush=True)
    finally:
        conn.close()
        if record:
            record.close()
    ramp = max(0, round(args.ramp / cycle))
    settled = heights[ramp - 1] if ramp else heights[0]
    limit = args.fallen_below if args.fallen_below is not None else 0.5 * settled
    fell = heights[-1] < limit
    print(
        f"done: {len(trajectory)} cycles, torso height min {min(heights):.3f} m, last {heights[-1]:.3f} m: "
        + ("fell" if fell else "stands"),
        flush=True,
    )
    return 1 if fell else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--motion", required=True, help="the league motion file (JSON)")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=60000, help="the server's agent port")
    parser.add_argument("--team", default="Team")
    parser.add_argument("--number", type=int, default=1, help="player number")
    parser.add_argument("--ramp", type=float, default=1.0, help="s from the stand pose to the first frame")
    parser.add_argument("--hold", type=float, default=1.0, help="s the last frame is held")
    parser.add_argument("--fallen-below", type=float, default=None, help="m; default half the height after the ramp")
    parser.add_argument("--timeout", type=float, default=10.0, help="s to wait for each perception")
    parser.add_argument("--record", default=None, help="write each cycle's perception here (JSON lines)")
    args = parser.parse_args(argv)
    try:
        return play(args)
    except (OSError, ValueError, KeyError, ConnectionError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
