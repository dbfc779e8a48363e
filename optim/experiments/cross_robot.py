"""Cross-robot check: a result stabilised on one robot profile, replayed on another.

A motion that stands on the SimSpark Nao may fall on the real Nao H25 (other masses, link lengths,
ranges, servos; :mod:`sim.robots`). :func:`cross_assess` replays a result on any profile and judges
it with the success test (:mod:`optim.success`: it stands through motion, hold and 2 s more *and*
keeps the captured motion), against the same baselines replayed on that robot. :func:`cross_check`
does it for a stored run and records the verdict in a side table of the store's SQLite file
(``cross_robot``; the runs schema itself is unchanged), which the report reads for its
"stands on both" column.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from nao_workbench.optim.basis import TraceModel
from nao_workbench.optim.run import RunConfig
from nao_workbench.optim.store import RunStore
from nao_workbench.optim.success import Assessment, assess
from nao_workbench.sim.feedback import BalanceFeedback
from nao_workbench.sim.motion import Motion
from nao_workbench.sim.robots import robot as robot_profile
from nao_workbench.sim.rollout import ReplayEngine

__all__ = ["CrossCheck", "cross_assess", "cross_check", "stored_cross_checks"]

_SCHEMA = """
CREATE TABLE IF NOT EXISTS cross_robot (
    run_id TEXT NOT NULL,
    robot TEXT NOT NULL,
    success INTEGER NOT NULL,
    stands INTEGER NOT NULL,
    kept_ratio REAL,
    reasons TEXT NOT NULL,
    assessment TEXT NOT NULL,
    created REAL NOT NULL,
    PRIMARY KEY (run_id, robot)
);
"""


@dataclass(frozen=True)
class CrossCheck:
    """One result judged on one robot.

    Attributes:
        run_id: the stored run ("" for a result that is not stored).
        home: the robot the result was stabilised on.
        robot: the robot it was replayed on.
        success: it passes the success test there (stands and keeps the motion).
        stands: it does not fall during settle, motion, hold and the 2 s extra hold.
        kept_ratio: its joint error / the stand-still joint error on that robot.
        reasons: why it fails the test (empty on success).
        assessment: the whole assessment (:meth:`optim.success.Assessment.as_dict`), baselines included.
    """

    run_id: str
    home: str
    robot: str
    success: bool
    stands: bool
    kept_ratio: float | None
    reasons: tuple[str, ...]
    assessment: dict[str, Any]

    def as_dict(self) -> dict[str, Any]:
        return {
            "run_id": self.run_id,
            "home": self.home,
            "robot": self.robot,
            "success": self.success,
            "stands": self.stands,
            "kept_ratio": self.kept_ratio,
            "reasons": list(self.reasons),
        }


def cross_assess(
    source: Motion,
    best: np.ndarray,
    config: RunConfig,
    robot: str,
    *,
    engine: ReplayEngine | None = None,
    extra: dict[str, np.ndarray] | None = None,
    feedback: BalanceFeedback | None = None,
) -> Assessment:
    """The success test of the (T, 22) result ``best`` of a run with ``config`` on ``source``, replayed on ``robot``.

    The baselines (stand-still, hold-frame-0, the run's least-squares fit) are replayed on the same
    robot; ``extra`` adds more named (T, 22) replays (e.g. the captured motion itself); ``feedback``: the
    result's gyro law (:attr:`sim.motion.Motion.feedback`), closed in every replay.
    """
    profile = robot_profile(robot)
    eng = engine or ReplayEngine(robot=profile)
    if eng.robot.name != profile.name:
        raise ValueError(f"the engine simulates robot {eng.robot.name!r}, not {profile.name!r}")
    fit = TraceModel.fit(config.spec, source.angles, config.joints).traces()
    return assess(
        source,
        {"result": np.asarray(best, dtype=float), **(extra or {})},
        engine=eng,
        fit=fit,
        joints=config.joints,
        feedback=feedback,
    )


def cross_check(
    store: RunStore, run_id: str, robot: str, *, engine: ReplayEngine | None = None, record: bool = True
) -> CrossCheck:
    """Replay the stored run's best motion on ``robot`` and judge it (errors against its source motion); record it."""
    name = robot_profile(robot).name
    rec = store.get_run(run_id)
    best, source = store.load_motion(run_id, "best"), store.load_motion(run_id, "source")
    a = cross_assess(source, best.angles, rec.config, name, engine=engine, feedback=best.feedback).as_dict()
    v = a["verdicts"]["result"]
    check = CrossCheck(
        run_id=run_id,
        home=rec.config.robot,
        robot=name,
        success=bool(v["success"]),
        stands=not v["fallen_extended"],
        kept_ratio=v["kept_ratio"],
        reasons=tuple(v["reasons"]),
        assessment=a,
    )
    if record:
        c = store.table_connection(_SCHEMA)
        try:
            c.execute(
                "INSERT OR REPLACE INTO cross_robot VALUES (?,?,?,?,?,?,?,?)",
                (
                    run_id,
                    name,
                    int(check.success),
                    int(check.stands),
                    check.kept_ratio,
                    json.dumps(list(check.reasons)),
                    json.dumps(a),
                    time.time(),
                ),
            )
        finally:
            c.close()
    return check


def stored_cross_checks(store: RunStore) -> dict[str, dict[str, dict[str, Any]]]:
    """Recorded checks by run id and robot: ``{run_id: {robot: {success, stands, kept_ratio, reasons}}}``."""
    c = store.table_connection(_SCHEMA)
    try:
        rows = c.execute(
            "SELECT run_id, robot, success, stands, kept_ratio, reasons FROM cross_robot ORDER BY created"
        ).fetchall()
    finally:
        c.close()
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for run_id, robot, success, stands, kept, reasons in rows:
        out.setdefault(run_id, {})[robot] = {
            "success": bool(success),
            "stands": bool(stands),
            "kept_ratio": kept,
            "reasons": json.loads(reasons),
        }
    return out
