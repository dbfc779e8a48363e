"""The run store: SQLite (WAL) for runs, generations and labels; best motions as ``.npz`` beside it.

Layout of a store folder::

    runs.sqlite             runs, generations
    motions/<run_id>.source.npz   the motion the run started from
    motions/<run_id>.best.npz     the best motion (written atomically, then referenced)

Every write is one transaction (atomic); motion files are written with a temporary file and a
rename before the row that names them. Each thread gets its own connection, so one writer thread
(a run) and many readers (the web app) are safe at once. A run whose process died is found when
a store is opened (status ``running``, its process gone) and marked ``interrupted``.
"""

from __future__ import annotations

import json
import os
import socket
import sqlite3
import threading
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nao_workbench.optim.run import GenerationReport, RunConfig, RunResult, assessment_success
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.motion import Motion

__all__ = ["RunStore", "RunRecord", "StoreError", "LABELS", "RUN_STATUSES", "default_store_dir"]

LABELS = ("success", "failure")
RUN_STATUSES = ("running", "finished", "stopped", "interrupted", "failed")
SCHEMA_VERSION = 1

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
    id TEXT PRIMARY KEY,
    created REAL NOT NULL,
    updated REAL NOT NULL,
    status TEXT NOT NULL,
    pid INTEGER,
    motion_name TEXT NOT NULL,
    motion_source TEXT NOT NULL,
    segment TEXT NOT NULL,
    basis TEXT NOT NULL,
    num_params INTEGER NOT NULL,
    algorithm TEXT NOT NULL,
    variant TEXT NOT NULL,
    seed INTEGER NOT NULL,
    config TEXT NOT NULL,
    budget_evals INTEGER,
    evaluations INTEGER NOT NULL DEFAULT 0,
    best_error REAL,
    torso_error REAL,
    joint_error REAL,
    fallen INTEGER,
    initial_error REAL,
    initial_fallen INTEGER,
    captured_error REAL,
    captured_fallen INTEGER,
    wall_s REAL,
    sim_time REAL,
    best_params TEXT,
    basis_description TEXT,
    params_table TEXT,
    source_motion TEXT,
    best_motion TEXT,
    label TEXT,
    note TEXT NOT NULL DEFAULT '',
    labelled_at REAL,
    error TEXT
);
CREATE TABLE IF NOT EXISTS generations (
    run_id TEXT NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
    generation INTEGER NOT NULL,
    evaluations INTEGER NOT NULL,
    best REAL NOT NULL,
    mean REAL NOT NULL,
    median REAL NOT NULL,
    best_torso REAL NOT NULL,
    best_joint REAL NOT NULL,
    best_fallen INTEGER NOT NULL,
    wall_time REAL NOT NULL,
    sim_time REAL NOT NULL,
    generation_best REAL NOT NULL,
    PRIMARY KEY (run_id, generation)
);
"""


_ADDED_RUN_COLUMNS = (
    ("success", "INTEGER"),
    ("fallen_extended", "INTEGER"),
    ("kept_ratio", "REAL"),
    ("assessment", "TEXT"),
)
"""Columns added to ``runs`` after schema 1 (success test, :mod:`optim.success`); stores written
before them are migrated in place by ``ALTER TABLE ... ADD COLUMN`` (old rows read as None)."""


class StoreError(WorkbenchError):
    """A store operation failed (missing run, bad label, unreadable store)."""


def _json_default(v: Any) -> Any:
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    raise TypeError(f"{type(v).__name__} is not JSON serialisable")


def default_store_dir() -> Path:
    """``$NAO_WORKBENCH_STORE`` or ``~/.local/share/nao-workbench/store``."""
    env = os.environ.get("NAO_WORKBENCH_STORE")
    return Path(env) if env else Path.home() / ".local" / "share" / "nao-workbench" / "store"


@dataclass(frozen=True)
class RunRecord:
    """One row of the runs table, decoded."""

    id: str
    created: float
    updated: float
    status: str
    motion_name: str
    motion_source: str
    segment: dict[str, Any]
    config: RunConfig
    variant: str
    evaluations: int
    best_error: float | None
    torso_error: float | None
    joint_error: float | None
    fallen: bool | None
    initial_error: float | None
    initial_fallen: bool | None
    captured_error: float | None
    captured_fallen: bool | None
    wall_s: float | None
    sim_time: float | None
    best_params: list[float] | None
    basis_description: dict[str, Any] | None
    params_table: list[list[float]] | None
    source_motion: str | None
    best_motion: str | None
    label: str | None
    note: str
    error: str | None
    success: bool | None = None
    """The best motion passes the success test (:mod:`optim.success`); None for runs stored before it."""
    fallen_extended: bool | None = None
    """The best motion falls within motion + hold + 2 s."""
    kept_ratio: float | None = None
    """The best motion's joint error / the stand-still joint error."""
    assessment: dict[str, Any] | None = None
    """The whole assessment: the result and the baselines, features, metrics, criteria."""

    @property
    def margin_share(self) -> float | None:
        """Share of the success test's perturbed replays that pass (criterion 4); None before the margin test."""
        v = ((self.assessment or {}).get("verdicts") or {}).get("result") or {}
        share = v.get("margin_share")
        return None if share is None else float(share)

    @property
    def margin_replays(self) -> int:
        """Perturbed replays of the margin test (0: none)."""
        v = ((self.assessment or {}).get("verdicts") or {}).get("result") or {}
        return int(v.get("margin_replays") or 0)

    def as_dict(self) -> dict[str, Any]:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["config"] = self.config.to_dict()
        return d


_LIVENESS_COLUMNS = (("host", "TEXT"), ("process_start", "TEXT"))
"""Columns added to ``runs`` (when missing) to tell a live run's process from a reused PID."""


def process_start(pid: int) -> str | None:
    """An identity of process ``pid`` that a reused PID does not share: ``"<boot id>:<start time in ticks>"``
    (Linux ``/proc``); None if there is no such process or the system does not tell."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as f:
            stat = f.read()
        with open("/proc/sys/kernel/random/boot_id", encoding="ascii") as f:
            boot = f.read().strip()
        return f"{boot}:{stat[stat.rindex(')') + 2 :].split()[19]}"
    except (OSError, ValueError, IndexError):
        return None


def _run_alive(pid: int | None, host: str | None, start: str | None) -> bool:
    """Whether the process that registered a run still runs: same host, same PID, same process start."""
    if not pid or pid == os.getpid():
        return False  # this process's own live runs are in RunStore._active
    if host is not None and host != socket.gethostname():
        return True  # another machine's run: it cannot be judged from here
    if start is not None and os.path.isdir("/proc"):
        return process_start(pid) == start
    return pid_alive(pid)


def pid_alive(pid: int | None) -> bool:
    """Whether process ``pid`` of this host lives (None or 0: no)."""
    if not pid:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class RunStore:
    """A folder of runs. Open one per process; it is safe to share between threads."""

    def __init__(self, root: str | os.PathLike[str] | None = None) -> None:
        self.root = Path(root) if root is not None else default_store_dir()
        try:
            (self.root / "motions").mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise StoreError(f"{self.root}: cannot create the run store folder: {e.strerror or e}") from None
        self.db_path = self.root / "runs.sqlite"
        self._local = threading.local()
        self._write_lock = threading.Lock()
        self._active: set[str] = set()
        try:
            with self._write_lock:
                self._conn().executescript("BEGIN IMMEDIATE;" + _SCHEMA + "COMMIT;")
                have = {r["name"] for r in self._conn().execute("PRAGMA table_info(runs)").fetchall()}
                for name, kind in _ADDED_RUN_COLUMNS:
                    if name not in have:
                        self._conn().execute(f"ALTER TABLE runs ADD COLUMN {name} {kind}")
            with self._tx() as c:
                c.execute("INSERT OR IGNORE INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))
                have = {r["name"] for r in c.execute("PRAGMA table_info(runs)")}
                for name, kind in _LIVENESS_COLUMNS:
                    if name not in have:
                        c.execute(f"ALTER TABLE runs ADD COLUMN {name} {kind}")
        except sqlite3.DatabaseError as e:
            raise StoreError(f"{self.db_path}: not a readable run store ({e})") from None
        self.mark_interrupted()

    # ------------------------------------------------------------------ connections
    def table_connection(self, schema: str) -> sqlite3.Connection:
        """A new autocommit connection to the store's database with ``schema`` (``CREATE TABLE IF NOT
        EXISTS ...``) applied: for modules that keep their own tables beside the runs (robustness,
        cross-robot checks). The caller closes it."""
        c = sqlite3.connect(self.db_path, timeout=30.0, isolation_level=None)
        c.execute("PRAGMA journal_mode=WAL")
        c.executescript(schema)
        return c

    def _conn(self) -> sqlite3.Connection:
        c = getattr(self._local, "conn", None)
        if c is None:
            c = sqlite3.connect(self.db_path, timeout=30.0, isolation_level=None, check_same_thread=True)
            c.execute("PRAGMA journal_mode=WAL")
            c.execute("PRAGMA synchronous=NORMAL")
            c.execute("PRAGMA foreign_keys=ON")
            c.row_factory = sqlite3.Row
            self._local.conn = c
        return c

    @contextmanager
    def _tx(self) -> Iterator[sqlite3.Connection]:
        c = self._conn()
        with self._write_lock:
            c.execute("BEGIN IMMEDIATE")
            try:
                yield c
            except BaseException:
                c.execute("ROLLBACK")
                raise
            else:
                c.execute("COMMIT")

    def close(self) -> None:
        """Close this thread's connection."""
        c = getattr(self._local, "conn", None)
        if c is not None:
            c.close()
            self._local.conn = None

    # ------------------------------------------------------------------ runs
    def mark_interrupted(self) -> list[str]:
        """Mark runs left ``running`` by a dead process as ``interrupted``; returns their ids."""
        rows = self._conn().execute("SELECT id, pid, host, process_start FROM runs WHERE status = 'running'").fetchall()
        dead = [
            r["id"]
            for r in rows
            if r["id"] not in self._active and not _run_alive(r["pid"], r["host"], r["process_start"])
        ]
        if dead:
            with self._tx() as c:
                c.executemany(
                    "UPDATE runs SET status='interrupted', updated=? WHERE id=? AND status='running'",
                    [(time.time(), i) for i in dead],
                )
        return dead

    def create_run(self, motion: Motion, config: RunConfig, *, segment: dict[str, Any] | None = None) -> str:
        """Register a new run (status ``running``) and save its source motion; returns the run id."""
        run_id = time.strftime("%Y%m%d-%H%M%S") + "-" + uuid.uuid4().hex[:6]
        src = self.root / "motions" / f"{run_id}.source.npz"
        motion.save(src)
        now = time.time()
        seg = segment if segment is not None else motion.meta.get("segment", {})
        try:
            self._insert_run(run_id, now, motion, config, seg, src)
        except BaseException:
            src.unlink(missing_ok=True)  # no orphan motion file when the row cannot be written
            raise
        self._active.add(run_id)
        return run_id

    def _insert_run(
        self, run_id: str, now: float, motion: Motion, config: RunConfig, seg: dict[str, Any], src: Path
    ) -> None:
        with self._tx() as c:
            c.execute(
                "INSERT INTO runs (id, created, updated, status, pid, motion_name, motion_source, segment, basis, num_params,"
                " algorithm, variant, seed, config, budget_evals, source_motion) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                (
                    run_id,
                    now,
                    now,
                    "running",
                    os.getpid(),
                    motion.name,
                    motion.source,
                    json.dumps(seg),
                    config.basis,
                    config.num_params,
                    config.algorithm,
                    config.variant(),
                    config.seed,
                    json.dumps(config.to_dict()),
                    config.budget_evals,
                    str(src.relative_to(self.root)),
                ),
            )
            c.execute(
                "UPDATE runs SET host=?, process_start=? WHERE id=?",
                (socket.gethostname(), process_start(os.getpid()), run_id),
            )

    def checkpoint_best(
        self, run_id: str, params: np.ndarray, motion: Motion, *, generation: int = 0, error: float | None = None
    ) -> None:
        """Save the best so far (motion file atomically, then the row), so a killed run keeps it; the motion's
        ``meta["checkpoint"]`` records the generation and its fitness (rad^2)."""
        best = self.root / "motions" / f"{run_id}.best.npz"
        checkpoint = {"generation": int(generation), "best_error": None if error is None else float(error)}
        motion.with_angles(motion.angles, meta={**motion.meta, "run_id": run_id, "checkpoint": checkpoint}).save(best)
        with self._tx() as c:
            c.execute(
                "UPDATE runs SET best_params=?, best_motion=?, updated=? WHERE id=?",
                (json.dumps(np.asarray(params).tolist()), str(best.relative_to(self.root)), time.time(), run_id),
            )

    def add_generation(self, run_id: str, g: GenerationReport) -> None:
        """Append one generation's report (and the evaluation count and best so far on the run)."""
        with self._tx() as c:
            c.execute(
                "INSERT OR REPLACE INTO generations VALUES (?,?,?,?,?,?,?,?,?,?,?,?)",
                (
                    run_id,
                    g.generation,
                    g.evaluations,
                    g.best,
                    g.mean,
                    g.median,
                    g.best_torso,
                    g.best_joint,
                    int(g.best_fallen),
                    g.wall_time,
                    g.sim_time,
                    g.generation_best,
                ),
            )
            c.execute(
                "UPDATE runs SET evaluations=?, best_error=?, torso_error=?, joint_error=?, fallen=?, wall_s=?, sim_time=?,"
                " updated=? WHERE id=?",
                (
                    g.evaluations,
                    g.best,
                    g.best_torso,
                    g.best_joint,
                    int(g.best_fallen),
                    g.wall_time,
                    g.sim_time,
                    time.time(),
                    run_id,
                ),
            )

    def finish_run(self, run_id: str, result: RunResult) -> None:
        """Store the result: the best motion file first (atomic), then the row (one transaction)."""
        best = self.root / "motions" / f"{run_id}.best.npz"
        motion = result.best_motion.with_angles(
            result.best_motion.angles, meta={**result.best_motion.meta, "run_id": run_id}
        )
        motion.save(best)
        status = "stopped" if result.stopped else "finished"
        a = getattr(result, "assessment", None)
        verdict = a["verdicts"]["result"] if a else None
        with self._tx() as c:
            if verdict is not None:
                c.execute(
                    "UPDATE runs SET success=?, fallen_extended=?, kept_ratio=?, assessment=? WHERE id=?",
                    (
                        int(bool(assessment_success(a))),
                        int(verdict["fallen_extended"]),
                        float(verdict["kept_ratio"]),
                        json.dumps(a, allow_nan=False, default=_json_default),
                        run_id,
                    ),
                )
            c.execute(
                "UPDATE runs SET status=?, updated=?, evaluations=?, best_error=?, torso_error=?, joint_error=?, fallen=?,"
                " initial_error=?, initial_fallen=?, captured_error=?, captured_fallen=?, wall_s=?, sim_time=?,"
                " best_params=?, basis_description=?, params_table=?, best_motion=? WHERE id=?",
                (
                    status,
                    time.time(),
                    result.evaluations,
                    result.best_error,
                    result.torso_error,
                    result.joint_error,
                    int(result.fallen),
                    result.initial_error,
                    int(result.initial_fallen),
                    result.captured_error,
                    int(result.captured_fallen),
                    result.wall_s,
                    result.sim_time,
                    json.dumps(np.asarray(result.best_params).tolist()),
                    json.dumps(result.basis),
                    json.dumps(np.asarray(result.params_table).tolist()),
                    str(best.relative_to(self.root)),
                    run_id,
                ),
            )
        self._active.discard(run_id)

    def fail_run(self, run_id: str, message: str) -> None:
        """Mark a run ``failed`` with an error message."""
        with self._tx() as c:
            c.execute("UPDATE runs SET status='failed', error=?, updated=? WHERE id=?", (message, time.time(), run_id))
        self._active.discard(run_id)

    def set_label(self, run_id: str, label: str | None, note: str = "") -> None:
        """Store a person's judgement: ``"success"``, ``"failure"`` or None (unlabelled), with a note."""
        if label is not None and label not in LABELS:
            raise StoreError(f"label {label!r} is invalid; valid labels: {', '.join(LABELS)} (or none)")
        if not isinstance(note, str) or len(note) > 10_000:
            raise StoreError("note must be text of at most 10000 characters")
        with self._tx() as c:
            n = c.execute(
                "UPDATE runs SET label=?, note=?, labelled_at=?, updated=? WHERE id=?",
                (label, note, time.time(), time.time(), run_id),
            ).rowcount
        if n == 0:
            raise StoreError(f"no run {run_id!r} in the store {self.root}")

    def delete_run(self, run_id: str) -> None:
        """Remove a run, its generations and its motion files."""
        rec = self.get_run(run_id)
        with self._tx() as c:
            c.execute("DELETE FROM generations WHERE run_id=?", (run_id,))
            c.execute("DELETE FROM runs WHERE id=?", (run_id,))
        for rel in (rec.source_motion, rec.best_motion):
            if rel:
                (self.root / rel).unlink(missing_ok=True)

    # ------------------------------------------------------------------ reading
    @staticmethod
    def _record(r: sqlite3.Row) -> RunRecord:
        def opt_bool(v: Any) -> bool | None:
            return None if v is None else bool(v)

        def opt_json(v: Any) -> Any:
            return None if v is None else json.loads(v)

        return RunRecord(
            id=r["id"],
            created=r["created"],
            updated=r["updated"],
            status=r["status"],
            motion_name=r["motion_name"],
            motion_source=r["motion_source"],
            segment=json.loads(r["segment"]),
            config=RunConfig.from_dict(json.loads(r["config"])),
            variant=r["variant"],
            evaluations=r["evaluations"],
            best_error=r["best_error"],
            torso_error=r["torso_error"],
            joint_error=r["joint_error"],
            fallen=opt_bool(r["fallen"]),
            initial_error=r["initial_error"],
            initial_fallen=opt_bool(r["initial_fallen"]),
            captured_error=r["captured_error"],
            captured_fallen=opt_bool(r["captured_fallen"]),
            wall_s=r["wall_s"],
            sim_time=r["sim_time"],
            best_params=opt_json(r["best_params"]),
            basis_description=opt_json(r["basis_description"]),
            params_table=opt_json(r["params_table"]),
            source_motion=r["source_motion"],
            best_motion=r["best_motion"],
            label=r["label"],
            note=r["note"],
            error=r["error"],
            success=opt_bool(r["success"]),
            fallen_extended=opt_bool(r["fallen_extended"]),
            kept_ratio=r["kept_ratio"],
            assessment=opt_json(r["assessment"]),
        )

    def get_run(self, run_id: str) -> RunRecord:
        """One run by id; a missing id is a :class:`StoreError` naming the store."""
        r = self._conn().execute("SELECT * FROM runs WHERE id=?", (run_id,)).fetchone()
        if r is None:
            raise StoreError(f"no run {run_id!r} in the store {self.root}")
        return self._record(r)

    def list_runs(self, *, status: str | None = None) -> list[RunRecord]:
        """All runs, newest first (optionally one status)."""
        if status is not None and status not in RUN_STATUSES:
            raise StoreError(f"status {status!r} is invalid; valid: {', '.join(RUN_STATUSES)}")
        q = "SELECT * FROM runs" + (" WHERE status=?" if status else "") + " ORDER BY created DESC, id DESC"
        rows = self._conn().execute(q, (status,) if status else ()).fetchall()
        return [self._record(r) for r in rows]

    def generations(self, run_id: str) -> list[GenerationReport]:
        """The run's generation reports in order."""
        rows = (
            self._conn().execute("SELECT * FROM generations WHERE run_id=? ORDER BY generation", (run_id,)).fetchall()
        )
        return [
            GenerationReport(
                generation=r["generation"],
                evaluations=r["evaluations"],
                best=r["best"],
                mean=r["mean"],
                median=r["median"],
                best_torso=r["best_torso"],
                best_joint=r["best_joint"],
                best_fallen=bool(r["best_fallen"]),
                wall_time=r["wall_time"],
                sim_time=r["sim_time"],
                generation_best=r["generation_best"],
            )
            for r in rows
        ]

    def load_motion(self, run_id: str, which: str = "best") -> Motion:
        """The run's ``"best"`` or ``"source"`` motion."""
        if which not in ("best", "source"):
            raise StoreError(f"which={which!r} is invalid; valid: best, source")
        rec = self.get_run(run_id)
        rel = rec.best_motion if which == "best" else rec.source_motion
        if not rel:
            raise StoreError(f"run {run_id} has no {which} motion yet (status {rec.status})")
        return Motion.load(self.root / rel)
