"""Robustness of a result: the share of M randomly perturbed replays (:mod:`sim.perturb`) in which
the motion stays up, all M replayed in one batched call.

Assessments of stored runs are kept in a side table of the store's SQLite file
(``robustness``; the runs schema itself is unchanged), which the report reads.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field

import numpy as np

from nao_workbench.optim.store import RunStore
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.fitness import fitness
from nao_workbench.sim.motion import Motion
from nao_workbench.sim.perturb import PerturbationConfig, PerturbedReplayEngine, sample_perturbations

__all__ = ["RobustnessResult", "assess_motion", "assess_run", "stored_assessments"]

_SCHEMA = """
CREATE TABLE IF NOT EXISTS robustness (
    run_id TEXT NOT NULL,
    trials INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    perturbation TEXT NOT NULL,
    share_up REAL NOT NULL,
    mean_error REAL NOT NULL,
    created REAL NOT NULL,
    PRIMARY KEY (run_id, trials, seed, perturbation)
);
"""


@dataclass(frozen=True, eq=False)
class RobustnessResult:
    """M perturbed replays of one motion.

    Attributes:
        trials: M.
        seed: seed of the perturbation draws.
        share_up: share of the replays that did not fall, 0..1.
        fallen: (M,) fall flags.
        errors: (M,) total fitness per replay, rad^2.
        perturbation: the ranges used.
    """

    trials: int
    seed: int
    share_up: float
    fallen: np.ndarray
    errors: np.ndarray
    perturbation: PerturbationConfig = field(default_factory=PerturbationConfig)

    @property
    def mean_error(self) -> float:
        return float(np.mean(self.errors))


def assess_motion(
    commanded: Motion,
    reference: Motion,
    *,
    trials: int = 100,
    seed: int = 0,
    perturbation: PerturbationConfig | None = None,
    joints: tuple[str, ...] | None = None,
    engine: PerturbedReplayEngine | None = None,
) -> RobustnessResult:
    """Replay ``commanded`` (with its gyro feedback, if any) under ``trials`` perturbations; errors are measured
    against ``reference``."""
    if isinstance(trials, bool) or not isinstance(trials, int) or not 1 <= trials <= 10_000:
        raise WorkbenchError(f"trials must be an integer within 1..10000, got {trials!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise WorkbenchError(f"seed must be a non-negative integer, got {seed!r}")
    cfg = perturbation or PerturbationConfig()
    eng = engine or PerturbedReplayEngine()
    sets = sample_perturbations(cfg, trials, commanded.num_frames, eng.model.nbody, np.random.default_rng(seed))
    feedback, nominal = commanded.feedback, None
    if feedback is not None:  # the law holds each perturbed replay to the motion's own nominal one
        nominal = eng.replay(commanded.angles).feedback_reference(0)
    r = eng.replay_perturbed(
        np.repeat(commanded.angles[None], trials, axis=0), sets, feedback=feedback, reference=nominal
    )
    if joints is None:
        t = fitness(r, reference.angles, reference.torso)
    else:
        t = fitness(r, reference.angles, reference.torso, joints=tuple(joints))
    return RobustnessResult(trials, seed, float(np.mean(~r.fallen)), r.fallen.copy(), t.total, cfg)


def assess_run(
    store: RunStore,
    run_id: str,
    *,
    trials: int = 100,
    seed: int = 0,
    perturbation: PerturbationConfig | None = None,
    engine: PerturbedReplayEngine | None = None,
    record: bool = True,
) -> RobustnessResult:
    """Assess a stored run's best motion (errors against its source motion, over its optimised joints); record it."""
    rec = store.get_run(run_id)
    best, source = store.load_motion(run_id, "best"), store.load_motion(run_id, "source")
    res = assess_motion(
        best,
        source,
        trials=trials,
        seed=seed,
        perturbation=perturbation,
        joints=rec.config.joints,
        engine=engine or PerturbedReplayEngine(robot=rec.config.robot),
    )
    if record:
        c = store.table_connection(_SCHEMA)
        try:
            c.execute(
                "INSERT OR REPLACE INTO robustness VALUES (?,?,?,?,?,?,?)",
                (
                    run_id,
                    trials,
                    seed,
                    json.dumps(res.perturbation.to_dict(), sort_keys=True),
                    res.share_up,
                    res.mean_error,
                    time.time(),
                ),
            )
        finally:
            c.close()
    return res


def stored_assessments(store: RunStore) -> dict[str, list[dict]]:
    """Recorded assessments by run id: ``{run_id: [{trials, seed, share_up, mean_error, perturbation}, ...]}``."""
    c = store.table_connection(_SCHEMA)
    try:
        rows = c.execute(
            "SELECT run_id, trials, seed, perturbation, share_up, mean_error FROM robustness ORDER BY created"
        ).fetchall()
    finally:
        c.close()
    out: dict[str, list[dict]] = {}
    for run_id, trials, seed, pert, share, err in rows:
        out.setdefault(run_id, []).append(
            {"trials": trials, "seed": seed, "perturbation": json.loads(pert), "share_up": share, "mean_error": err}
        )
    return out
