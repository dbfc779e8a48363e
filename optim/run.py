"""An optimisation run: (motion, basis, N, algorithm, options, seed, budget) -> a stabilised motion.

A run reports every generation (:class:`GenerationReport`) to a callback, can be stopped from
any thread at any moment (it finishes the generation in flight, then returns its best so far),
and returns a :class:`RunResult` with the best parameters, the best motion, its replay metrics
and its fall flag.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any, Literal

import numpy as np

from nao_workbench.optim.basis import BasisKind, BasisSpec
from nao_workbench.optim.methods import DEFAULT_METHOD, get_method
from nao_workbench.optim.optimizers import OptimizerName, make_optimizer, options_class
from nao_workbench.optim.optimizers.registry import elitist_options
from nao_workbench.optim.problem import Evaluation, StabilisationProblem
from nao_workbench.optim.settings import MAX_BUDGET, RUN_SETTINGS, RunConfigError
from nao_workbench.optim.success import BASELINES, Assessment, SuccessCriteria, Verdict, assess, perturbed_engine
from nao_workbench.optim.swing_legs import swing_legs
from nao_workbench.sim.feedback import FEEDBACK_MODES, STARTING_FEEDBACK, BalanceFeedback
from nao_workbench.sim.foot_fitness import DEFAULT_FOOT_CHARGE
from nao_workbench.sim.joints import JOINT_NAMES, LEG_JOINTS
from nao_workbench.sim.model import AGENT_CYCLE
from nao_workbench.sim.motion import Motion
from nao_workbench.sim.perturb import PerturbationConfig, Perturbations, sample_perturbations
from nao_workbench.sim.range_fitness import DEFAULT_RANGE_CHARGE
from nao_workbench.sim.robots import DEFAULT_SERVO_VARIANT, SERVO_VARIANTS, RobotProfile, servo_variants_of
from nao_workbench.sim.robots import robot as robot_profile
from nao_workbench.sim.rollout import Replay, ReplayEngine

__all__ = [
    "RunConfig",
    "GenerationReport",
    "RunResult",
    "OptimizationRun",
    "RunConfigError",
    "MAX_BUDGET",
    "MAX_ROBUST_REPLAYS",
    "MAX_RESTART_AFTER",
    "restart_seed",
    "continued_step",
    "TestOutcome",
    "assessment_success",
    "optimizer_options",
    "robust_perturbations",
    "servo_variant_perturbations",
    "variant_assessment",
]

_DEFAULT_METHOD_FIELDS: dict[str, Any] = get_method(DEFAULT_METHOD).run_fields()
_PAPER_METHOD_FIELDS: dict[str, Any] = get_method("paper").run_fields()

TestOutcome = Literal["passes", "fails the margin", "fails"]
"""What :meth:`OptimizationRun._passes` found: the whole test passed, the nominal replay passed and the margin failed,
or the nominal replay failed."""

_NOMINAL = SuccessCriteria(margin_replays=0)
"""The success test without its margin: a candidate's first check (one replay; the margin only if it passes)."""

MAX_ROBUST_REPLAYS = 64
"""Most replays per candidate a run takes."""
MAX_RESTART_AFTER = 1000
"""Most generations ``RunConfig.restart_after`` takes."""


def restart_seed(seed: int, restarts: int) -> int:
    """The optimiser's seed after ``restarts`` restarts from the start (``RunConfig.restart_after``)."""
    return seed + 1000 * restarts


def continued_step(step: float, sigma0: float) -> float:
    """The step size a search goes on from once its worlds grew: the one it reached, else ``sigma0``."""
    return step if math.isfinite(step) and step > 0 else sigma0


def robust_perturbations(
    replays: int, num_frames: int, nbody: int, seed: int, config: PerturbationConfig | None = None
) -> Perturbations:
    """The K sets a robust run judges its candidates in: the nominal world first, then K - 1 drawn from
    ``config`` (default: the real-robot sizes) with a generator seeded by the run's ``seed``."""
    nominal = Perturbations.none(1, nbody)
    if replays <= 1:
        return nominal
    rng = np.random.default_rng([int(seed), 0x5EED])
    drawn = sample_perturbations(config or PerturbationConfig(), replays - 1, num_frames, nbody, rng)
    return Perturbations.concat([nominal, drawn])


def servo_variant_perturbations(
    sets: Perturbations, robot: "str | RobotProfile"
) -> tuple[Perturbations, tuple[str, ...]]:
    """``sets`` (K worlds) once on every servo variant of ``robot`` (:func:`sim.robots.servo_variants_of`:
    ``robot``'s own first, with the model's own servos; then each other variant's servo set): V x K sets,
    variant-major, and the V variant names."""
    own = robot_profile(robot)
    parts, names = [], []
    for p in servo_variants_of(own):
        servos = (
            None
            if p.name == own.name
            else (p.servos or SERVO_VARIANTS[p.base_name][DEFAULT_SERVO_VARIANT[p.base_name]])
        )
        parts.append(sets.with_servos(servos))
        names.append(p.name)
    return Perturbations.concat(parts), tuple(names)


@dataclass(frozen=True)
class RunConfig:
    """Everything that defines a run besides the motion.

    Attributes:
        basis: ``"sigmoid"`` or ``"polynomial"``.
        num_params: N, basis parameters per trace.
        algorithm: ``"cmaes"``, ``"xnes"`` or ``"pso"``.
        popsize: candidates per generation (paper: 50).
        sigma0: initial standard deviation of the parameters (paper: 0.06).
        budget_evals: evaluation budget (None: use ``budget_sim_time``).
        budget_sim_time: budget in simulated seconds (the paper's "5 hours simulated time"), or None.
        seed: random seed of the optimiser.
        robot: the robot profile the motion is stabilised on (:mod:`sim.robots`; runs stored before
            profiles existed read as ``"simspark"``).
        joints: joints whose traces are optimised (default: the 12 leg joints).
        options: algorithm options (fields of its options dataclass, e.g. ``{"adaptation_sampling": True}`` for xNES).
        early_stop: stop a fallen candidate's physics at its fall (:class:`optim.problem.StabilisationProblem`).
        fall_penalty: rad^2 per share of frames after a fall, added to the fitness.
        residual: optimise a change to the captured traces instead of the basis traces themselves.
        fall_check: s of extra hold replayed (not scored) in which a fall still counts.
        command_lead: command the traces ahead of the capture by the robot's tracking lag
            (:attr:`sim.robots.RobotProfile.command_lead`; :class:`optim.problem.StabilisationProblem`).
        keep_moving_leg: command a swinging leg's hip pitch, hip roll and knee as captured, as the capture's
            contact schedule says (:func:`optim.swing_legs.swing_legs`): one swinging foot, out of the search; both,
            each searched only while its foot is down; the other leg traces keep the balance; errors and the
            success test still cover every joint of ``joints``. No effect on a motion without a swinging foot.
        feedback: the gyro loop closed during every replay (:mod:`sim.feedback`): ``"off"`` (open loop),
            ``"fixed"`` (:data:`sim.feedback.STARTING_FEEDBACK`) or ``"tuned"`` (its gains searched beside the
            traces), closed in the perturbed replays around each candidate's nominal one (needs
            ``robust_replays`` > 1); the result's motion carries the gains it plays with (``Motion.feedback``).
        robust_replays: K, replays per candidate: the nominal world and K - 1 perturbed ones
            (:func:`robust_perturbations`: the real-robot sizes of :class:`sim.perturb.PerturbationConfig`,
            drawn once per run from ``seed``), all P x K in one batched call; the fitness is the mean
            (:class:`optim.problem.StabilisationProblem`). 0 or 1: one nominal replay (the paper).
        foot_charge: add the feet's charge to the fitness (:mod:`sim.foot_fitness`, :data:`sim.foot_fitness.DEFAULT_FOOT_CHARGE`):
            planted soles that slide or rise and lifted ones left low, phase by phase of the capture's contact schedule
            (no effect on a motion without a capture skeleton).
        lift_weight: the feet's charge of a lifted phase left low, rad^2 (:attr:`sim.foot_fitness.FootCharge.lift_weight`).
        range_charge: add the ranges' charge (:mod:`sim.range_fitness`): a moving leg joint that keeps too little of
            its captured range, a trunk too little of its captured lean.
        elitist: CMA-ES keeps the best candidate so far in its population (pycma's ``CMA_elitist``): each candidate is
            judged in the same ``robust_replays`` worlds, so the best stays the best, and without it the search drifted
            from a candidate standing in every world into a region where every candidate fell (the catalogue's knees,
            seed 4: its best at 200 evaluations, every later generation's best 16-22 times worse); PSO keeps its bests by
            design, xNES ignores it.
        grow_worlds: 0, or the worlds every candidate is judged in once a best candidate passes the success test in its
            nominal replay and fails its margin (it stands in the ``robust_replays`` worlds it was searched in, not in
            others): the run keeps its worlds, adds ``grow_worlds`` - ``robust_replays`` drawn anew (the same sizes,
            another stream of the run's draw seed), judges its best again in all of them and goes on from it with a
            fresh optimiser at the step size reached (:meth:`OptimizationRun.run`); once per run. No effect unless it
            exceeds ``robust_replays`` >= 2, nor with ``all_servo_variants``.
        restart_after: 0, or the generations in a row the search may go on while its best candidate so far falls in
            every one of its ``robust_replays`` worlds (one replay: in its nominal world): then the optimiser starts
            again from the run's start at ``sigma0`` with another seed, the best so far kept
            (:meth:`OptimizationRun.run`; counted anew after each restart, so a run restarts at most
            ``budget // (popsize x restart_after)`` times). A run whose best never falls everywhere that long is never
            touched: it runs as without the setting.
        stop_at_success: end the run at the first best candidate that passes the whole success test (checked, with
            its margin, on the start if it stands and after each generation that improves a best that stands;
            :meth:`OptimizationRun.run`: a start that passes ends the run at 0 evaluations), so the budget is a cap
            (the command line's and the web app's default, :class:`optim.request.RunRequest`); False spends the
            whole budget (a grid's runs, and runs stored before the setting). Ignored with ``all_servo_variants``,
            whose success needs every variant.
        all_servo_variants: replay every candidate on every servo variant of ``robot``
            (:func:`sim.robots.servo_variants_of`: the H25's ``derived`` and ``hulks``), the nominal world and the
            ``robust_replays`` - 1 perturbed ones on each, all in one batched call (per-simulation servo
            values); the fitness is the mean over all of them + the fall-rate charge, and the success test
            judges the result on each variant (``assessment["servo_variants"]``; :attr:`RunResult.success`
            needs all). Default off; records stored before it read as off. Not a method setting.
        The method's settings (:meth:`optim.methods.Method.run_fields`) are the fitness and trace settings of
        :mod:`optim.methods`; their defaults are the default method's (``ours``), so ``RunConfig()`` is what the command line, the web app and a grid
        without ``methods`` run (:func:`optim.methods.apply_method` gives ``paper``'s).

    One budget: ``budget_evals`` or ``budget_sim_time``, not both (neither: the default evaluation budget).
    """

    basis: BasisKind = RUN_SETTINGS["basis"].default
    num_params: int = RUN_SETTINGS["num_params"].default
    algorithm: OptimizerName = RUN_SETTINGS["algorithm"].default
    popsize: int = RUN_SETTINGS["popsize"].default
    sigma0: float = RUN_SETTINGS["sigma0"].default
    budget_evals: int | None = None
    budget_sim_time: float | None = RUN_SETTINGS["budget_sim_time"].default
    seed: int = RUN_SETTINGS["seed"].default
    robot: str = RUN_SETTINGS["robot"].default
    joints: tuple[str, ...] = LEG_JOINTS
    options: dict[str, Any] = field(default_factory=dict)
    early_stop: bool = _DEFAULT_METHOD_FIELDS["early_stop"]
    fall_penalty: float = _DEFAULT_METHOD_FIELDS["fall_penalty"]
    residual: bool = _DEFAULT_METHOD_FIELDS["residual"]
    fall_check: float = _DEFAULT_METHOD_FIELDS["fall_check"]
    command_lead: bool = _DEFAULT_METHOD_FIELDS["command_lead"]
    keep_moving_leg: bool = _DEFAULT_METHOD_FIELDS["keep_moving_leg"]
    robust_replays: int = _DEFAULT_METHOD_FIELDS["robust_replays"]
    feedback: str = _DEFAULT_METHOD_FIELDS["feedback"]
    all_servo_variants: bool = False
    foot_charge: bool = _DEFAULT_METHOD_FIELDS["foot_charge"]
    lift_weight: float = _DEFAULT_METHOD_FIELDS["lift_weight"]
    range_charge: bool = _DEFAULT_METHOD_FIELDS["range_charge"]
    elitist: bool = _DEFAULT_METHOD_FIELDS["elitist"]
    grow_worlds: int = _DEFAULT_METHOD_FIELDS["grow_worlds"]
    restart_after: int = _DEFAULT_METHOD_FIELDS["restart_after"]
    stop_at_success: bool = False

    def __post_init__(self) -> None:
        if self.budget_evals is None and self.budget_sim_time is None:
            object.__setattr__(self, "budget_evals", RUN_SETTINGS["budget_evals"].default)
        elif self.budget_evals is not None and self.budget_sim_time is not None:
            raise RunConfigError(
                f"give one budget: budget_evals ({self.budget_evals} evaluations) or budget_sim_time"
                f" ({self.budget_sim_time:g} simulated s), not both"
            )
        for name, definition in RUN_SETTINGS.items():
            value = getattr(self, name)
            if value is not None or name not in ("budget_evals", "budget_sim_time"):
                object.__setattr__(self, name, definition.check(value))
        BasisSpec(self.basis, self.num_params)  # validates N for the basis
        joints = tuple(self.joints)
        bad = [j for j in joints if j not in JOINT_NAMES]
        if bad or not joints:
            raise RunConfigError(f"joints {bad or '(none)'} invalid; choose among: {', '.join(JOINT_NAMES)}")
        object.__setattr__(self, "joints", joints)
        for name in (
            "early_stop",
            "residual",
            "command_lead",
            "keep_moving_leg",
            "all_servo_variants",
            "foot_charge",
            "range_charge",
            "elitist",
            "stop_at_success",
        ):
            if not isinstance(getattr(self, name), bool):
                raise RunConfigError(f"{name} must be true or false, got {getattr(self, name)!r}")
        if not (
            isinstance(self.lift_weight, (int, float))
            and not isinstance(self.lift_weight, bool)
            and math.isfinite(self.lift_weight)
            and 0 <= self.lift_weight <= 100
        ):
            raise RunConfigError(f"lift_weight must be within 0..100 rad^2, got {self.lift_weight!r}")
        if not (
            isinstance(self.fall_penalty, (int, float))
            and math.isfinite(self.fall_penalty)
            and 0 <= self.fall_penalty <= 100
        ):
            raise RunConfigError(f"fall_penalty must be within 0..100 rad^2, got {self.fall_penalty!r}")
        for name, off in (("robust_replays", ""), ("grow_worlds", " (0: off)")):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not (0 <= value <= MAX_ROBUST_REPLAYS):
                raise RunConfigError(f"{name} must be an integer within 0..{MAX_ROBUST_REPLAYS}{off}, got {value!r}")
        r = self.restart_after
        if isinstance(r, bool) or not isinstance(r, int) or not (0 <= r <= MAX_RESTART_AFTER):
            raise RunConfigError(
                f"restart_after must be an integer within 0..{MAX_RESTART_AFTER} generations (0: off), got {r!r}"
            )
        if self.feedback not in FEEDBACK_MODES:
            raise RunConfigError(f"feedback must be one of {', '.join(FEEDBACK_MODES)}; got {self.feedback!r}")
        if self.feedback != "off" and (self.robust_replays < 2 or self.all_servo_variants):
            raise RunConfigError(
                f"feedback {self.feedback!r} acts in the perturbed replays: it needs robust_replays >= 2"
                f" (got {self.robust_replays}) and is not supported with all_servo_variants"
            )
        if self.all_servo_variants:
            try:
                servo_variants_of(self.robot)
            except ValueError as e:
                raise RunConfigError(f"all_servo_variants: {e}") from None
        if not (
            isinstance(self.fall_check, (int, float)) and math.isfinite(self.fall_check) and 0 <= self.fall_check <= 10
        ):
            raise RunConfigError(f"fall_check must be within 0..10 s, got {self.fall_check!r}")
        cfg_cls = options_class(self.algorithm)
        valid = {f.name for f in fields(cfg_cls)}
        unknown = sorted(set(self.options) - valid)
        if unknown:
            raise RunConfigError(
                f"unknown {self.algorithm} option(s) {unknown}; valid options: {', '.join(sorted(valid))}"
            )
        try:
            cfg_cls(**self.options)
        except (TypeError, ValueError) as e:
            raise RunConfigError(f"{self.algorithm} options: {e}") from None

    @property
    def spec(self) -> BasisSpec:
        return BasisSpec(self.basis, self.num_params)

    def variant(self) -> str:
        """A short text naming the algorithm variant (e.g. ``xnes+as``)."""
        if self.algorithm == "xnes" and self.options.get(
            "adaptation_sampling", _default_option("xnes", "adaptation_sampling")
        ):
            return "xnes+as"
        return self.algorithm

    def method(self) -> str:
        """The named setting of :mod:`optim.methods` these fitness/trace settings match, else ``"custom"``."""
        from nao_workbench.optim.methods import method_of

        return method_of(self)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["joints"] = list(self.joints)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "RunConfig":
        """A stored config; fields it lacks are those of the time it was written: a record from before the
        methods (or before ``robust_replays``) ran the paper's settings there, and one with both budgets
        ran its evaluation budget."""
        d = dict(d)
        d["joints"] = tuple(d.get("joints", LEG_JOINTS))
        for k, v in _PAPER_METHOD_FIELDS.items():
            d.setdefault(k, v)
        if d.get("budget_evals") is not None and d.get("budget_sim_time") is not None:
            d["budget_sim_time"] = None
        return cls(**d)


def _default_option(algorithm: str, name: str) -> Any:
    cfg = options_class(algorithm)()
    return getattr(cfg, name, None)


@dataclass(frozen=True)
class GenerationReport:
    """One generation's progress (errors in rad^2, times in s)."""

    generation: int
    evaluations: int
    best: float
    mean: float
    median: float
    best_torso: float
    best_joint: float
    best_fallen: bool
    wall_time: float
    sim_time: float
    generation_best: float


@dataclass(frozen=True, eq=False)
class RunResult:
    """What a run found.

    Attributes:
        config: the run's settings.
        best_params: (N * L,) best parameter vector.
        best_motion: the motion commanded by the best parameters.
        best_replay: its replay (batch size 1).
        best_error, torso_error, joint_error: the best candidate's fitness terms, rad^2.
        fallen: whether the best candidate falls.
        initial_error, initial_fallen: the least-squares fit's fitness and fall flag.
        captured_error, captured_fallen: the captured motion replayed directly.
        evaluations: evaluations spent.
        wall_s: wall time, s; sim_time: simulated time, s.
        stopped: True when stopped (:meth:`OptimizationRun.stop`) before the budget; a run that ends at its first
            success (``RunConfig.stop_at_success``) is not.
        history: every generation's report.
        basis: the basis description (for export).
    """

    config: RunConfig
    best_params: np.ndarray
    best_motion: Motion
    best_replay: Replay
    best_error: float
    torso_error: float
    joint_error: float
    fallen: bool
    initial_error: float
    initial_fallen: bool
    captured_error: float
    captured_fallen: bool
    evaluations: int
    wall_s: float
    sim_time: float
    stopped: bool
    history: tuple[GenerationReport, ...]
    basis: dict[str, Any]
    params_table: np.ndarray
    assessment: dict[str, Any] | None = None
    """The success test of the best motion beside the baselines (:func:`optim.success.assess`, as a dict)."""
    ended_at_success: bool = False
    """The run ended at its first result that passed the whole success test (``RunConfig.stop_at_success``)."""
    grown_at: int | None = None
    """Evaluations after which every candidate was judged in ``config.grow_worlds`` worlds (None: never grew)."""
    restarted_at: tuple[int, ...] = ()
    """Evaluations at which the search started again from the run's start (``RunConfig.restart_after``)."""

    @property
    def success(self) -> bool | None:
        """The best motion passes the success test (None without an assessment); a run on all servo variants
        (``RunConfig.all_servo_variants``) passes it on each variant."""
        return assessment_success(self.assessment)


def _stands_somewhere(terms: Any, i: int) -> bool:
    """Whether candidate ``i`` of fitness ``terms`` stood in at least one of its worlds (one world: that one)."""
    share = getattr(terms, "fallen_share", None)
    return bool(share[i] < 1.0) if share is not None else not bool(terms.fallen[i])


def optimizer_options(config: RunConfig) -> dict[str, Any]:
    """The options :func:`optim.optimizers.make_optimizer` gets for ``config``: its ``options``, with pycma's
    ``CMA_elitist`` on for an elitist CMA-ES run (unless the options set it)."""
    return elitist_options(config.algorithm, config.options) if config.elitist else dict(config.options)


def assessment_success(assessment: dict[str, Any] | None) -> bool | None:
    """Whether an assessment (:meth:`optim.success.Assessment.as_dict`, as stored) is a success: the result's
    verdict, and for a run on all servo variants the verdict on each (``assessment["servo_variants"]``)."""
    if assessment is None:
        return None
    if "servo_variants_success" in assessment:
        return bool(assessment["servo_variants_success"])
    return bool(assessment["verdicts"]["result"]["success"])


def variant_assessment(
    motion: Motion,
    best: np.ndarray,
    config: RunConfig,
    own: dict[str, Any],
    *,
    engine: ReplayEngine | None,
    fit: np.ndarray,
    joints: tuple[str, ...],
    feedback: BalanceFeedback | None = None,
) -> dict[str, Any]:
    """The success test of the result ``best`` on every servo variant of ``config.robot`` (margin included; the
    baselines replayed on each variant for the kept ratio, their margin left out): ``{"servo_variants": {name:
    the result's verdict}, "servo_variants_success": passes on each}``. ``own``: the assessment on the run's
    own robot (as a dict), reused for it."""
    verdicts: dict[str, Any] = {}
    nthread = getattr(engine, "nthread", 0)
    for p in servo_variants_of(config.robot):
        if p.name == robot_profile(config.robot).name:
            verdicts[p.name] = own["verdicts"]["result"]
            continue
        eng = ReplayEngine(None if engine is None else engine.config, robot=p, nthread=nthread)
        try:
            a = assess(
                motion, {"result": best}, engine=eng, fit=fit, joints=joints, margin_for=("result",), feedback=feedback
            ).as_dict()
        finally:
            eng.close()
        verdicts[p.name] = a["verdicts"]["result"]
    return {"servo_variants": verdicts, "servo_variants_success": all(bool(v["success"]) for v in verdicts.values())}


def with_feedback_reference(motion: Motion, engine: ReplayEngine, extra_hold: float | None = None) -> Motion:
    """``motion`` with ``meta["feedback_reference"]``: its nominal replay's torso tilt and rate per frame
    (:class:`sim.feedback.FeedbackReference`, full precision) over motion + hold + ``extra_hold`` (default: the
    success test's), the reference an agent playing it with its balance feedback holds the robot to."""
    extra = int(round((SuccessCriteria().extra_hold if extra_hold is None else extra_hold) / AGENT_CYCLE))
    a = np.asarray(motion.angles, dtype=float)
    ref = engine.replay(np.concatenate([a, np.repeat(a[-1:], extra, axis=0)])).feedback_reference(0)
    return motion.with_angles(a, meta={**motion.meta, "feedback_reference": ref.to_dict()})


class OptimizationRun:
    """A run of one optimiser on one motion. Call :meth:`run` (blocking) from a worker thread;
    :meth:`stop` from any thread."""

    def __init__(
        self,
        motion: Motion,
        config: RunConfig,
        *,
        engine: ReplayEngine | None = None,
        problem: "StabilisationProblem | None" = None,
        perturbation: PerturbationConfig | None = None,
        perturbation_seed: int | None = None,
        resample: bool = False,
    ) -> None:
        """``problem`` replaces the default :class:`StabilisationProblem`; otherwise one is built from
        ``motion`` and ``config`` on ``engine`` (a :class:`sim.perturb.PerturbedReplayEngine` on the same
        threads when ``config.robust_replays`` > 1 and ``engine`` is a plain one). ``perturbation``: the
        sizes of a robust run's perturbed worlds (default: the real-robot sizes), ``perturbation_seed`` the
        seed of their draws (default: the run's seed), ``resample`` draws them anew every generation."""
        self.motion = motion
        self.config = config
        self._draw = (
            perturbation or PerturbationConfig(),
            config.seed if perturbation_seed is None else perturbation_seed,
        )
        if engine is not None and engine.robot.name != config.robot:
            raise RunConfigError(
                f"the replay engine simulates robot {engine.robot.name!r}, the run settings say robot {config.robot!r}"
            )
        if problem is None:
            engine = engine or ReplayEngine(robot=config.robot)
            sets = None
            draw_seed = self._draw[1]
            if config.robust_replays > 1 or config.all_servo_variants:
                engine = perturbed_engine(engine)  # the same robot, protocol, model and threads (kept for reuse)
                sets = robust_perturbations(
                    config.robust_replays, motion.num_frames, engine.model.nbody, draw_seed, perturbation
                )
            if config.all_servo_variants and sets is not None:
                if resample:
                    raise RunConfigError(
                        "all_servo_variants draws its perturbed worlds once per run; resample is not supported with it"
                    )
                sets, _ = servo_variant_perturbations(sets, engine.robot)
            searched, weights = config.joints, None
            if config.keep_moving_leg:
                swing = swing_legs(motion, engine.model)
                searched = tuple(j for j in config.joints if j not in swing.kept) or config.joints
                weights = swing.weights if config.residual else None
            problem = StabilisationProblem(
                motion,
                config.spec,
                joints=searched,
                error_joints=config.joints,
                engine=engine,
                early_stop=config.early_stop,
                fall_penalty=config.fall_penalty,
                residual=config.residual,
                fall_check=config.fall_check,
                command_lead=robot_profile(config.robot).command_lead if config.command_lead else 0.0,
                perturbations=sets,
                feedback=None if config.feedback == "off" else STARTING_FEEDBACK,
                tune_feedback=config.feedback == "tuned",
                correction_weights=weights,
                foot_charge=replace(DEFAULT_FOOT_CHARGE, lift_weight=float(config.lift_weight))
                if config.foot_charge
                else None,
                range_charge=DEFAULT_RANGE_CHARGE if config.range_charge else None,
            )
            if sets is not None and resample:
                problem.resample_perturbations(perturbation or PerturbationConfig(), draw_seed)
        self.problem = problem
        base_engine = getattr(getattr(self.problem, "base", self.problem), "engine", None)
        if base_engine is not None and base_engine.robot.name != config.robot:
            raise RunConfigError(
                f"the problem simulates robot {base_engine.robot.name!r}, the run settings say robot {config.robot!r}"
            )
        ep = self.problem.episode_time
        if config.budget_evals is not None:
            self.budget = int(config.budget_evals)
        else:
            assert config.budget_sim_time is not None  # RunConfig requires budget_evals or budget_sim_time
            self.budget = max(1, int(config.budget_sim_time // ep))
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._best: tuple[float, np.ndarray, int] | None = None  # (f, x, generation)
        self._history: list[GenerationReport] = []
        self.first_success: tuple[int, float] | None = None
        """(evaluations, wall s) at the first best that passed the whole success test (``stop_at_success``)."""
        self.first_nominal_success: tuple[int, float] | None = None
        """(evaluations, wall s) at the first best whose nominal replay passed the test (before its margin)."""
        self.check_s = 0.0
        """Wall s the run spent in those tests."""
        self.grown_at: tuple[int, float] | None = None
        """(evaluations, wall s) when the run's worlds grew to ``config.grow_worlds``, or None."""
        self.restarted_at: list[tuple[int, float]] = []
        """(evaluations, wall s) of each restart of the search from the run's start (``config.restart_after``)."""
        self._success_verdict: Verdict | None = None

    def stop(self) -> None:
        """Ask the run to stop after the generation in flight (thread-safe)."""
        self._stop.set()

    @property
    def stopping(self) -> bool:
        return self._stop.is_set()

    def best_so_far(self) -> tuple[np.ndarray, Motion] | None:
        """The best parameters and motion found so far (thread-safe), or None before the first generation."""
        with self._lock:
            if self._best is None:
                return None
            x = self._best[1].copy()
        return x, self.problem.motion_for(x, name=f"{self.motion.name} (best so far)")

    def _passes(self, x: np.ndarray, t0: float, evals: int) -> TestOutcome:
        """The whole success test of the candidate ``x``: the nominal replay first, then (only if that passes) the
        margin's perturbed worlds; records :attr:`first_nominal_success` and :attr:`first_success` as (evaluations,
        wall s since ``t0``), and adds the test's own time to :attr:`check_s`."""
        c0 = time.perf_counter()
        try:
            return self._passes_test(x, t0, evals)
        finally:
            self.check_s += time.perf_counter() - c0

    def _passes_test(self, x: np.ndarray, t0: float, evals: int) -> TestOutcome:
        motion = self.problem.motion_for(x)
        feedback = self.problem.feedback_of(x) if hasattr(self.problem, "feedback_of") else None
        verdict = self._assess(motion.angles, feedback, criteria=_NOMINAL).verdicts["result"]
        if not verdict.success:
            return "fails"
        if self.first_nominal_success is None:
            self.first_nominal_success = (evals, time.perf_counter() - t0)
        verdict = self._assess(motion.angles, feedback, margin_for=("result",)).verdicts["result"]
        if not verdict.success:
            return "fails the margin"
        self.first_success = (evals, time.perf_counter() - t0)
        self._success_verdict = verdict
        return "passes"

    def _can_grow(self) -> bool:
        """Whether the run's worlds can still grow (``config.grow_worlds``): not yet grown, on a problem whose
        perturbed worlds are fewer."""
        base = getattr(self.problem, "base", self.problem)
        sets = getattr(base, "perturbations", None)
        cfg = self.config
        return (
            bool(cfg.grow_worlds)
            and not cfg.all_servo_variants
            and self.grown_at is None
            and sets is not None
            and sets.size < cfg.grow_worlds
        )

    def _grow_worlds(self, best: np.ndarray, evals: int, t0: float) -> Evaluation:
        """Add ``config.grow_worlds`` - K worlds to the problem's K, drawn from the run's sizes with another stream
        of its draw seed (never the success test's margin worlds, which come from their own seed); records
        :attr:`grown_at` and returns the evaluation of ``best`` in all of them."""
        base = getattr(self.problem, "base", self.problem)
        sets = base.perturbations
        assert sets is not None  # _can_grow
        sizes, seed = self._draw
        rng = np.random.default_rng([int(seed), 0x5EED, 2])
        drawn = sample_perturbations(
            sizes, self.config.grow_worlds - sets.size, self.motion.num_frames, base.engine.model.nbody, rng
        )
        base.perturbations = Perturbations.concat([sets, drawn])
        self.grown_at = (evals, time.perf_counter() - t0)
        return self.problem.evaluate(best[None])

    def _assess(self, angles: np.ndarray, feedback: BalanceFeedback | None, **options: Any) -> Assessment:
        """The success test of the result ``angles`` beside the baselines, on the run's engine and joints
        (:func:`optim.success.assess`; ``options``: its criteria and margin arguments)."""
        prob = self.problem
        base = getattr(prob, "base", prob)
        return assess(
            self.motion,
            {"result": angles},
            engine=getattr(base, "engine", None),
            fit=prob.model.traces(),
            joints=getattr(base, "error_joints", self.config.joints),
            feedback=feedback,
            **options,
        )

    def history(self) -> list[GenerationReport]:
        with self._lock:
            return list(self._history)

    def run(
        self,
        on_generation: Callable[[GenerationReport], None] | None = None,
        on_start: Callable[[GenerationReport], None] | None = None,
    ) -> RunResult:
        """Optimise until the budget is spent or :meth:`stop` is called; return the result. ``on_start`` hears
        the start of the search (generation 0, 0 evaluations: the fitness of the traces it starts from) before
        the first generation is replayed: a live curve's first point (it is not in :meth:`history`)."""
        cfg, prob = self.config, self.problem
        t0 = time.perf_counter()
        x0 = prob.x0()
        # references: the captured motion itself, and the least-squares fit
        base = getattr(prob, "base", prob)  # a robust problem wraps the plain one
        start = base.initial_traces() if hasattr(base, "initial_traces") else prob.model.traces()
        ref = prob.evaluate_targets(np.stack([self.motion.angles, prob.model.traces(), start]))
        captured_error, captured_fallen = float(ref.terms.total[0]), bool(ref.terms.fallen[0])
        initial_error, initial_fallen = float(ref.terms.total[1]), bool(ref.terms.fallen[1])
        options = optimizer_options(cfg)

        def optimizer(start: np.ndarray, sigma: float, seed: int) -> Any:
            """The run's optimiser from ``start`` at ``sigma`` (the first, after a growth or a restart)."""
            return make_optimizer(cfg.algorithm, start, sigma, popsize=cfg.popsize, seed=seed, **options)

        opt = optimizer(x0, cfg.sigma0, cfg.seed)
        best_f, best_x = float(ref.terms.total[2]), x0.copy()
        best_terms = (float(ref.terms.torso[2]), float(ref.terms.joint[2]), bool(ref.terms.fallen[2]))
        best_replay = ref.replay.candidate(2)
        best_stands_somewhere = _stands_somewhere(ref.terms, 2)
        evals, gen, falling_for = 0, 0, 0  # falling_for: generations in a row the best so far fell in every world
        with self._lock:
            self._best = (best_f, best_x.copy(), 0)
        if on_start is not None:
            on_start(
                GenerationReport(
                    generation=0,
                    evaluations=0,
                    best=best_f,
                    mean=best_f,
                    median=best_f,
                    best_torso=best_terms[0],
                    best_joint=best_terms[1],
                    best_fallen=best_terms[2],
                    wall_time=time.perf_counter() - t0,
                    sim_time=0.0,
                    generation_best=best_f,
                )
            )
        # the success test runs on every improving best that stands while the run may stop at a success or grow its
        # worlds (a full-budget run: until its first success, or until the worlds grew)
        check = (cfg.stop_at_success or self._can_grow()) and not cfg.all_servo_variants
        self.first_success, self.first_nominal_success, self.check_s, self.grown_at = None, None, 0.0, None
        self.restarted_at = []
        self._success_verdict = None
        ended_at_success = False
        sim_time = 0.0
        pending = check and not best_terms[2]  # the start itself (the led capture for a residual run) may pass
        while not self._stop.is_set():
            if pending:
                pending = False
                outcome = self._passes(best_x, t0, evals)
                if outcome == "passes":
                    if cfg.stop_at_success:
                        ended_at_success = True
                        break
                    check = False  # a full-budget run: its first success is recorded, its final best judged at the end
                elif outcome == "fails the margin" and self._can_grow():
                    # the best stands in the worlds it was searched in and not in the margin's: more worlds, the best
                    # judged again in all of them, a fresh optimiser from it at the step size reached
                    again = self._grow_worlds(best_x, evals, t0)
                    best_f = float(again.terms.total[0])
                    best_terms = (float(again.terms.torso[0]), float(again.terms.joint[0]), bool(again.terms.fallen[0]))
                    best_replay = again.replay.candidate(0)
                    best_stands_somewhere = _stands_somewhere(again.terms, 0)
                    with self._lock:
                        self._best = (best_f, best_x.copy(), gen)
                    opt = optimizer(best_x, continued_step(opt.step_size, cfg.sigma0), cfg.seed + 1)
                    check = cfg.stop_at_success
            if evals >= self.budget or self._budget_spent(sim_time):
                break  # (a grown run's evaluations cost more simulated time than the budget's count assumed)
            X = opt.ask()
            ev = prob.evaluate(X)
            f = ev.terms.total
            opt.tell(X, f)
            evals += len(X)
            sim_time += len(X) * prob.episode_time
            gen += 1
            i = int(np.argmin(f))
            improved = bool(f[i] < best_f)
            if improved:
                best_f, best_x = float(f[i]), np.array(X[i])
                best_terms = (float(ev.terms.torso[i]), float(ev.terms.joint[i]), bool(ev.terms.fallen[i]))
                best_replay = ev.replay.candidate(i)
                best_stands_somewhere = _stands_somewhere(ev.terms, i)
            report = GenerationReport(
                generation=gen,
                evaluations=evals,
                best=best_f,
                mean=float(np.mean(f)),
                median=float(np.median(f)),
                best_torso=best_terms[0],
                best_joint=best_terms[1],
                best_fallen=best_terms[2],
                wall_time=time.perf_counter() - t0,
                sim_time=sim_time,
                generation_best=float(f[i]),
            )
            with self._lock:
                self._best = (best_f, best_x.copy(), gen)
                self._history.append(report)
            if on_generation is not None:
                on_generation(report)
            pending = check and improved and not best_terms[2]
            falling_for = 0 if best_stands_somewhere else falling_for + 1
            if cfg.restart_after and falling_for >= cfg.restart_after and evals < self.budget:
                # the best so far has fallen in every world for restart_after generations: the search starts again
                # from the start with another seed (the best so far is kept)
                self.restarted_at.append((evals, time.perf_counter() - t0))
                falling_for = 0
                opt = optimizer(x0, cfg.sigma0, restart_seed(cfg.seed, len(self.restarted_at)))
        best_motion = prob.motion_for(
            best_x,
            name=self.motion.name,
            meta={
                "run": {
                    "basis": cfg.basis,
                    "num_params": cfg.num_params,
                    "algorithm": cfg.variant(),
                    "seed": cfg.seed,
                    "method": cfg.method(),
                    "residual": cfg.residual,
                    "robot": cfg.robot,
                }
            },
        )
        base_engine = getattr(base, "engine", None)
        joints = getattr(base, "error_joints", cfg.joints)
        feedback = prob.feedback_of(best_x) if hasattr(prob, "feedback_of") else None
        # the result's whole test, margin included, already replayed by _passes when the run ended there
        passed = self._success_verdict if ended_at_success else None
        judged = self._assess(
            best_motion.angles,
            feedback,
            margin_for=BASELINES if passed is not None else None,
            margin_when_passing=BASELINES,  # a baseline that fails in the nominal world needs no margin
        )
        if passed is not None:
            judged = replace(judged, verdicts={**judged.verdicts, "result": passed})
        assessment = judged.as_dict()
        if feedback is not None and base_engine is not None:  # for agents: what the law holds the robot to
            best_motion = with_feedback_reference(best_motion, base_engine)
        if cfg.all_servo_variants:
            assessment.update(
                variant_assessment(
                    self.motion,
                    best_motion.angles,
                    cfg,
                    assessment,
                    engine=base_engine,
                    fit=prob.model.traces(),
                    joints=joints,
                    feedback=feedback,
                )
            )
        return RunResult(
            config=cfg,
            best_params=best_x,
            best_motion=best_motion,
            best_replay=best_replay,
            best_error=best_f,
            torso_error=best_terms[0],
            joint_error=best_terms[1],
            fallen=best_terms[2],
            initial_error=initial_error,
            initial_fallen=initial_fallen,
            captured_error=captured_error,
            captured_fallen=captured_fallen,
            evaluations=evals,
            wall_s=time.perf_counter() - t0,
            sim_time=sim_time,
            stopped=evals < self.budget and not ended_at_success and not self._budget_spent(sim_time),
            history=tuple(self.history()),
            basis=prob.model.description().as_dict(),
            params_table=prob.model.params_table(best_x[: prob.model.dim]),
            assessment=assessment,
            ended_at_success=ended_at_success,
            grown_at=None if self.grown_at is None else self.grown_at[0],
            restarted_at=tuple(e for e, _ in self.restarted_at),
        )

    def _budget_spent(self, sim_time: float) -> bool:
        """Whether a simulated-time budget is spent (a grown run can spend it before its evaluation count)."""
        return self.config.budget_sim_time is not None and sim_time >= self.config.budget_sim_time
