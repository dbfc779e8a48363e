"""Balance feedback during playback (sim/feedback.py): the law, its signs, its reference (the nominal replay,
which it leaves unchanged), the batched engine, the problem that tunes its gains, a run with it, and the motion
and exports that carry it."""

from __future__ import annotations

import json
import warnings
from dataclasses import replace

import numpy as np
import pytest
from export_samples import synthetic_info, synthetic_motion

from nao_workbench.export import ExportWarning, export_motion, read_basis, read_dense_csv
from nao_workbench.export.errors import ExportError
from nao_workbench.export.info import ExportInfo
from nao_workbench.export.source import resolve_export_source
from nao_workbench.optim.basis import BasisSpec
from nao_workbench.optim.experiments.cross_robot import cross_assess
from nao_workbench.optim.jobs import start_stored_run
from nao_workbench.optim.methods import apply_method
from nao_workbench.optim.problem import StabilisationProblem
from nao_workbench.optim.run import RunConfig, RunConfigError, robust_perturbations
from nao_workbench.optim.store import RunStore
from nao_workbench.sim.errors import MotionError
from nao_workbench.sim.feedback import GAIN_NAMES, STARTING_FEEDBACK, BalanceFeedback, feedback_corrections
from nao_workbench.sim.joints import joint_index
from nao_workbench.sim.motion import Motion
from nao_workbench.sim.orientation import rpy_from_quat, tilt_from_quat
from nao_workbench.sim.perturb import Perturbations, PerturbedReplayEngine
from nao_workbench.sim.rollout import FeedbackRows


@pytest.fixture(scope="module")
def engine() -> PerturbedReplayEngine:
    return PerturbedReplayEngine(nthread=2)


def _stand(frames: int = 75) -> np.ndarray:
    return np.zeros((frames, 22))


def _pushed(engine: PerturbedReplayEngine, force: tuple[float, float, float], feedback: BalanceFeedback | None):
    """The stand replayed with a 0.1 s torso push at motion frame 10."""
    p = Perturbations.none(1, engine.model.nbody)
    p = replace(p, push_force=np.array([force], float), push_start=np.array([10]), push_cycles=5)
    return engine.replay_perturbed(_stand()[None], p, feedback=feedback)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"ankle_pitch": 2.5}, "ankle_pitch must be within"),
        ({"tilt_hip_pitch": -3.0}, "tilt_hip_pitch must be within"),
        ({"hip_roll": float("nan")}, "hip_roll must be within"),
        ({"smoothing": 0.0}, "smoothing must be within"),
        ({"max_correction": 2.0}, "max_correction must be within"),
    ],
)
def test_bad_feedback_settings_name_the_field(kwargs, message):
    with pytest.raises(ValueError, match=message):
        BalanceFeedback(**kwargs)


def test_stored_feedback_round_trips_and_unknown_keys_list_the_valid_ones():
    fb = BalanceFeedback(ankle_pitch=0.07, hip_roll=-0.02, smoothing=0.4)
    assert BalanceFeedback.from_dict(fb.to_dict()) == fb
    assert BalanceFeedback.from_dict(None) is None
    with pytest.raises(ValueError, match="valid keys: ankle_pitch"):
        BalanceFeedback.from_dict({"ankle_pitch": 0.1, "knee": 0.1})
    with pytest.raises(ValueError, match="needs 8 gains"):
        fb.with_gains([0.1, 0.2])


def test_corrections_follow_the_torso_axes_and_are_capped():
    gains = np.array([[0.1, 0.2, 0.3, 0.4, 1.0, 0.0, 0.0, 2.0]])
    tilt = np.array([[0.01, 0.02]])  # roll, pitch deviation, rad
    rate = np.array([[0.1, 1.0, 9.0]])  # roll, pitch, yaw rate deviation, rad/s
    corr = feedback_corrections(gains, tilt, rate, cap=0.15)
    assert corr[0, joint_index("LAnklePitch")] == corr[0, joint_index("RAnklePitch")] == pytest.approx(0.1 + 0.02)
    assert corr[0, joint_index("LHipPitch")] == pytest.approx(0.15)  # 0.2 capped
    assert corr[0, joint_index("RAnkleRoll")] == pytest.approx(0.03)
    assert corr[0, joint_index("LHipRoll")] == pytest.approx(0.04 + 0.02)
    assert corr[0, joint_index("LKneePitch")] == 0.0 and corr[0, joint_index("HeadYaw")] == 0.0


def test_zero_gains_replay_exactly_open_loop(engine):
    t = synthetic_motion().angles
    open_loop = engine.replay(t)
    zero = engine.replay(t, feedback=BalanceFeedback())
    rows = engine.replay(np.stack([t, t]), feedback=FeedbackRows(np.zeros((2, 8)), 0.3, 0.05))
    np.testing.assert_array_equal(zero.qpos, open_loop.qpos)
    np.testing.assert_array_equal(rows.qpos[1], open_loop.qpos[0])


def test_per_row_gains_equal_separate_replays(engine):
    t = synthetic_motion().angles
    a, b = BalanceFeedback(ankle_pitch=0.1), BalanceFeedback(ankle_roll=0.2, hip_pitch=-0.05)
    both = engine.replay(np.stack([t, t]), feedback=FeedbackRows(np.stack([a.gains(), b.gains()]), 0.3, 0.05))
    np.testing.assert_array_equal(both.qpos[0], engine.replay(t, feedback=a).qpos[0])
    np.testing.assert_array_equal(both.qpos[1], engine.replay(t, feedback=b).qpos[0])
    assert not np.array_equal(both.qpos[0], both.qpos[1])
    with pytest.raises(ValueError, match=r"shape \(2, 8\)"):
        engine.replay(np.stack([t, t]), feedback=FeedbackRows(np.zeros((3, 8)), 0.3, 0.05))


def test_the_law_leaves_the_nominal_replay_unchanged_and_acts_when_the_world_differs(engine):
    """Around its own nominal replay the deviation is zero bit for bit, so the closed-loop nominal replay is the
    open-loop one; in a perturbed world the same law changes the replay."""
    t = synthetic_motion().angles
    nominal = engine.replay(t)
    ref = nominal.feedback_reference(0)
    law = BalanceFeedback(ankle_pitch=0.2, tilt_ankle_pitch=1.0, ankle_roll=0.2, tilt_ankle_roll=1.0)
    np.testing.assert_array_equal(engine.replay(t, feedback=law, reference=ref).qpos, nominal.qpos)
    p = replace(Perturbations.none(1, engine.model.nbody), joint_offset=np.full((1, 22), 0.01))
    free = engine.replay_perturbed(t[None], p)
    closed = engine.replay_perturbed(t[None], p, feedback=law, reference=ref)
    assert not np.array_equal(free.qpos, closed.qpos)


@pytest.mark.parametrize("axis, gain", [(0, "ankle_pitch"), (1, "ankle_roll"), (0, "tilt_ankle_pitch")])
def test_positive_gains_oppose_a_push(engine, axis, gain):
    """A 12 N push forward (x) or sideways (y) tips the standing robot less with the law than without:
    the module's sign convention, checked in physics."""
    force = [0.0, 0.0, 0.0]
    force[axis] = 12.0
    tilt = 1 - axis  # a push along x pitches the torso (rpy index 1), along y rolls it (index 0)
    free = _pushed(engine, tuple(force), None)
    size = 0.5 if gain.startswith("tilt") else 0.1
    closed = _pushed(engine, tuple(force), BalanceFeedback(**{gain: size}))
    wrong = _pushed(engine, tuple(force), BalanceFeedback(**{gain: -size}))
    peak = {
        k: float(np.abs(r.torso_rpy[0, :, tilt] - r.torso_rpy[0, 0, tilt]).max())
        for k, r in (("free", free), ("closed", closed), ("wrong", wrong))
    }
    assert peak["closed"] < peak["free"] < peak["wrong"], peak


def test_the_problem_tunes_the_gains_beside_the_traces(engine):
    """K worlds per candidate: the nominal one open loop (its replay is the reference), the others closed around
    it with the candidate's own gains; each replay equals the same replay made alone."""
    motion = synthetic_motion()
    sets = robust_perturbations(3, motion.num_frames, engine.model.nbody, seed=1)
    p = StabilisationProblem(
        motion,
        BasisSpec("sigmoid", 4),
        engine=engine,
        feedback=STARTING_FEEDBACK,
        tune_feedback=True,
        residual=True,
        perturbations=sets,
    )
    assert p.dim == 4 * 12 + len(GAIN_NAMES)
    x0 = p.x0()
    np.testing.assert_array_equal(x0[-8:], STARTING_FEEDBACK.gains())
    x = np.stack([x0, x0])
    x[1, -8:] = [0.2, 0.0, -0.1, 0.0, 0.5, 0.0, 0.5, 0.0]
    ev = p.evaluate(x)
    assert ev.terms.total.shape == (2,)
    fb = p.motion_for(x[1]).feedback
    assert fb is not None and fb.gains().tolist() == [0.2, 0.0, -0.1, 0.0, 0.5, 0.0, 0.5, 0.0]
    traces = p.traces(x[1:])
    np.testing.assert_array_equal(ev.replay.qpos[1], engine.replay(traces).qpos[0])  # the nominal world
    again = p.evaluate_targets(traces, feedback=FeedbackRows(fb.gains()[None], fb.smoothing, fb.max_correction))
    assert again.terms.total[0] == pytest.approx(ev.terms.total[1], abs=0)
    np.testing.assert_array_equal(again.replay.qpos[0], ev.replay.qpos[1])
    with pytest.raises(Exception, match="tune_feedback needs a feedback"):
        StabilisationProblem(motion, BasisSpec("sigmoid", 4), engine=engine, tune_feedback=True)
    with pytest.raises(Exception, match="needs perturbed replays"):
        StabilisationProblem(motion, BasisSpec("sigmoid", 4), engine=engine, feedback=STARTING_FEEDBACK)


def test_run_config_feedback_lists_the_modes():
    with pytest.raises(RunConfigError, match="feedback must be one of off, fixed, tuned"):
        RunConfig(feedback="pid")
    with pytest.raises(RunConfigError, match="needs robust_replays >= 2"):
        RunConfig(feedback="tuned", robust_replays=1)
    assert RunConfig().feedback == "off"
    assert apply_method(RunConfig(), "ours-feedback").method() == "ours-feedback"


def test_a_run_with_feedback_stores_the_law_its_reference_and_a_verdict_its_exports_reproduce(tmp_path):
    """A short ours-feedback run: the result carries its gains and the nominal replay's reference; its CSV and basis
    exports read back with both, and the success test of the read-back motion (margin included) is the stored one."""
    cfg = apply_method(RunConfig(num_params=4, popsize=6, budget_evals=12, seed=3), "ours-feedback")
    store = RunStore(tmp_path / "store")
    job = start_stored_run(store, synthetic_motion(), cfg)
    job.execute()
    rec = store.get_run(job.run_id)
    best = store.load_motion(job.run_id, "best")
    assert best.feedback is not None and "feedback_reference" in best.meta
    source = store.load_motion(job.run_id, "source")
    stored = rec.assessment["verdicts"]["result"]
    for fmt, read in (("csv", read_dense_csv), ("basis", read_basis)):
        motion, info = resolve_export_source(job.run_id, store.root)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExportWarning)
            path = export_motion(motion, fmt, tmp_path / f"{fmt}-out", info=info)[0]
        back = read(path)
        assert back.feedback == best.feedback
        assert back.meta["feedback_reference"] == best.meta["feedback_reference"]
        again = cross_assess(source, back.angles, rec.config, rec.config.robot, feedback=back.feedback).as_dict()
        v = again["verdicts"]["result"]
        assert (v["success"], v["margin_share"], v["standing_share"]) == (
            stored["success"],
            stored["margin_share"],
            stored["standing_share"],
        ), fmt


def test_a_motion_carries_its_feedback_through_a_file(tmp_path):
    fb = BalanceFeedback(ankle_pitch=0.05, tilt_ankle_roll=0.3)
    m = synthetic_motion().with_angles(synthetic_motion().angles, meta={"feedback": fb.to_dict()})
    assert Motion.load(m.save(tmp_path / "m.npz")).feedback == fb
    assert synthetic_motion().feedback is None
    bad = m.with_angles(m.angles, meta={"feedback": {"ankle_pitch": 3.0}})
    with pytest.raises(MotionError, match="meta 'feedback' is invalid"):
        _ = bad.feedback


@pytest.mark.parametrize("fmt, read", [("csv", read_dense_csv), ("basis", read_basis)])
def test_exports_carry_the_law_and_warn_that_the_angles_are_open_loop(tmp_path, fmt, read):
    fb = BalanceFeedback(ankle_pitch=0.05, ankle_roll=0.03)
    m = synthetic_motion()
    m = m.with_angles(m.angles, meta={"feedback": fb.to_dict()})
    info = synthetic_info()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ExportWarning)
        paths = export_motion(m, fmt, tmp_path / f"out.{fmt}", info=info)
    assert any("open-loop angles" in str(w.message) for w in caught)
    assert read(paths[0]).feedback == fb
    sidecar = json.loads(paths[-1].read_text())
    assert sidecar["run"]["feedback"]["ankle_pitch"] == 0.05
    with pytest.raises(ExportError, match="ExportInfo.feedback"):
        ExportInfo(feedback={"ankle_pitch": 9.0})


def test_the_loops_tilt_is_the_orientation_modules_roll_and_pitch():
    """The agent loop reads the tilt with the cheap third-row formula; it is rpy_from_quat's roll and pitch bit for bit."""
    q = np.random.default_rng(0).normal(size=(500, 4))
    np.testing.assert_array_equal(tilt_from_quat(q), rpy_from_quat(q)[:, :2])
