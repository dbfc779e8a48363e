"""The real RCSSServerMJ (``rcsssmj`` 0.2.1), run from its own environment: start it headless, play on it as an agent.

``rcsssmj`` pins ``mujoco==3.5.0``, so it cannot share our virtual environment: it runs as its own
process from its own venv, as the league runs it. :func:`server_environment` finds that venv
(:data:`SERVER_ENV_VAR`, default :data:`DEFAULT_SERVER_ENV`; set it up with :data:`SETUP_COMMAND`),
:func:`league_server` starts ``rcssservermj`` in sync mode on free ports and always kills its process
group on exit, :class:`AgentClient` speaks the league's agent protocol (4-byte big-endian length,
then an ASCII s-expression), and :func:`play_on_server` beams a Booster robot and plays a joint
trajectory, returning the same :class:`~nao_workbench.sim.pd_replay.PDTrace` as our own replay.

What the server does (its source; ``docs/league-server.md``): in sync mode (``--sync``, implied by
``--no-realtime``) each cycle it makes the perceptions, waits up to 5 s for exactly one action
message of every active agent (the reply to the previous perception), sends the perceptions, then
steps 4 x 5 ms with those actions. The simulation runs from the start, with or without agents, in
play mode ``BeforeKickOff``; nothing has to kick off for the physics to run, and beaming is allowed
only in ``BeforeKickOff`` (and after a goal). An unknown robot in ``init`` is not answered: the server
closes the connection.
"""

from __future__ import annotations

import contextlib
import os
import shlex
import signal
import socket
import subprocess
import tempfile
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, get_args

import numpy as np

from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.pd_replay import (
    AGENT_CYCLE,
    DEFAULT_BEAM,
    Beam,
    BoosterRobot,
    PDTrace,
    booster,
    booster_layout,
    load_booster_model,
)

__all__ = [
    "SERVER_PACKAGE",
    "SERVER_ENV_VAR",
    "DEFAULT_SERVER_ENV",
    "SETUP_COMMAND",
    "RuleBook",
    "LeagueServerError",
    "ServerNotInstalled",
    "ServerStartError",
    "AgentConnectionError",
    "InitRefused",
    "ServerEnvironment",
    "server_environment",
    "ServerCfg",
    "LeagueServer",
    "league_server",
    "Perception",
    "parse_sexp",
    "parse_perception",
    "AgentClient",
    "joint_commands",
    "play_on_server",
]

SERVER_PACKAGE = "rcsssmj==0.2.1"
"""The server release these modules were written against (its source was read for every timing claim)."""
SERVER_ENV_VAR = "NAO_RCSSSMJ_VENV"
"""Environment variable naming the server's venv; unset: :data:`DEFAULT_SERVER_ENV`."""
DEFAULT_SERVER_ENV = Path("~/.cache/nao-workbench/rcsssmj-venv")
"""Default location of the server's venv (``~`` expanded at use)."""
SETUP_COMMAND = f"python3 -m venv {DEFAULT_SERVER_ENV} && {DEFAULT_SERVER_ENV}/bin/pip install {SERVER_PACKAGE}"
"""The one-line set-up of the server's venv (``.ci/run`` runs it)."""

RuleBook = Literal["fifa", "ssim", "ssim26"]
"""``--rules`` choices of ``rcssservermj``."""

BEAM_PLAY_MODES = ("BeforeKickOff", "Goal_Left", "Goal_Right")
"""Play modes in which the server accepts ``beam`` (``SoccerReferee.is_beaming_allowed``)."""


class LeagueServerError(WorkbenchError):
    """The league server could not be used; the message says what happened and what to do."""


class ServerNotInstalled(LeagueServerError):
    """The server's venv is missing or incomplete."""


class ServerStartError(LeagueServerError):
    """``rcssservermj`` exited or did not open its agent port in time."""


class AgentConnectionError(LeagueServerError):
    """The agent connection was lost or timed out."""


class InitRefused(LeagueServerError):
    """The server closed the connection after ``init``: unknown robot, bad player number or full team."""


@dataclass(frozen=True)
class ServerEnvironment:
    """The venv the server runs from.

    Attributes:
        venv: the venv folder.
        executable: its ``bin/rcssservermj``.
        robots: the robot models it ships (``rcsssmj/resources/robots/*``), the names ``init`` accepts.
    """

    venv: Path
    executable: Path
    robots: tuple[str, ...]


def _default_env() -> Path:
    return Path(os.environ.get(SERVER_ENV_VAR) or DEFAULT_SERVER_ENV).expanduser()


def _find_environment(venv: Path) -> ServerEnvironment | None:
    exe = venv / "bin" / "rcssservermj"
    robots_dirs = sorted(venv.glob("lib/python*/site-packages/rcsssmj/resources/robots"))
    if not exe.is_file() or not robots_dirs:
        return None
    robots = tuple(sorted(p.parent.name for p in robots_dirs[0].glob("*/robot.xml")))
    return ServerEnvironment(venv=venv, executable=exe, robots=robots)


def server_environment(venv: str | Path | None = None, *, create: bool = False) -> ServerEnvironment:
    """The server's venv: ``venv``, else ``$NAO_RCSSSMJ_VENV``, else ``~/.cache/nao-workbench/rcsssmj-venv``.

    With ``create`` a missing venv is made (``python3 -m venv`` and ``pip install rcsssmj==0.2.1``,
    which needs the package index); without it a missing venv raises :class:`ServerNotInstalled`
    naming the set-up line.
    """
    path = Path(venv).expanduser() if venv is not None else _default_env()
    found = _find_environment(path)
    if found is not None:
        return found
    if not create:
        raise ServerNotInstalled(
            f"RCSSServerMJ is not installed at {path} (set {SERVER_ENV_VAR} to another venv); set it up with: "
            f"python3 -m venv {path} && {path}/bin/pip install {SERVER_PACKAGE}"
        )
    for cmd in (["python3", "-m", "venv", str(path)], [str(path / "bin" / "pip"), "install", "-q", SERVER_PACKAGE]):
        done = subprocess.run(cmd, check=False, capture_output=True, text=True)
        if done.returncode != 0:
            raise ServerNotInstalled(
                f"setting up the server venv failed: {shlex.join(cmd)}: {done.stderr.strip()[-2000:]}"
            )
    found = _find_environment(path)
    if found is None:
        raise ServerNotInstalled(f"{path}: {SERVER_PACKAGE} installed, but bin/rcssservermj or its robots are missing")
    return found


@dataclass(frozen=True)
class ServerCfg:
    """How :func:`league_server` runs ``rcssservermj``.

    Attributes:
        rules: the rule book (``--rules``): ``"fifa"``, ``"ssim"`` or ``"ssim26"``.
        host: the address it listens on.
        start_timeout: how long to wait for the agent port, s.
        reply_timeout: how long a client waits for each perception, s (the server waits 5 s for actions).
        keep_workdir: keep the working folder (``console.log``) after exit.
        agent_port: the agent port, or 0 for a free one.
        monitor_port: the monitor port, or 0 for a free one.
    """

    rules: RuleBook = "ssim26"
    host: str = "127.0.0.1"
    start_timeout: float = 60.0
    reply_timeout: float = 10.0
    keep_workdir: bool = False
    agent_port: int = 0
    monitor_port: int = 0

    def __post_init__(self) -> None:
        if self.rules not in get_args(RuleBook):
            raise ValueError(
                f"rules: {self.rules!r} is not a rule book; valid choices: {', '.join(get_args(RuleBook))}"
            )
        for name in ("start_timeout", "reply_timeout"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: must be > 0 s, got {getattr(self, name)!r}")
        for name in ("agent_port", "monitor_port"):
            if not 0 <= getattr(self, name) <= 65535:
                raise ValueError(f"{name}: must be 0 (a free port) or a port 1-65535, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class LeagueServer:
    """A running server (valid inside :func:`league_server`).

    Attributes:
        host: its address.
        agent_port: the agent port (``--aport``).
        monitor_port: the monitor port (``--mport``).
        workdir: its working folder, with ``console.log`` and its stdout (``stdout.log``).
        pid: the process id (also its process group id).
        command: the command line.
        environment: the venv it runs from.
        cfg: how it was started.
    """

    host: str
    agent_port: int
    monitor_port: int
    workdir: Path
    pid: int
    command: tuple[str, ...]
    environment: ServerEnvironment
    cfg: ServerCfg = field(default_factory=ServerCfg)

    def log_tail(self, lines: int = 20) -> str:
        """The last lines of ``console.log`` (or of the stdout when there is none)."""
        for name in ("console.log", "stdout.log"):
            path = self.workdir / name
            if path.is_file() and path.stat().st_size:
                return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
        return "(no log)"

    def client(self) -> AgentClient:
        """A new agent connection."""
        return AgentClient(self.host, self.agent_port, timeout=self.cfg.reply_timeout, server=self)


def _free_ports(host: str, count: int) -> list[int]:
    socks = []
    try:
        for _ in range(count):
            s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            s.bind((host, 0))
            socks.append(s)
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def _stop(proc: subprocess.Popen[bytes]) -> None:
    """Kill the server's process group: SIGTERM, then SIGKILL after 3 s."""
    for sig, wait in ((signal.SIGTERM, 3.0), (signal.SIGKILL, 5.0)):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, sig)
        try:
            proc.wait(timeout=wait)
            break
        except subprocess.TimeoutExpired:
            continue
    with contextlib.suppress(ProcessLookupError, PermissionError):  # children left in the group
        os.killpg(proc.pid, signal.SIGKILL)


_LOOP_STARTED = ("Running a parallel simulation update loop", "Running a sequential simulation update loop")
_FIRST_STEP_WAIT = 0.3  # s: the loop's first cycle; without agents it then steps thousands of times a second


def _simulating(workdir: Path) -> bool:
    """Whether the server's simulation loop has started (its ``console.log`` says so).

    The agent port opens before the world is built; an agent that is ready before the loop's first
    step crashes rcsssmj 0.2.1's simulation thread (its audio engine, ``a_forward``, has no data
    yet), after which the server shuts down. So the block starts only once the loop runs.
    """
    log = workdir / "console.log"
    try:
        text = log.read_text(errors="replace")
    except OSError:
        return False
    return any(line in text for line in _LOOP_STARTED)


@contextlib.contextmanager
def league_server(cfg: ServerCfg | None = None, environment: ServerEnvironment | None = None) -> Iterator[LeagueServer]:
    """Run ``rcssservermj --sync --no-realtime --no-render`` headless on free ports while the block runs.

    It starts in a new process group in a temporary working folder (it writes ``console.log``
    there); the block starts once its simulation loop runs and the agent port accepts connections. On exit, also on an exception
    or KeyboardInterrupt, the whole process group is killed. A server that exits or does not open
    its port in ``cfg.start_timeout`` raises :class:`ServerStartError` with the command and the
    last lines of its log.
    """
    cfg = cfg or ServerCfg()
    env = environment or server_environment()
    workdir = Path(tempfile.mkdtemp(prefix="rcssservermj-"))
    free = iter(_free_ports(cfg.host, 2))
    aport, mport = cfg.agent_port or next(free), cfg.monitor_port or next(free)
    cmd = (
        str(env.executable),
        "--sync",
        "--no-realtime",
        "--no-render",
        "--rules",
        cfg.rules,
        "--host",
        cfg.host,
        "--aport",
        str(aport),
        "--mport",
        str(mport),
    )
    with open(workdir / "stdout.log", "wb") as out:
        proc = subprocess.Popen(
            cmd, cwd=workdir, stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT, start_new_session=True
        )
    server = LeagueServer(cfg.host, aport, mport, workdir, proc.pid, cmd, env, cfg)
    try:
        deadline = time.monotonic() + cfg.start_timeout
        while True:
            if proc.poll() is not None:
                raise ServerStartError(
                    f"rcssservermj exited with status {proc.returncode} before opening its agent port: "
                    f"{shlex.join(cmd)}\n--- last lines of its log ({workdir}) ---\n{server.log_tail()}"
                )
            if _simulating(workdir):
                try:
                    with socket.create_connection((cfg.host, aport), timeout=0.5):
                        break  # the probe connection sends nothing; the server drops it as a disconnected agent
                except OSError:
                    pass
            if time.monotonic() > deadline:
                raise ServerStartError(
                    f"rcssservermj did not open its agent port {aport} within {cfg.start_timeout:g} s: "
                    f"{shlex.join(cmd)}\n--- last lines of its log ({workdir}) ---\n{server.log_tail()}"
                )
            time.sleep(0.1)
        time.sleep(_FIRST_STEP_WAIT)
        yield server
    finally:
        _stop(proc)
        if not cfg.keep_workdir:
            for p in sorted(workdir.rglob("*"), reverse=True):
                with contextlib.suppress(OSError):
                    p.unlink() if p.is_file() or p.is_symlink() else p.rmdir()
            with contextlib.suppress(OSError):
                workdir.rmdir()


# ---------------------------------------------------------------------------------------------------------------------
# Perceptions


def parse_sexp(text: str) -> list[object]:
    """Parse a sequence of s-expressions into nested lists of atom strings (``"(a (b 1))(c)"`` -> ``[["a", ["b", "1"]], ["c"]]``)."""
    stack: list[list[object]] = [[]]
    atom: list[str] = []
    for ch in text:
        if ch in "() \t\r\n":
            if atom:
                stack[-1].append("".join(atom))
                atom = []
            if ch == "(":
                stack.append([])
            elif ch == ")":
                if len(stack) == 1:
                    raise ValueError(f"unbalanced ')' in {text[:200]!r}")
                done = stack.pop()
                stack[-1].append(done)
        else:
            atom.append(ch)
    if atom:
        stack[-1].append("".join(atom))
    if len(stack) != 1:
        raise ValueError(f"unbalanced '(' in {text[:200]!r}")
    return stack[0]


@dataclass(frozen=True, eq=False)
class Perception:
    """One cycle's perception message, as the server sends it (truncated: 0.001 for pos/quat, 0.01 deg for joints).

    Attributes:
        time: simulation time (``(time (now T))``), s, truncated to 0.01 s.
        play_time: game time (``GS t``), s.
        play_mode: ``GS pm``, e.g. ``"BeforeKickOff"``.
        torso_pos: (3,) the ``torso_pos`` sensor, m, or NaN when absent.
        torso_quat: (4,) the ``torso_quat`` sensor, wxyz, or NaN when absent.
        joints: joint sensor names in message order (``"q_hj1"``, ...).
        joint_angles: (n,) rad.
        joint_speeds: (n,) rad/s.
    """

    time: float
    play_time: float
    play_mode: str
    torso_pos: np.ndarray
    torso_quat: np.ndarray
    joints: tuple[str, ...]
    joint_angles: np.ndarray
    joint_speeds: np.ndarray

    def angles_of(self, sensors: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """(angles, speeds) of the named joint sensors, rad and rad/s; a missing one is an error naming it."""
        index = {n: i for i, n in enumerate(self.joints)}
        missing = [s for s in sensors if s not in index]
        if missing:
            raise LeagueServerError(f"perception: no HJ for {missing}; it has {list(self.joints)}")
        ids = [index[s] for s in sensors]
        return self.joint_angles[ids], self.joint_speeds[ids]


def parse_perception(message: bytes | str) -> Perception:
    """Parse a perception message (time, game state, torso quat/pos, HJ joint states; the rest is skipped)."""
    text = message.decode("ascii", errors="replace") if isinstance(message, bytes | bytearray) else message
    t = play_time = float("nan")
    mode = ""
    pos = np.full(3, np.nan)
    quat = np.full(4, np.nan)
    names: list[str] = []
    ax: list[float] = []
    vx: list[float] = []

    def fields(node: list[object]) -> dict[str, list[object]]:
        return {str(c[0]): c[1:] for c in node[1:] if isinstance(c, list) and c}

    try:
        for node in parse_sexp(text):
            if not isinstance(node, list) or not node:
                continue
            head = node[0]
            if head == "time":
                t = float(str(fields(node)["now"][0]))
            elif head == "GS":
                f = fields(node)
                play_time = float(str(f["t"][0])) if "t" in f else play_time
                mode = str(f["pm"][0]) if "pm" in f else mode
            elif head in ("pos", "quat"):
                f = fields(node)
                if head == "pos" and f.get("n") == ["torso_pos"]:
                    pos = np.array([float(str(v)) for v in f["p"]])
                elif head == "quat" and f.get("n") == ["torso_quat"]:
                    quat = np.array([float(str(v)) for v in f["q"]])
            elif head == "HJ":
                f = fields(node)
                names.append(str(f["n"][0]))
                ax.append(float(str(f["ax"][0])))
                vx.append(float(str(f["vx"][0])))
    except (KeyError, IndexError, ValueError) as e:
        raise LeagueServerError(f"perception: cannot parse {text[:300]!r}: {e}") from None
    return Perception(t, play_time, mode, pos, quat, tuple(names), np.radians(ax), np.radians(vx))


# ---------------------------------------------------------------------------------------------------------------------
# Agent


def _num(x: float) -> str:
    """A float as text the server parses back exactly (``repr``, without numpy's wrapper)."""
    return repr(float(x))


def joint_commands(
    actuators: Sequence[str],
    q: np.ndarray,
    dq: np.ndarray,
    kp: np.ndarray,
    kd: np.ndarray,
    tau: np.ndarray,
) -> str:
    """``(<actuator> <q_deg> <dq_deg_per_s> <kp> <kd> <tau>)`` per joint; q in rad, dq in rad/s."""
    qd, dqd = np.degrees(np.asarray(q, dtype=float)), np.degrees(np.asarray(dq, dtype=float))
    return "".join(
        f"({a} {_num(qd[i])} {_num(dqd[i])} {_num(kp[i])} {_num(kd[i])} {_num(tau[i])})"
        for i, a in enumerate(actuators)
    )


class AgentClient:
    """One agent connection to a server: length-prefixed s-expression messages both ways.

    Use as a context manager (closes the socket). Every receive waits at most ``timeout`` s.
    """

    def __init__(self, host: str, port: int, *, timeout: float = 10.0, server: LeagueServer | None = None):
        self.host, self.port, self.timeout, self.server = host, int(port), float(timeout), server
        try:
            self._sock = socket.create_connection((host, self.port), timeout=self.timeout)
        except OSError as e:
            raise AgentConnectionError(f"cannot connect to the agent port {host}:{port}: {e}") from None
        self._sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

    def __enter__(self) -> AgentClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self._sock.close()

    def _context(self) -> str:
        return "" if self.server is None else f"\n--- last lines of the server log ---\n{self.server.log_tail(8)}"

    def send(self, message: str) -> None:
        """Send one message (ASCII)."""
        data = message.encode("ascii")
        try:
            self._sock.sendall(len(data).to_bytes(4, "big") + data)
        except OSError as e:
            raise AgentConnectionError(
                f"lost the connection to {self.host}:{self.port} while sending: {e}{self._context()}"
            ) from None

    def _recv_exact(self, n: int) -> bytes:
        buf = bytearray()
        while len(buf) < n:
            try:
                chunk = self._sock.recv(n - len(buf))
            except TimeoutError:
                raise AgentConnectionError(
                    f"no message from {self.host}:{self.port} within {self.timeout:g} s{self._context()}"
                ) from None
            except OSError as e:
                raise AgentConnectionError(
                    f"lost the connection to {self.host}:{self.port}: {e}{self._context()}"
                ) from None
            if not chunk:
                raise AgentConnectionError(f"the server closed the connection {self.host}:{self.port}{self._context()}")
            buf += chunk
        return bytes(buf)

    def receive(self) -> bytes:
        """The next message."""
        size = int.from_bytes(self._recv_exact(4), "big")
        return self._recv_exact(size)

    def perceive(self) -> Perception:
        """The next message, parsed."""
        return parse_perception(self.receive())

    def init(self, robot_model: str, team: str = "Bench", player_no: int = 1) -> Perception:
        """Send ``(init <robot> <team> <no>)`` and return the first perception; a refusal raises :class:`InitRefused`."""
        for name, value in (("robot", robot_model), ("team", team)):
            if not value or any(c in value for c in "() \t\n"):
                raise ValueError(f"{name}: {value!r} must be one word without parentheses")
        self.send(f"(init {robot_model} {team} {int(player_no)})")
        try:
            return self.perceive()
        except AgentConnectionError as e:
            known = f"; the server ships the robots: {', '.join(self.server.environment.robots)}" if self.server else ""
            raise InitRefused(
                f"the server refused (init {robot_model} {team} {int(player_no)}): it closed the connection instead of "
                f"sending a perception (unknown robot, player number or full team){known}\n({e})"
            ) from None


def play_on_server(
    server: LeagueServer,
    robot: str | BoosterRobot,
    targets: np.ndarray,
    kp: np.ndarray | Sequence[float] | float | None = None,
    kd: np.ndarray | Sequence[float] | float | None = None,
    *,
    dq: np.ndarray | Sequence[float] | float | None = None,
    tau: np.ndarray | Sequence[float] | float | None = None,
    beam: Beam = DEFAULT_BEAM,
    team: str = "Bench",
    player_no: int = 1,
) -> PDTrace:
    """Beam a Booster robot and play (T, n) joint commands (rad, actuator order) on the server, one per cycle.

    The message of reply ``k`` holds command ``k`` (the first also the beam); the state after command
    ``k`` has acted for a cycle arrives as perception ``k + 2`` (one cycle of delay, see the module
    docstring), so T + 1 replies are sent (the last only ``(syn)``) and perceptions 2 ... T + 1 are
    returned, frame by frame comparable with :meth:`PDReplayEngine.replay` of the same commands.
    Gains as there: a number, (n,) or (T, n); default the profile's.

    Returns:
        The per-cycle perceptions as a :class:`PDTrace` with B = 1 (truncated as the server sends them).
    """
    prof = booster(robot)
    layout = booster_layout(load_booster_model(prof))
    n = len(layout.actuators)
    t = np.asarray(targets, dtype=float)
    if t.ndim != 2 or t.shape[1] != n or t.shape[0] < 1 or not np.all(np.isfinite(t)):
        raise ValueError(f"targets: shape {np.shape(targets)}, expected finite (T, {n}) for {prof.name}")
    T = t.shape[0]

    def cycles(value: object, name: str, default: Sequence[float] | None) -> np.ndarray:
        a = np.asarray(value if value is not None else (0.0 if default is None else default), dtype=float)
        try:
            out = np.broadcast_to(a, (T, n))
        except ValueError:
            raise ValueError(f"{name}: shape {a.shape} does not fit; valid: a number, ({n},) or ({T}, {n})") from None
        if not np.all(np.isfinite(out)):
            raise ValueError(f"{name}: values must be finite")
        return out

    KP, KD, DQ, TAU = (
        cycles(kp, "kp", prof.kp),
        cycles(kd, "kd", prof.kd),
        cycles(dq, "dq", None),
        cycles(tau, "tau", None),
    )
    frames: list[Perception] = []
    with server.client() as agent:
        first = agent.init(prof.server_model, team, player_no)
        if first.play_mode not in BEAM_PLAY_MODES:
            raise LeagueServerError(
                f"play mode {first.play_mode!r}: the server accepts beam only in {', '.join(BEAM_PLAY_MODES)}"
            )
        seen = [first]
        for k in range(T + 1):
            msg = "" if k else f"(beam {_num(beam.x)} {_num(beam.y)} {_num(beam.theta)})"
            if k < T:
                msg += joint_commands(layout.actuators, t[k], DQ[k], KP[k], KD[k], TAU[k])
            agent.send(msg + "(syn)")
            seen.append(agent.perceive())
        frames = seen[2:]
    times = np.array([p.time for p in seen])
    steps = np.diff(times)
    if np.any(np.abs(steps - AGENT_CYCLE) > 0.0105):
        raise LeagueServerError(f"perception times do not advance by one 20 ms cycle each: {times[:8]} ...")
    pos = np.stack([p.torso_pos for p in frames])
    quat = np.stack([p.torso_quat for p in frames])
    q, v = zip(*(p.angles_of(layout.joint_sensors) for p in frames))
    return PDTrace(times[2:] - times[1], pos[None], quat[None], np.stack(q)[None], np.stack(v)[None])
