"""The stabilisation problem (paper §3.2): optimise basis parameters of some joint traces so the
replayed motion stays close to the capture, both in torso orientation and in joint angles.

``StabilisationProblem.evaluate`` turns a population of parameter vectors into target traces in
one matrix product, replays them in one batched physics call and returns the fitness terms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from nao_workbench.optim.basis import BasisSpec, TraceModel
from nao_workbench.optim.success import capture_pelvis
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.feedback import GAIN_NAMES, MAX_GAIN, BalanceFeedback
from nao_workbench.sim.fitness import FALLEN_TORSO_ERROR, FitnessTerms, fall_penalty_share, fitness
from nao_workbench.sim.foot_fitness import FootCharge
from nao_workbench.sim.joints import LEG_JOINTS, joint_index
from nao_workbench.sim.metrics import FootPhase, reference_features, scored_window
from nao_workbench.sim.motion import CONTROL_FPS, Motion
from nao_workbench.sim.perturb import PerturbationConfig, Perturbations, PerturbedReplayEngine, sample_perturbations
from nao_workbench.sim.range_fitness import RangeCharge
from nao_workbench.sim.rollout import AGENT_CYCLE, FeedbackRows, Replay, ReplayEngine

__all__ = ["Evaluation", "StabilisationProblem", "led_angles", "FALL_RATE_COST"]

FALL_RATE_COST = 0.5
"""rad^2 per unit of fall rate over a candidate's perturbed replays (one of 8 falling: +0.0625), on top of
each fallen replay's own charge: a fall late in the fall check costs its replay little (a share of the
frames), and the margin is about how often the robot falls, not when."""


def led_angles(angles: np.ndarray, frames: int) -> np.ndarray:
    """(T, J) ``angles`` shifted ``frames`` earlier: frame t holds frame t + frames, the last frame held."""
    a = np.asarray(angles, dtype=float)
    if frames < 0:
        raise ValueError(f"a lead of {frames} frames is negative")
    return a[np.minimum(np.arange(a.shape[0]) + frames, a.shape[0] - 1)]


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Fitness terms and the replay of one evaluated population."""

    terms: FitnessTerms
    replay: Replay
    targets: np.ndarray  # (P, T, 22), rad


class StabilisationProblem:
    """A motion, its basis model and the physics that judges candidates.

    Args:
        motion: the captured motion (50 Hz); its angles and torso orientation are the references.
        spec: basis kind and parameters per trace.
        joints: joints whose basis parameters are optimised (default: the 12 leg joints); a joint of the
            engine's robot without its own motor (:attr:`sim.robots.RobotProfile.coupled_joints`) is left out
            and commands its leader's trace.
        error_joints: joints over which the joint error is measured (default: the optimised ones).
        engine: the replay engine (a new one on all cores if None).
        early_stop: stop each candidate's physics at its fall (:attr:`sim.rollout.EpisodeConfig.stop_fallen`);
            its remaining frames are charged the joint error of its state at the fall and the torso
            error of a robot lying down (:data:`sim.fitness.FALLEN_TORSO_ERROR`), about what a full
            replay charges; the paper: False (every candidate simulated to its end).
        fall_penalty: rad^2 added per share of frames after a fall (:func:`sim.fitness.fitness`); the paper: 0.
        residual: the commanded trace is the *captured* trace plus the basis model's change from
            the least-squares fit (``captured + model(x) - model(x0)``), so the search starts from the
            capture with all its detail and cannot lose what the fit smooths away; the paper: False
            (the commanded trace is the model itself).
        fall_check: s of holding the last frame after the scored hold that are replayed, never
            scored, but count as the episode for falls (the fall flag and ``fall_penalty``), as in the
            success test (:mod:`optim.success`); the paper: 0.
        command_lead: s by which the commanded traces run ahead of the capture (whole 20 ms frames):
            the basis model is fitted to the capture shifted that much earlier (its last frame held),
            so a controller that lags the command by about as much tracks the capture itself
            (:attr:`sim.robots.RobotProfile.command_lead`); errors are still measured against the
            capture as recorded; the paper: 0.
        perturbations: K sets (:class:`sim.perturb.Perturbations`, the first one nominal by
            convention): every candidate is replayed under each of them, P x K simulations in one
            batched call (common random numbers: every candidate meets the same K worlds), early stop
            and fall check as for one replay, and its fitness is the mean of its K fitnesses plus
            ``fall_rate_cost`` x the share of them that fell (:data:`FALL_RATE_COST`); it counts
            as fallen when its first replay falls or at least half of them do. The engine must be a
            :class:`sim.perturb.PerturbedReplayEngine`. None (the paper): one nominal replay.
        feedback: the balance feedback closed in every perturbed replay (:mod:`sim.feedback`), around the
            candidate's own nominal replay (the first of its K, replayed first: inert there, so the nominal
            replay is the open-loop one); None: open loop (the paper). Needs ``perturbations``.
        tune_feedback: the feedback's 8 gains are searched beside the traces: the last 8 entries of a
            parameter vector, started at ``feedback``'s gains (and clipped to +-:data:`sim.feedback.MAX_GAIN`).
        foot_charge: charge what the feet do against the capture's contact schedule (:mod:`sim.foot_fitness`: planted
            soles that rise or slide, lifted ones that stay low), phase by phase of the reference measured as the
            success test measures it (:func:`optim.success.capture_pelvis`); None: the paper's fitness.
        range_charge: charge a captured leg joint that moves > 20 deg and keeps too little of its range, and a
            trunk that keeps too little of a captured lean of 10 deg or more (:mod:`sim.range_fitness`, the success
            test's criteria 1 and 4d); None: the paper's fitness.
        correction_weights: (T, 22) per capture frame and joint, the share of the search's correction that is
            commanded (0: as captured there; :class:`optim.swing_legs.SwingLegs`), shifted with ``command_lead`` like
            the traces; needs ``residual``. None: the whole correction everywhere.
    """

    def __init__(
        self,
        motion: Motion,
        spec: BasisSpec,
        *,
        joints: tuple[str, ...] = LEG_JOINTS,
        error_joints: tuple[str, ...] | None = None,
        engine: ReplayEngine | None = None,
        early_stop: bool = False,
        fall_penalty: float = 0.0,
        residual: bool = False,
        fall_check: float = 0.0,
        command_lead: float = 0.0,
        perturbations: Perturbations | None = None,
        fall_rate_cost: float = FALL_RATE_COST,
        feedback: BalanceFeedback | None = None,
        tune_feedback: bool = False,
        correction_weights: np.ndarray | None = None,
        foot_charge: FootCharge | None = None,
        range_charge: RangeCharge | None = None,
    ) -> None:
        if abs(motion.fps - CONTROL_FPS) > 1e-9:
            raise WorkbenchError(
                f"motion {motion.name!r} is at {motion.fps} Hz; optimisation needs {CONTROL_FPS:g} Hz frames"
            )
        if motion.num_frames < max(2, spec.num_params):
            raise WorkbenchError(
                f"motion {motion.name!r} has {motion.num_frames} frames; a {spec.kind} basis with N = {spec.num_params} "
                f"needs at least {max(2, spec.num_params)} (use fewer parameters or a longer segment)"
            )
        if not (math.isfinite(command_lead) and 0.0 <= command_lead <= 0.5):
            raise WorkbenchError(f"command_lead must be within 0..0.5 s, got {command_lead!r}")
        self.motion = motion
        self.spec = spec
        self.lead_frames = int(round(command_lead / AGENT_CYCLE))
        self.commanded_reference = led_angles(motion.angles, self.lead_frames)
        self.engine = engine or ReplayEngine()
        # a joint without its own motor (the H25's RHipYawPitch) is not optimised: it commands its leader's trace
        self._coupled = [(joint_index(f), joint_index(lead)) for f, lead in self.engine.robot.coupled_joints]
        self._lower, self._upper = self.engine.robot.lower_limits(), self.engine.robot.upper_limits()
        followers = {f for f, _ in self.engine.robot.coupled_joints}
        self.error_joints = tuple(error_joints) if error_joints else tuple(joints)
        self.joints = tuple(j for j in joints if j not in followers)
        self.model = TraceModel.fit(spec, self.commanded_reference, self.joints)
        self.early_stop = bool(early_stop)
        self.fallen_torso: float | None = FALLEN_TORSO_ERROR if self.early_stop else None
        self.fall_penalty = float(fall_penalty)
        self.residual = bool(residual)
        self.fall_check_frames = int(round(fall_check / AGENT_CYCLE))
        self._offset = self.commanded_reference - self.model.traces() if residual else None
        self._weights: np.ndarray | None = None
        if correction_weights is not None:
            w = np.asarray(correction_weights, dtype=float)
            if not residual:
                raise WorkbenchError("correction_weights weigh a correction to the captured traces: they need residual")
            if w.shape != motion.angles.shape or not np.all((w >= 0.0) & (w <= 1.0)):
                raise WorkbenchError(
                    f"correction_weights must be {motion.angles.shape} shares within 0..1, got shape {w.shape}"
                )
            self._weights = led_angles(w, self.lead_frames)
        if perturbations is not None and not isinstance(self.engine, PerturbedReplayEngine):
            raise WorkbenchError("perturbed evaluations need a PerturbedReplayEngine")
        self.perturbations = perturbations
        self.fall_rate_cost = float(fall_rate_cost)
        self._resample: tuple[PerturbationConfig, np.random.Generator] | None = None
        if tune_feedback and feedback is None:
            raise WorkbenchError("tune_feedback needs a feedback to start from (its filter, cap and first gains)")
        if feedback is not None and perturbations is None:
            raise WorkbenchError(
                "balance feedback acts on the deviation from the nominal replay: it needs perturbed replays"
                " (robust_replays > 1)"
            )
        self.feedback = feedback
        self.tune_feedback = bool(tune_feedback)
        self.foot_charge, self.range_charge = foot_charge, range_charge
        self._foot_phases: tuple[FootPhase, ...] = ()
        self._moving_ranges: dict[str, float] = {}
        self._lean_peak = 0.0
        if (foot_charge is not None and motion.skeleton is not None) or range_charge is not None:
            ref = reference_features(motion, self.engine.model, capture_pelvis(motion))
            if foot_charge is not None and motion.skeleton is not None:
                self._foot_phases = ref.feet
            if range_charge is not None:
                self._moving_ranges = {j: float(ref.ranges[j]) for j in ref.moving_joints}
                self._lean_peak = float(ref.lean_peak)

    @property
    def dim(self) -> int:
        """Number of optimised parameters: N x len(joints), and the 8 feedback gains when they are tuned."""
        return self.model.dim + (len(GAIN_NAMES) if self.tune_feedback else 0)

    def feedback_of(self, vector: np.ndarray) -> BalanceFeedback | None:
        """The gyro feedback that one parameter vector plays with (None: open loop)."""
        if self.feedback is None or not self.tune_feedback:
            return self.feedback
        return self.feedback.with_gains(self._gains(np.asarray(vector)[None])[0])

    def _gains(self, population: np.ndarray) -> np.ndarray:
        """(P, 8) the feedback gains of (P, dim) vectors, clipped to the accepted range."""
        return np.clip(population[:, self.model.dim :], -MAX_GAIN, MAX_GAIN)

    def _feedback_rows(self, population: np.ndarray) -> "FeedbackRows | BalanceFeedback | None":
        if self.feedback is None or not self.tune_feedback:
            return self.feedback
        return FeedbackRows(self._gains(population), self.feedback.smoothing, self.feedback.max_correction)

    @property
    def replays(self) -> int:
        """Replays per candidate (K, 1 without perturbations)."""
        return 1 if self.perturbations is None else self.perturbations.size

    @property
    def episode_time(self) -> float:
        """Simulated time of one evaluation (settle + motion + hold, once per replay), s."""
        return self.engine.episode_cycles(self.motion.num_frames) * AGENT_CYCLE * self.replays

    def x0(self) -> np.ndarray:
        """The least-squares parameters of the optimised joints (the start of every optimiser), and the
        feedback's gains when they are tuned."""
        x = self.model.initial_vector()
        if self.tune_feedback:
            assert self.feedback is not None  # checked in __init__
            x = np.concatenate([x, self.feedback.gains()])
        return x

    def evaluate(self, population: np.ndarray) -> Evaluation:
        """Replay (P, dim) parameter vectors in one batched call; return their fitness (a generation:
        with :meth:`resample_perturbations`, its K - 1 perturbed worlds are drawn anew first)."""
        if self._resample is not None and self.perturbations is not None:
            config, rng = self._resample
            drawn = sample_perturbations(
                config, self.perturbations.size - 1, self.motion.num_frames, self.engine.model.nbody, rng
            )
            self.perturbations = Perturbations.concat([self.perturbations.take(np.arange(1)), drawn])
        population = np.atleast_2d(population)
        return self.evaluate_targets(self.traces(population), feedback=self._feedback_rows(population))

    def resample_perturbations(self, config: PerturbationConfig, seed: int) -> None:
        """Draw the perturbed worlds (all but the first) anew for every generation, from ``seed``."""
        self._resample = (config, np.random.default_rng([int(seed), 0x5EED, 1]))

    def traces(self, population: np.ndarray) -> np.ndarray:
        """(P, T, 22) commanded traces of (P, dim) parameter vectors, within the robot's joint ranges (rad)."""
        targets = self.model.population_traces(np.atleast_2d(population)[:, : self.model.dim])
        targets = targets if self._offset is None else targets + self._offset[None]
        if self._weights is not None:  # the correction (targets - the led capture), weighted per frame and joint
            ref = self.commanded_reference[None]
            targets = ref + self._weights[None] * (targets - ref)
        for follower, leader in self._coupled:
            targets[:, :, follower] = targets[:, :, leader]
        # the robot's joint ranges, as the replay engine clips every target: the stored and exported result is what
        # was replayed (a correction may push a trace past a limit, which the physics never saw)
        return np.clip(targets, self._lower, self._upper)

    def initial_traces(self) -> np.ndarray:
        """(T, 22) the traces the search starts from: the least-squares fit (residual: the capture)."""
        return self.traces(self.x0()[None])[0]

    def evaluate_targets(
        self, targets: np.ndarray, *, feedback: "FeedbackRows | BalanceFeedback | None | str" = "problem"
    ) -> Evaluation:
        """Replay (P, T, 22) explicit target traces (e.g. the captured motion itself), K times each under
        :attr:`perturbations` when given; ``feedback``: the gyro feedback (default: the problem's, at its
        starting gains; rows: one per trace)."""
        targets = np.asarray(targets, dtype=float)
        fb = self.feedback if isinstance(feedback, str) else feedback
        if self.perturbations is None:
            terms, r = self._judge(targets, None, fb)
            return Evaluation(terms=terms, replay=r, targets=targets)
        t = targets if targets.ndim == 3 else targets[None]
        P, K = t.shape[0], self.perturbations.size
        if isinstance(fb, FeedbackRows):
            fb = fb.take(np.repeat(np.arange(P), K))
        terms, r = self._judge(np.repeat(t, K, axis=0), self.perturbations.take(np.tile(np.arange(K), P)), fb, K)

        def mean(x: np.ndarray) -> np.ndarray:
            return np.asarray(x, dtype=float).reshape(P, K).mean(axis=1)

        fell = terms.fallen.reshape(P, K)
        share = fell.mean(axis=1)
        terms = FitnessTerms(
            total=mean(terms.total) + self.fall_rate_cost * share,
            torso=mean(terms.torso),
            joint=mean(terms.joint),
            fallen=fell[:, 0] | (share >= 0.5),
            diverged=np.asarray(terms.diverged.reshape(P, K).any(axis=1)),
            penalty=None if terms.penalty is None else mean(terms.penalty),
            fallen_share=share,
        )
        return Evaluation(terms=terms, replay=r.rows(np.arange(P) * K), targets=targets)

    def _replay(
        self,
        targets: np.ndarray,
        sets: Perturbations | None,
        feedback: "FeedbackRows | BalanceFeedback | None",
        worlds: int = 1,
    ) -> Replay:
        """Rows of ``worlds`` consecutive replays per candidate, the first nominal; with ``feedback`` the nominal
        ones first, then the others closed around them (two batched calls)."""
        if sets is None:
            return self.engine.replay(targets, stop_fallen=self.early_stop)
        assert isinstance(self.engine, PerturbedReplayEngine)  # checked in __init__
        if feedback is None or worlds <= 1:
            return self.engine.replay_perturbed(targets, sets, stop_fallen=self.early_stop)
        B = targets.shape[0]
        nominal = np.arange(0, B, worlds)
        others = np.setdiff1d(np.arange(B), nominal)
        nom = self.engine.replay_perturbed(targets[nominal], sets.take(nominal), stop_fallen=self.early_stop)
        rows = FeedbackRows.of(feedback, B)
        if rows is None:  # every gain 0: open loop
            rest = self.engine.replay_perturbed(targets[others], sets.take(others), stop_fallen=self.early_stop)
        else:
            own = others // worlds  # each replay's candidate: its nominal replay is the reference
            assert nom.torso_tilt is not None and nom.torso_rate is not None
            rows = rows.take(others).with_reference(nom.torso_tilt[own], nom.torso_rate[own])
            rest = self.engine.replay_perturbed(
                targets[others], sets.take(others), stop_fallen=self.early_stop, feedback=rows
            )
        return Replay.concat([nom, rest]).rows(np.argsort(np.concatenate([nominal, others])))

    def _judge(
        self,
        targets: np.ndarray,
        sets: Perturbations | None,
        feedback: "FeedbackRows | BalanceFeedback | None" = None,
        worlds: int = 1,
    ) -> tuple[FitnessTerms, Replay]:
        """Fitness terms and the scored replay of (B, T, 22) targets, one replay each (set i for row i), in
        groups of ``worlds`` per candidate (the first nominal)."""
        n = self.fall_check_frames
        if not n:
            r = self._replay(targets, sets, feedback, worlds)
            terms = fitness(
                r,
                self.motion.angles,
                self.motion.torso,
                self.error_joints,
                fall_penalty=self.fall_penalty,
                fallen_torso=self.fallen_torso,
            )
            return self._with_charges(terms, r), r
        t = targets if targets.ndim == 3 else targets[None]
        full = self._replay(np.concatenate([t, np.repeat(t[:, -1:], n, axis=1)], axis=1), sets, feedback, worlds)
        r = scored_window(full, t.shape[1] + self.engine.config.hold_cycles)
        terms = fitness(r, self.motion.angles, self.motion.torso, self.error_joints, fallen_torso=self.fallen_torso)
        penalty = np.where(terms.diverged, 0.0, fall_penalty_share(full, self.fall_penalty))
        terms = FitnessTerms(
            total=terms.total + penalty,
            torso=terms.torso,
            joint=terms.joint,
            fallen=full.fallen.copy(),
            diverged=terms.diverged,
            penalty=penalty,
        )
        return self._with_charges(terms, r), r

    def _with_charges(self, terms: FitnessTerms, r: Replay) -> FitnessTerms:
        """``terms`` with the feet's and the ranges' charges (:attr:`foot_charge`, :attr:`range_charge`) added to each
        total (a diverged replay keeps its own)."""
        charge = np.zeros(r.batch_size)
        if self.foot_charge is not None and self._foot_phases:
            charge += self.foot_charge.charges(r, self._foot_phases, self.engine.model)
        if self.range_charge is not None:
            charge += self.range_charge.charges(r, self._moving_ranges, self._lean_peak)
        if not charge.any():
            return terms
        return replace(terms, total=terms.total + np.where(terms.diverged, 0.0, charge))

    def motion_for(self, vector: np.ndarray, *, name: str | None = None, meta: dict | None = None) -> Motion:
        """The Motion commanded by one parameter vector (keeps the capture's torso and skeleton); with
        feedback, its ``meta["feedback"]`` holds the gains it plays with (:meth:`sim.feedback.BalanceFeedback.to_dict`;
        the reference is its nominal replay, :func:`optim.run.with_feedback_reference`)."""
        fb = self.feedback_of(vector)
        extra = {} if fb is None else {"feedback": fb.to_dict()}
        return self.motion.with_angles(
            self.traces(np.asarray(vector)[None])[0],
            name=name or self.motion.name,
            meta={**self.motion.meta, **extra, **(meta or {})},
        )
