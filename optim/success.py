"""The automatic success test: the robot stays up *and* still performs the captured motion.

The paper judged its results by eye ("stable and close enough to the original motion"; "a kick
motion should not be stabilized by removing the actual kick"). This module judges a result the way
a person would, against the trivial baselines replayed on the same motion:

* ``stand_still``: the legs (and head) at the stand pose 0 for the whole motion, the arms as captured;
* ``hold_frame0``: every joint at the captured frame 0 for the whole motion;
* ``fit``: the unoptimised least-squares basis fit (the optimiser's start).

A replay **succeeds** when all of :class:`SuccessCriteria` hold:

1. it does not fall during settle, motion, the paper's hold *and* ``extra_hold`` (2 s) more of
   holding the last frame (replayed, never scored: a motion that falls just after the scored hold
   would fall on a real robot too);
2. ``kept_ratio`` = its joint error / the stand-still joint error (same motion, same joints, over
   motion + hold) is at most ``max_kept_ratio``;
3. the moving leg (:func:`sim.metrics.reference_features`) still moves: each of its hip pitch, hip
   roll and knee that moves more than 20 deg in the capture keeps at least ``min_range_ratio`` of
   its captured range, and (when the captured lift is 8 cm or more) its ankle lifts at least
   ``min_swing_ratio`` of the captured lift above the stance ankle;
4. a motion without a moving leg whose captured torso leans 15 deg or more (a lean) keeps at least
   ``min_lean_ratio`` of the peak lean; a captured flight phase (:mod:`sim.contacts`: both feet off the
   floor, the body in free fall) is reproduced (at least half of it with neither sole loaded; a Nao
   cannot jump, so a jump is said, "flight 1.88-2.26 s not reproduced", never passed), and the capture
   does not walk (two steps or more and 0.5 m of travel: a replay from a standing start stays in place);
5. **a margin**: replayed in ``margin_replays`` (50) perturbed worlds, the same fixed, seeded set for
   every result and baseline (the real-robot sizes of :class:`sim.perturb.PerturbationConfig`:
   friction, link masses, calibration offsets, motor delay, a push, encoder noise; drawn from
   ``margin_seed``, never the seeds a run optimises in), at least ``min_margin_share`` (96 %, 48 of
   50) of the replays pass 1-4 too: evidence that the motion stands 9 times in 10. One exact replay
   that stands is not a motion a robot can rely on: the kick that passed 1-4 stood in 5 % of
   perturbed replays (``docs/results/robust.md``).

How the thresholds were chosen (measured on six whole-motion segments: the Bandai kick, the CMU
arabesque, the CMU kick, a CMU knee raise and retiré, a Bandai side kick with trunk tilt; sole-parallel
mapping; ``docs/success-thresholds.md`` has the table):

* on a Nao whose torso is welded to the world (:mod:`sim.welded`: it cannot fall, so it shows what
  the controller alone loses) the captured motions keep 0.82-0.99 of every moving-leg range, lift
  the swing ankle 0.70-0.98 of the captured lift, and have kept ratios 0.03-0.11;
* the same motions with the moving leg's angles halved ("kick at half height") keep 0.15-0.54 of
  the ranges and -0.13-0.27 of the lift, while their kept ratios (0.17-0.32) are *below* the
  issue's bound 0.35: the kept ratio alone cannot tell a half kick from a kick;
* stand-still keeps under 0.02 of the ranges; hold-frame-0 under 0.25.

So ``min_range_ratio = 0.65`` (between 0.54 and 0.82), ``min_swing_ratio = 0.5`` (between 0.27
and 0.70) and ``max_kept_ratio = 0.35`` (the acceptance bound; it rejects hold-frame-0, 0.42-1.07).
"""

from __future__ import annotations

import math
import threading
import weakref
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from nao_workbench.sim.feedback import BalanceFeedback
from nao_workbench.sim.joints import HEAD_JOINTS, LEG_JOINTS, joint_indices
from nao_workbench.sim.metrics import (
    MotionMetrics,
    ReferenceFeatures,
    motion_metrics,
    reference_features,
    scored_window,
)
from nao_workbench.sim.model import AGENT_CYCLE
from nao_workbench.sim.motion import Motion
from nao_workbench.sim.perturb import PerturbationConfig, Perturbations, PerturbedReplayEngine, sample_perturbations
from nao_workbench.sim.rollout import FeedbackRows, ReplayEngine

__all__ = [
    "BASELINES",
    "SuccessCriteria",
    "Verdict",
    "Assessment",
    "baseline_targets",
    "assess",
    "judge",
    "verdict_rows",
    "margin_perturbations",
    "perturbed_engine",
]

BASELINES = ("stand_still", "hold_frame0", "fit")
"""The trivial baselines every result is compared with (see the module docstring)."""

SWING_CRITERION_MIN = 0.08
"""The swing-lift criterion applies when the captured ankle lifts at least this above the other along
the torso's up axis, m: a leg stretched *back* (the arabesque: 5 cm) rotates about the hip, so its lift
in the torso frame is small and noisy while its hip range (criterion 3) says whether it moved."""

LEAN_MOTION = math.radians(15.0)
"""A captured peak torso lean from which a motion without a moving leg counts as a lean, rad."""


@dataclass(frozen=True)
class SuccessCriteria:
    """Thresholds of the success test (see the module docstring for the evidence)."""

    extra_hold: float = 2.0
    """Holding time after the paper's hold that is replayed, not scored, and must not fall, s."""
    max_kept_ratio: float = 0.35
    """Largest joint error / stand-still joint error."""
    min_range_ratio: float = 0.65
    """Smallest kept share of the captured range of the moving leg's hip pitch, hip roll, knee."""
    min_swing_ratio: float = 0.5
    """Smallest kept share of the captured swing-ankle lift."""
    min_lean_ratio: float = 0.5
    """Smallest kept share of the captured peak lean (lean motions only)."""
    margin_replays: int = 50
    """Perturbed replays of the margin test (0: no margin test, the one-replay verdict)."""
    min_margin_share: float = 0.96
    """Smallest share of the perturbed replays that must pass criteria 1-4 (48 of 50): the line a person
    draws is "stands 9 times in 10", and 50 replays only estimate that share (+-4 %): a motion that
    truly passes 90 % shows 48 of 50 in 11 % of draws, one that passes 97 % in 81 %, so a success
    here passes 90 % of other worlds too (``bench/robust.py`` checks each in 100 more)."""
    margin_seed: int = 20261219
    """Seed of the margin test's perturbations (fixed: every result meets the same worlds)."""

    def __post_init__(self) -> None:
        if not (0 <= self.extra_hold <= 10 and math.isfinite(self.extra_hold)):
            raise ValueError(f"extra_hold must be within 0..10 s, got {self.extra_hold}")
        if (
            isinstance(self.margin_replays, bool)
            or not isinstance(self.margin_replays, int)
            or not 0 <= self.margin_replays <= 1000
        ):
            raise ValueError(f"margin_replays must be an integer within 0..1000, got {self.margin_replays!r}")
        if not 0 <= self.min_margin_share <= 1:
            raise ValueError(f"min_margin_share must be within 0..1, got {self.min_margin_share}")
        for name in ("max_kept_ratio", "min_range_ratio", "min_swing_ratio", "min_lean_ratio"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v}")

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class Verdict:
    """One replay judged: its metrics over motion + hold, the extended fall check, the kept ratio."""

    metrics: MotionMetrics
    fallen_extended: bool
    fall_time_extended: float | None
    kept_ratio: float
    success: bool
    reasons: tuple[str, ...]
    margin_share: float | None = None
    """Share of the margin test's perturbed replays that pass criteria 1-4 (None: not run)."""
    standing_share: float | None = None
    """Share of them that stand through motion, hold and the extra hold (None: not run)."""
    margin_replays: int = 0

    def as_dict(self) -> dict[str, Any]:
        return {
            "success": self.success,
            "fallen": self.metrics.fallen,
            "fallen_extended": self.fallen_extended,
            "fall_time_extended": self.fall_time_extended,
            "kept_ratio": self.kept_ratio,
            "margin_share": self.margin_share,
            "standing_share": self.standing_share,
            "margin_replays": self.margin_replays,
            "reasons": list(self.reasons),
            **{k: v for k, v in self.metrics.as_dict().items() if k != "fallen"},
        }


@dataclass(frozen=True)
class Assessment:
    """Verdicts of named replays of one motion, the baselines among them, and the motion's features."""

    reference: ReferenceFeatures
    verdicts: dict[str, Verdict]
    criteria: SuccessCriteria = field(default_factory=SuccessCriteria)

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON data (non-finite numbers become None)."""
        return _clean(
            {
                "reference": self.reference.as_dict(),
                "criteria": self.criteria.as_dict(),
                "verdicts": {k: v.as_dict() for k, v in self.verdicts.items()},
            }
        )


def _clean(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, (np.floating, float)):
        return float(v) if math.isfinite(v) else None
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    return v


def baseline_targets(motion: Motion, fit: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """(T, 22) targets of the baselines: stand-still, hold-frame-0 and (given) the least-squares fit."""
    a = np.asarray(motion.angles, dtype=float)
    stand = a.copy()
    stand[:, joint_indices(LEG_JOINTS + HEAD_JOINTS)] = 0.0
    out = {"stand_still": stand, "hold_frame0": np.repeat(a[:1], a.shape[0], axis=0)}
    if fit is not None:
        out["fit"] = np.asarray(fit, dtype=float)
    return out


def judge(
    metrics: MotionMetrics, fallen_extended: bool, kept_ratio: float, ref: ReferenceFeatures, criteria: SuccessCriteria
) -> tuple[str, ...]:
    """Why a replay fails the success test (empty when it succeeds)."""
    reasons = []
    if metrics.fallen:
        reasons.append("falls during the motion or hold")
    elif fallen_extended:
        reasons.append(f"falls within {criteria.extra_hold:g} s after the hold")
    if not kept_ratio <= criteria.max_kept_ratio:
        reasons.append(f"kept ratio {kept_ratio:.2f} > {criteria.max_kept_ratio:g}")
    f = metrics.features
    if ref.moving_leg is not None:
        prefix = "L" if ref.moving_leg == "left" else "R"
        for j in ("HipPitch", "HipRoll", "KneePitch"):
            r = f.range_ratio.get(prefix + j)
            if r is not None and r < criteria.min_range_ratio:
                reasons.append(
                    f"{prefix + j} keeps {100 * r:.0f}% of its captured range (< {100 * criteria.min_range_ratio:.0f}%)"
                )
        if ref.swing_peak >= SWING_CRITERION_MIN and f.swing_ratio < criteria.min_swing_ratio:
            reasons.append(
                f"swing foot lifts {100 * f.swing_ratio:.0f}% of the captured lift (< {100 * criteria.min_swing_ratio:.0f}%)"
            )
    elif ref.lean_peak >= LEAN_MOTION and f.lean_ratio < criteria.min_lean_ratio:
        reasons.append(
            f"torso leans {100 * f.lean_ratio:.0f}% of the captured lean (< {100 * criteria.min_lean_ratio:.0f}%)"
        )
    for (a, b), up in zip(ref.flight, f.airborne or (0.0,) * len(ref.flight), strict=False):
        if up < 0.5:  # what the robot cannot do is said, never hidden: such a result is no plain success
            reasons.append(
                f"flight {a:.2f}-{b:.2f} s (motion time) not reproduced: the feet stayed on the floor"
                f" ({100 * up:.0f}% of it unloaded)"
            )
    if ref.walks:
        c = ref.contacts or {}
        reasons.append(
            f"the capture travels {c.get('travel', 0.0):.2f} m in {c.get('steps', 0)} steps: not reproduced"
            " from a standing start"
        )
    return tuple(reasons)


def assess(
    motion: Motion,
    candidates: dict[str, np.ndarray],
    *,
    engine: ReplayEngine | None = None,
    fit: np.ndarray | None = None,
    joints: tuple[str, ...] = LEG_JOINTS,
    criteria: SuccessCriteria | None = None,
    margin_for: tuple[str, ...] | None = None,
    feedback: BalanceFeedback | None = None,
) -> Assessment:
    """Replay the named (T, 22) target traces and the baselines in one batch and judge each.

    Every replay runs for settle + motion + hold + ``criteria.extra_hold`` (the last frame held);
    the metrics cover motion + hold, the fall check all of it. The kept ratio divides by the
    stand-still replay's joint error (at least 1e-6 rad^2). The margin test (criterion 5) replays
    every named trace (``margin_for``: only these; a trace left out is judged without it, its
    ``margin_share`` None) in the ``criteria.margin_replays`` perturbed worlds. ``feedback``: the balance
    loop (:mod:`sim.feedback`) every trace plays with in the perturbed worlds, around its own nominal replay
    (inert there: the nominal replay is the open-loop one), the baselines too (a law that keeps the
    stand-still or the capture up is no result of the search).
    """
    crit = criteria or SuccessCriteria()
    eng = engine or ReplayEngine()
    named = {**candidates, **{k: v for k, v in baseline_targets(motion, fit).items() if k not in candidates}}
    T = motion.num_frames
    extra = int(round(crit.extra_hold / AGENT_CYCLE))
    names = list(named)
    targets = np.stack(
        [
            np.concatenate([np.asarray(named[n], float), np.repeat(np.asarray(named[n], float)[-1:], extra, axis=0)])
            for n in names
        ]
    )
    full = eng.replay(targets)
    scored = scored_window(full, T + eng.config.hold_cycles)
    ref = reference_features(motion, eng.model)
    metrics = motion_metrics(scored, motion, joints=joints, reference=ref, model=eng.model)
    stand_joint = max(metrics[names.index("stand_still")].joint_error, 1e-6)
    tested = [i for i, n in enumerate(names) if margin_for is None or n in margin_for]
    margin = None
    if crit.margin_replays and tested:
        references = None
        if feedback is not None:
            assert full.torso_tilt is not None and full.torso_rate is not None
            references = (full.torso_tilt[tested], full.torso_rate[tested])
        shares = _margin(motion, targets[tested], eng, crit, ref, joints, stand_joint, feedback, references)
        margin = {i: (float(shares[0][k]), float(shares[1][k])) for k, i in enumerate(tested)}
    verdicts = {}
    for i, n in enumerate(names):
        m = metrics[i]
        fe = bool(full.fallen[i])
        kept = m.joint_error / stand_joint
        reasons = judge(m, fe, kept, ref, crit)
        share = standing = None
        if margin is not None and i in margin:
            share, standing = margin[i]
            if share < crit.min_margin_share:
                reasons += (
                    f"passes in {100 * share:.0f}% of {crit.margin_replays} perturbed replays"
                    f" (< {100 * crit.min_margin_share:.0f}%; stands in {100 * standing:.0f}%)",
                )
        ft = float(full.fall_time[i]) if fe and np.isfinite(full.fall_time[i]) else None
        verdicts[n] = Verdict(
            metrics=m,
            fallen_extended=fe,
            fall_time_extended=ft,
            kept_ratio=float(kept),
            success=not reasons,
            reasons=reasons,
            margin_share=share,
            standing_share=standing,
            margin_replays=crit.margin_replays if share is not None else 0,
        )
    return Assessment(reference=ref, verdicts=verdicts, criteria=crit)


def margin_perturbations(criteria: SuccessCriteria, num_frames: int, nbody: int) -> Perturbations:
    """The margin test's perturbation sets: ``margin_replays`` worlds drawn from ``margin_seed`` (same for every result)."""
    rng = np.random.default_rng(criteria.margin_seed)
    return sample_perturbations(PerturbationConfig(), criteria.margin_replays, num_frames, nbody, rng)


_PERTURBED_ENGINES: weakref.WeakKeyDictionary[ReplayEngine, PerturbedReplayEngine] = weakref.WeakKeyDictionary()
_PERTURBED_LOCK = threading.Lock()


def perturbed_engine(engine: ReplayEngine) -> PerturbedReplayEngine:
    """``engine`` itself if it replays perturbed worlds, else one on the same robot, protocol, model and threads,
    made once per engine (and dropped with it)."""
    if isinstance(engine, PerturbedReplayEngine):
        return engine
    with _PERTURBED_LOCK:
        found = _PERTURBED_ENGINES.get(engine)
        if found is None:
            found = PerturbedReplayEngine(engine.config, nthread=engine.nthread, model=engine.model, robot=engine.robot)
            _PERTURBED_ENGINES[engine] = found
        return found


def _margin(
    motion: Motion,
    targets: np.ndarray,
    engine: ReplayEngine,
    crit: SuccessCriteria,
    ref: ReferenceFeatures,
    joints: tuple[str, ...],
    stand_joint: float,
    feedback: BalanceFeedback | None = None,
    references: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(share passing criteria 1-4, share standing) of each of the (N, T', 22) extended targets over the
    margin test's perturbed worlds, all N x M replays in one batched call (fallen ones stopped early);
    with ``feedback`` closed around ``references`` ((N, F, 2) tilt, (N, F, 3) rate: the nominal replays')."""
    N, M = targets.shape[0], crit.margin_replays
    eng = perturbed_engine(engine)
    sets = margin_perturbations(crit, motion.num_frames, eng.model.nbody)
    closed = FeedbackRows.of(feedback, N * M)
    if closed is not None and references is not None:
        closed = closed.with_reference(np.repeat(references[0], M, axis=0), np.repeat(references[1], M, axis=0))
    full = eng.replay_perturbed(
        np.repeat(targets, M, axis=0), sets.take(np.tile(np.arange(M), N)), stop_fallen=True, feedback=closed
    )
    fallen = full.fallen.reshape(N, M)
    standing = ~fallen
    passing = np.zeros((N, M), dtype=bool)
    rows = np.flatnonzero(standing.ravel())
    if rows.size:
        scored = scored_window(full.rows(rows), motion.num_frames + eng.config.hold_cycles)
        for r, m in zip(
            rows, motion_metrics(scored, motion, joints=joints, reference=ref, model=eng.model), strict=True
        ):
            passing.flat[r] = not judge(m, False, m.joint_error / stand_joint, ref, crit)
    return passing.mean(axis=1), standing.mean(axis=1)


def verdict_rows(assessment: dict[str, Any] | None) -> list[dict[str, Any]]:
    """Display rows of a stored assessment (``Assessment.as_dict``, e.g. ``RunRecord.assessment``), the
    result first, then the baselines: name, success, falls (motion + hold), falls within the extra
    hold, kept ratio, joint and torso error (rad^2), MPJPE (mm), smallest moving-leg range ratio,
    swing-lift ratio, foot skating (mm/s), deepest floor penetration (mm), and the reasons of a failure.
    For the command line, the report and the web app alike; [] without an assessment."""
    if not assessment:
        return []
    rows = []
    for name, x in assessment["verdicts"].items():
        f = x["features"]
        rows.append(
            {
                "name": name,
                "success": x["success"],
                "fallen": x["fallen"],
                "fallen_extended": x["fallen_extended"],
                "kept_ratio": x["kept_ratio"],
                "joint_error": x["joint_error"],
                "torso_error": x["torso_error"],
                "mpjpe_mm": x["mpjpe_mm"],
                "min_range_ratio": f["min_range_ratio"],
                "swing_ratio": f["swing_ratio"],
                "skate_mm_s": x["skate_mm_s"],
                "penetration_max_mm": x["penetration_max_mm"],
                "reasons": x["reasons"],
                "margin_share": x.get("margin_share"),
                "standing_share": x.get("standing_share"),
                "margin_replays": x.get("margin_replays", 0),
            }
        )
    return rows
