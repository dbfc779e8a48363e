"""The stabilisation problem (paper §3.2): optimise basis parameters of some joint traces so the
replayed motion stays close to the capture, both in torso orientation and in joint angles.

``StabilisationProblem.evaluate`` turns a population of parameter vectors into target traces in
one matrix product, replays them in one batched physics call and returns the fitness terms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nao_workbench.optim.basis import BasisSpec, TraceModel
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.fitness import FALLEN_TORSO_ERROR, FitnessTerms, fall_penalty_share, fitness
from nao_workbench.sim.joints import LEG_JOINTS, joint_index
from nao_workbench.sim.metrics import scored_window
from nao_workbench.sim.motion import CONTROL_FPS, Motion
from nao_workbench.sim.rollout import AGENT_CYCLE, Replay, ReplayEngine

__all__ = ["Evaluation", "StabilisationProblem", "led_angles"]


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
    ) -> None:
        if abs(motion.fps - CONTROL_FPS) > 1e-9:
            raise WorkbenchError(f"motion {motion.name!r} is at {motion.fps} Hz; optimisation needs {CONTROL_FPS:g} Hz frames")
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

    @property
    def dim(self) -> int:
        """Number of optimised parameters, N x len(joints)."""
        return self.model.dim

    @property
    def episode_time(self) -> float:
        """Simulated time of one evaluation (settle + motion + hold), s."""
        return self.engine.episode_cycles(self.motion.num_frames) * AGENT_CYCLE

    def x0(self) -> np.ndarray:
        """The least-squares parameters of the optimised joints (the start of every optimiser)."""
        return self.model.initial_vector()

    def evaluate(self, population: np.ndarray) -> Evaluation:
        """Replay (P, dim) parameter vectors in one batched call; return their fitness."""
        return self.evaluate_targets(self.traces(population))

    def traces(self, population: np.ndarray) -> np.ndarray:
        """(P, T, 22) commanded traces of (P, dim) parameter vectors (rad)."""
        targets = self.model.population_traces(np.atleast_2d(population))
        targets = targets if self._offset is None else targets + self._offset[None]
        for follower, leader in self._coupled:
            targets[:, :, follower] = targets[:, :, leader]
        return targets

    def initial_traces(self) -> np.ndarray:
        """(T, 22) the traces the search starts from: the least-squares fit (residual: the capture)."""
        return self.traces(self.x0()[None])[0]

    def evaluate_targets(self, targets: np.ndarray) -> Evaluation:
        """Replay (P, T, 22) explicit target traces (e.g. the captured motion itself)."""
        targets = np.asarray(targets, dtype=float)
        n = self.fall_check_frames
        if not n:
            r = self.engine.replay(targets, stop_fallen=self.early_stop)
            terms = fitness(r, self.motion.angles, self.motion.torso, self.error_joints, fall_penalty=self.fall_penalty,
                            fallen_torso=self.fallen_torso)
            return Evaluation(terms=terms, replay=r, targets=targets)
        t = targets if targets.ndim == 3 else targets[None]
        full = self.engine.replay(np.concatenate([t, np.repeat(t[:, -1:], n, axis=1)], axis=1), stop_fallen=self.early_stop)
        r = scored_window(full, t.shape[1] + self.engine.config.hold_cycles)
        terms = fitness(r, self.motion.angles, self.motion.torso, self.error_joints, fallen_torso=self.fallen_torso)
        penalty = np.where(terms.diverged, 0.0, fall_penalty_share(full, self.fall_penalty))
        terms = FitnessTerms(total=terms.total + penalty, torso=terms.torso, joint=terms.joint, fallen=full.fallen.copy(),
                             diverged=terms.diverged, penalty=penalty)
        return Evaluation(terms=terms, replay=r, targets=targets)

    def motion_for(self, vector: np.ndarray, *, name: str | None = None, meta: dict | None = None) -> Motion:
        """The Motion commanded by one parameter vector (keeps the capture's torso and skeleton)."""
        return self.motion.with_angles(
            self.traces(np.asarray(vector)[None])[0], name=name or self.motion.name, meta={**self.motion.meta, **(meta or {})}
        )
