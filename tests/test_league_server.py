"""The Booster T1 and K1 as RCSSServerMJ runs them: the models, our replay of the server's actuation, and the
real server (``rcsssmj`` 0.2.1 from its own venv) frame by frame beside it.

The tests that need the server skip with the set-up line when its venv is missing; ``.ci/run`` sets it up.
Measured gaps (2026-12-20, mujoco 4.2.0 here, 3.5.0 in the server): ``docs/league-server.md``.
"""

from __future__ import annotations

import os
import signal
import socket
import time

import mujoco
import numpy as np
import pytest

from nao_workbench.sim.errors import ModelError
from nao_workbench.sim.league_server import (
    SETUP_COMMAND,
    AgentConnectionError,
    InitRefused,
    LeagueServer,
    ServerCfg,
    ServerNotInstalled,
    ServerStartError,
    league_server,
    parse_perception,
    play_on_server,
    server_environment,
)
from nao_workbench.sim.pd_replay import (
    AGENT_CYCLE,
    BOOSTER_NAMES,
    PDReplayEngine,
    PDTrace,
    booster,
    booster_layout,
    load_booster_model,
    stand_trajectory,
)

# Largest frame-by-frame gap between our replay and the server's perceptions over the 3 s trajectory below,
# measured on both robots: 0.0010 m and 0.0100 deg, i.e. the server's truncation of what it sends (pos to
# 0.001 m, joint angles to 0.01 deg); our replay truncated the same way matches it exactly. The limits
# leave a factor 2 for the two MuJoCo versions.
HEIGHT_GAP_LIMIT = 0.002  # m
JOINT_GAP_LIMIT = 0.02  # deg


def _server_env():
    try:
        return server_environment()
    except ServerNotInstalled as e:
        pytest.skip(f"{e}. CI sets it up: {SETUP_COMMAND}")


@pytest.fixture(scope="module")
def server():
    env = _server_env()
    with league_server(environment=env) as s:
        yield s


def _gone(pid: int) -> bool:
    try:
        os.killpg(pid, 0)
    except ProcessLookupError:
        return True
    return False


def wave(robot: str, cycles: int) -> np.ndarray:
    """The stand pose held 0.5 s, then slow sines (0.5 Hz) on the head yaw, both shoulder pitches and a
    shallow squat (hips, knees, ankles), faded in over 0.5 s: no self-contact on either robot."""
    prof = booster(robot)
    layout = booster_layout(load_booster_model(robot))
    t = AGENT_CYCLE * np.arange(cycles)
    fade = np.clip((t - 0.5) / 0.5, 0.0, 1.0)
    s = np.sin(2 * np.pi * 0.5 * np.maximum(t - 0.5, 0.0)) * fade
    out = stand_trajectory(prof, cycles)
    for name, amp in (("he1", 0.4), ("lae1", 0.4), ("rae1", -0.4)):
        out[:, layout.actuators.index(name)] += amp * s
    for side in ("l", "r"):  # squat: knee bends 0.2 rad, hip and ankle take half each
        for joint, amp in (("le1", -0.1), ("le4", 0.2), ("le5", -0.1)):
            out[:, layout.actuators.index(side + joint)] += amp * (s + fade) / 2
    return out


def gaps(ours: PDTrace, theirs: PDTrace) -> tuple[np.ndarray, np.ndarray]:
    """(T,) torso-height gap, m, and (T,) largest joint-angle gap, deg, frame by frame."""
    dh = np.abs(ours.torso_height[0] - theirs.torso_height[0])
    dj = np.degrees(np.abs(ours.joint_angles[0] - theirs.joint_angles[0])).max(axis=1)
    return dh, dj


# ------------------------------------------------------------------------------------------------- models, no server


@pytest.mark.parametrize(("robot", "mass", "actuated"), [("booster-t1", 31.6, 23), ("booster-k1", 19.7, 22)])
def test_booster_models_load_with_their_masses_and_joints(robot, mass, actuated):
    m = load_booster_model(robot)
    layout = booster_layout(m)
    assert round(float(m.body_subtreemass[m.body("torso").id]), 1) == mass
    assert len(layout.actuators) == actuated == booster(robot).num_actuated
    assert m.nu == 3 * actuated  # _tau, _pos and _vel per joint, as the server drives them
    assert (m.opt.timestep, m.opt.density, m.opt.viscosity) == (0.005, 1.2, 2e-5)  # soccer/world.xml
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    limits = dict(zip(layout.actuators, layout.torque_limits[:, 1].tolist()))
    assert np.all(layout.torque_limits[:, 0] == -layout.torque_limits[:, 1])
    # one joint of each torque class, N m (the READMEs' tables)
    expected = (
        {"he1": 7, "lae1": 18, "te1": 30, "lle1": 45, "lle2": 30, "lle4": 60, "lle5": 20, "lle6": 15}
        if robot == "booster-t1"
        else {"he1": 6, "lae1": 14, "lle1": 30, "lle2": 35, "lle3": 20, "lle4": 40, "lle5": 20}
    )
    assert {a: limits[a] for a in expected} == expected
    assert ("te1" in limits) == (robot == "booster-t1")
    lo, hi = layout.lower, layout.upper
    pose = np.array(booster(robot).stand_pose)
    assert np.all((lo <= pose) & (pose <= hi)), "the stand pose lies inside the joint ranges"


def test_unknown_booster_name_lists_the_choices():
    with pytest.raises(ModelError, match="booster-t1, booster-k1"):
        booster("booster-t2")


def test_replay_rejects_targets_of_the_wrong_width():
    with pytest.raises(ValueError, match=r"\(T, 23\) or \(B, T, 23\)"):
        PDReplayEngine("booster-t1", nthread=1).replay(np.zeros((5, 22)))


def test_t1_zeros_with_kp50_kd1_stands_about_a_second_then_falls_in_our_replay():
    """The reference's fact (league-server.md), reproduced by our replay: standing at 1 s, down by 2 s."""
    tr = PDReplayEngine("booster-t1", nthread=1).replay(np.zeros((100, 23)), 50.0, 1.0)
    h, tilt = tr.torso_height[0], np.degrees(tr.tilt[0])
    assert h[49] > 0.65 and tilt[49] < 10, f"at 1 s: height {h[49]:.3f} m, tilt {tilt[49]:.1f} deg"
    assert h[-1] < 0.2 and tilt[-1] > 80, f"at 2 s: height {h[-1]:.3f} m, tilt {tilt[-1]:.1f} deg"
    assert tr.torso_pos[0, -1, 0] > -2.0 + 0.3, "it falls forward"


@pytest.mark.parametrize("robot", BOOSTER_NAMES)
def test_stand_pose_with_profile_gains_stands_5_s_in_our_replay(robot):
    tr = PDReplayEngine(robot, nthread=1).replay(stand_trajectory(robot, 250))
    h, tilt = tr.torso_height[0], np.degrees(tr.tilt[0])
    after_drop = h[25:]  # the K1 is beamed with its soles 0.45 m up and lands within 0.5 s
    assert after_drop.min() > 0.5 and tilt.max() < 5, (
        f"{robot}: height {after_drop.min():.3f} m, tilt {tilt.max():.1f} deg"
    )
    err = np.degrees(np.abs(tr.joint_angles[0, -1] - np.array(booster(robot).stand_pose)).max())
    assert err < 2.0, f"{robot}: holds the stand within {err:.2f} deg"


def test_replay_is_batched_and_independent_of_the_split():
    robot = "booster-t1"
    one = wave(robot, 30)
    targets = np.stack([one, one + 0.05, one])
    kp = np.array(booster(robot).kp)
    batched = PDReplayEngine(robot, nthread=2).replay(targets, kp[None].repeat(3, 0) * [[1.0], [0.8], [1.0]])
    single = PDReplayEngine(robot, nthread=1).replay(one)
    assert np.array_equal(batched.joint_angles[0], single.joint_angles[0])
    assert np.array_equal(batched.joint_angles[2], single.joint_angles[0])
    assert not np.array_equal(batched.joint_angles[1], single.joint_angles[0])


def test_perception_parser_reads_the_servers_format():
    msg = (
        b"(time (now 12.34))(GS (t 0.0) (pm BeforeKickOff) (tl Bench) (sl 0) (sr 0))"
        b"(quat (n torso_quat) (q 0.999 0.0 -0.01 0.0))(pos (n torso_pos) (p -2.0 0.0 0.672))"
        b"(GYR (n torso_gyro) (rt 0.1 0.2 0.3))(ACC (n torso_acc) (a 0.0 0.0 9.81))"
        b"(HJ (n q_hj1)(ax 10.0)(vx -90.0))(HJ (n q_hj2)(ax 0.0)(vx 0.0))(See (B (pol 2.0 0.0 -10.0)))"
    )
    p = parse_perception(msg)
    assert (p.time, p.play_mode) == (12.34, "BeforeKickOff")
    assert p.torso_pos.tolist() == [-2.0, 0.0, 0.672] and p.torso_quat[0] == 0.999
    q, v = p.angles_of(["q_hj2", "q_hj1"])
    assert np.allclose(q, [0.0, np.radians(10.0)]) and np.allclose(v, [0.0, np.radians(-90.0)])


# ---------------------------------------------------------------------------------------------- the real server


@pytest.mark.parametrize("robot", BOOSTER_NAMES)
def test_our_replay_matches_the_server_frame_by_frame(server: LeagueServer, robot):
    targets = wave(robot, 150)  # 3 s
    theirs = play_on_server(server, robot, targets)
    ours = PDReplayEngine(robot, nthread=1).replay(targets)
    assert np.allclose(theirs.time, ours.time, atol=0.011)
    assert np.allclose(theirs.torso_pos[0, 0, :2], [-2.0, 0.0], atol=0.01), "the beam put it at (-2, 0)"
    dh, dj = gaps(ours, theirs)
    msg = (
        f"{robot}, 150 cycles: torso height gap max {dh.max():.4f} m (mean {dh.mean():.5f}), joint gap max "
        f"{dj.max():.4f} deg (frame {int(dj.argmax())}); limits {HEIGHT_GAP_LIMIT} m, {JOINT_GAP_LIMIT} deg"
    )
    assert dh.max() <= HEIGHT_GAP_LIMIT and dj.max() <= JOINT_GAP_LIMIT, msg
    assert theirs.torso_height[0, 25:].min() > 0.5, f"{robot} stands through the wave on the server"


def test_init_with_an_unknown_robot_is_a_clear_error(server: LeagueServer):
    with server.client() as agent, pytest.raises(InitRefused, match=r"init T2 Bench 1.*K1, T1"):
        agent.init("T2")


def test_a_lost_connection_is_a_clear_error():
    env = _server_env()
    with league_server(environment=env) as s, s.client() as agent:
        agent.init("T1")
        os.killpg(s.pid, signal.SIGKILL)
        with pytest.raises(AgentConnectionError, match="closed the connection|lost the connection"):
            for _ in range(3):
                agent.send("(syn)")
                agent.perceive()


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_the_server_process_is_gone_after_the_context_also_after_an_exception(error):
    env = _server_env()
    with league_server(environment=env) as s:
        pid, workdir = s.pid, s.workdir
        assert not _gone(pid) and (workdir / "console.log").is_file()
    assert _gone(pid) and not workdir.exists()
    with pytest.raises(error), league_server(environment=env) as s:
        pid = s.pid
        raise error("inside the block")
    assert _gone(pid)


def test_a_server_that_cannot_start_names_the_command_and_its_log():
    env = _server_env()
    with socket.socket() as taken:  # bound without SO_REUSEADDR and not listening: the server's bind fails
        taken.bind(("127.0.0.1", 0))
        port = taken.getsockname()[1]
        t0 = time.monotonic()
        failed = pytest.raises(
            ServerStartError, match=rf"(?s)exited with status.*--aport {port}.*last lines of its log"
        )
        with failed, league_server(ServerCfg(agent_port=port), environment=env):
            pass
        assert time.monotonic() - t0 < 30


@pytest.mark.slow
@pytest.mark.parametrize("robot", BOOSTER_NAMES)
def test_stand_pose_stands_5_s_on_the_server(server: LeagueServer, robot):
    theirs = play_on_server(server, robot, stand_trajectory(robot, 250))
    ours = PDReplayEngine(robot, nthread=1).replay(stand_trajectory(robot, 250))
    h, tilt = theirs.torso_height[0], np.degrees(theirs.tilt[0])
    assert h[25:].min() > 0.5 and tilt.max() < 5, (
        f"{robot} on the server: height {h[25:].min():.3f} m, tilt {tilt.max():.1f} deg"
    )
    dh, dj = gaps(ours, theirs)
    assert dh.max() <= HEIGHT_GAP_LIMIT and dj.max() <= JOINT_GAP_LIMIT, (
        f"5 s: gaps {dh.max():.4f} m, {dj.max():.4f} deg"
    )


@pytest.mark.slow
def test_t1_zeros_with_kp50_kd1_falls_on_the_server_as_in_our_replay(server: LeagueServer):
    theirs = play_on_server(server, "booster-t1", np.zeros((100, 23)), 50.0, 1.0)
    ours = PDReplayEngine("booster-t1", nthread=1).replay(np.zeros((100, 23)), 50.0, 1.0)
    h = theirs.torso_height[0]
    assert h[49] > 0.65 and h[-1] < 0.2, f"server: {h[49]:.3f} m at 1 s, {h[-1]:.3f} m at 2 s"
    dh, _ = gaps(ours, theirs)
    assert dh.max() <= HEIGHT_GAP_LIMIT, f"the fall itself: height gap {dh.max():.4f} m"
