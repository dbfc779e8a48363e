"""League runs found on disk: one :class:`LeagueRunRecord` per run folder (``result.json``, and ``verify.json`` once
``league verify`` has played it on the real server), for the ``runs`` listing, the report and grids.

League runs live in the run store's ``league/`` folder (:func:`league_dir`) unless ``league optimize --out`` puts them
elsewhere; :func:`list_league_runs` reads every run folder under a root (one level, or two for a grid's subfolder). A
folder that is not a league run is skipped; one whose ``result.json`` cannot be read is reported by name, not raised,
so one damaged run never hides the others. A run left ``running`` by a process that is gone reads as ``interrupted``.
"""

from __future__ import annotations

import json
import os
import re
import socket
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from nao_workbench.optim.league.result import RESULT_JSON, VERIFY_JSON, read_meta
from nao_workbench.optim.store import pid_alive
from nao_workbench.sim.errors import WorkbenchError

__all__ = [
    "LEAGUE_DIR",
    "LeagueRunRecord",
    "league_dir",
    "default_run_name",
    "safe_name",
    "read_league_run",
    "list_league_runs",
    "motion_name_of",
]

LEAGUE_DIR = "league"
"""The run store's subfolder of league run folders."""


def league_dir(store_root: str | os.PathLike[str]) -> Path:
    """The folder of a run store (its root) where league runs are written and found."""
    return Path(store_root) / LEAGUE_DIR


def default_run_name(name: str, robot: str, seed: int, start: float | None = None, end: float | None = None) -> str:
    """A run folder's name: ``NAME[-START-END]-ROBOT-sSEED`` (the segment in s), reduced to letters, digits, ``.``,
    ``_`` and ``-`` so that any motion name is a safe folder name."""
    segment = "" if start is None and end is None else f"-{start or 0:g}-{'end' if end is None else f'{end:g}'}"
    return f"{safe_name(name)}{segment}-{robot}-s{seed}"


def safe_name(name: str) -> str:
    """``name`` as a folder name: letters, digits, ``.``, ``_`` and ``-`` (other runs of characters become ``_``)."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._") or "motion"


@dataclass(frozen=True)
class LeagueRunRecord:
    """One league run as its folder says.

    Attributes:
        folder: the run folder.
        motion_name: the motion's name (``result.json``'s ``motion_name``; for runs written before it, the folder's
            name less ``-ROBOT-sSEED``).
        robot: ``booster-t1`` or ``booster-k1``.
        seed: the search's seed.
        algorithm: the optimiser.
        model: the searched traces' basis and N, e.g. ``"sigmoid 8"``.
        status: ``running``, ``judging``, ``done``, ``interrupted`` (or ``running`` from a process that is gone).
        evals: evaluations spent.
        wall_s: wall time, s.
        success: the result passes the whole success test (None before it is judged).
        stands: the result stands through the hold and 2 s more in its nominal replay (None before it is judged).
        margin: share of the margin's perturbed worlds that pass (None before it is judged).
        joint_error: mean squared joint error of the nominal replay, rad^2.
        torso_error: mean squared torso orientation error, rad^2.
        kept_ratio: the result's joint error over stand-still's (lower keeps more of the motion).
        first_success_evals: evaluations at the first result that passed the whole test (None: none did).
        first_success_s: wall time then, s.
        baselines_passing: the baselines (stand-still, hold-frame-0, fit, captured) that pass the same test.
        server_stands: the result stands on the real RCSSServerMJ (None: not verified).
        server_agrees: the server's stands/falls agrees with our replay's (None: not verified).
        gap_height_mm: largest torso-height difference between the server and our replay, mm.
        gap_joint_rad: largest joint-angle difference, rad.
    """

    folder: Path
    motion_name: str
    robot: str
    seed: int
    algorithm: str
    model: str
    status: str
    evals: int
    wall_s: float
    success: bool | None
    stands: bool | None
    margin: float | None
    joint_error: float | None
    torso_error: float | None
    kept_ratio: float | None
    first_success_evals: int | None
    first_success_s: float | None
    baselines_passing: tuple[str, ...]
    server_stands: bool | None
    server_agrees: bool | None
    gap_height_mm: float | None
    gap_joint_rad: float | None

    @property
    def judged(self) -> bool:
        """The run has a judged result: it ended (done, or interrupted: its best so far judged) and was judged."""
        return self.status in ("done", "interrupted") and self.success is not None

    @property
    def id(self) -> str:
        """The folder's name: a league run's id in listings."""
        return self.folder.name

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready fields (the folder as a string)."""
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d.update(folder=str(self.folder), id=self.id, baselines_passing=list(self.baselines_passing))
        return d


def motion_name_of(meta: dict[str, Any], folder: Path) -> str:
    """The motion's name: ``motion_name`` when the run wrote it, else the folder's name less ``-ROBOT-sSEED``."""
    name = meta.get("motion_name")
    if isinstance(name, str) and name:
        return name
    suffix = f"-{meta.get('robot')}-s{meta.get('cfg', {}).get('seed')}"
    return (
        folder.name[: -len(suffix)] if folder.name.endswith(suffix) and len(folder.name) > len(suffix) else folder.name
    )


def _alive(meta: dict[str, Any]) -> bool:
    """The process that wrote a ``running`` result is alive (unknown host or pid: assumed so)."""
    pid, host = meta.get("pid"), meta.get("host")
    if not isinstance(pid, int) or host != socket.gethostname():
        return True
    return pid_alive(pid)


def _number(v: Any) -> float | None:
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def read_league_run(folder: str | os.PathLike[str]) -> LeagueRunRecord:
    """The record of one run folder; a folder without a readable league ``result.json`` is a ``ValueError`` saying why."""
    path = Path(folder)
    try:
        meta = read_meta(path)
    except WorkbenchError as e:
        raise ValueError(str(e)) from None
    try:
        return _record(path, meta)
    except (TypeError, ValueError, AttributeError) as e:
        raise ValueError(f"{path / RESULT_JSON}: a field is malformed ({e})") from None


def _table(doc: dict[str, Any], key: str) -> dict[str, Any]:
    """``doc[key]`` when it is a JSON object, else an empty one."""
    v = doc.get(key)
    return v if isinstance(v, dict) else {}


def _record(path: Path, meta: dict[str, Any]) -> LeagueRunRecord:
    cfg, verdict, baselines = _table(meta, "cfg"), _table(meta, "verdict"), _table(meta, "baselines")
    first = _table(meta, "first_success")
    status = str(meta.get("status", "unknown"))
    if status in ("running", "judging") and not _alive(meta):
        status = "interrupted"
    try:  # the server's verdict, once league verify has played the run
        server = json.loads((path / VERIFY_JSON).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        server = {}
    server = server if isinstance(server, dict) else {}
    on_server, gap = _table(server, "on_server"), _table(_table(server, "gap"), "episode")
    problem = _table(cfg, "problem")
    height = _number(gap.get("height_max_m"))
    first_evals = first.get("evals")
    return LeagueRunRecord(
        folder=path,
        motion_name=motion_name_of(meta, path),
        robot=str(meta.get("robot", "?")),
        seed=int(cfg.get("seed", 0)),
        algorithm=str(cfg.get("algorithm", "?")),
        model=f"{problem.get('basis', '?')} {problem.get('num_params', '?')}",
        status=status,
        evals=int(meta.get("evals", 0)),
        wall_s=float(meta.get("wall_s", 0.0)),
        success=verdict.get("success") if isinstance(verdict.get("success"), bool) else None,
        stands=verdict.get("stands") if isinstance(verdict.get("stands"), bool) else None,
        margin=_number(verdict.get("margin_share")),
        joint_error=_number(verdict.get("joint_error")),
        torso_error=_number(verdict.get("torso_error")),
        kept_ratio=_number(verdict.get("kept_ratio")),
        first_success_evals=int(first_evals) if isinstance(first_evals, int) else None,
        first_success_s=_number(first.get("wall_s")),
        baselines_passing=tuple(k for k, v in baselines.items() if isinstance(v, dict) and v.get("success") is True),
        server_stands=on_server.get("stands") if isinstance(on_server.get("stands"), bool) else None,
        server_agrees=server.get("agree") if isinstance(server.get("agree"), bool) else None,
        gap_height_mm=None if height is None else height * 1000.0,
        gap_joint_rad=_number(gap.get("joint_max_rad")),
    )


def list_league_runs(*roots: str | os.PathLike[str]) -> tuple[list[LeagueRunRecord], list[str]]:
    """Every league run folder under ``roots`` (each root's subfolders, and theirs: a grid's), sorted by robot, motion
    and seed; and one line per folder whose ``result.json`` is there but unreadable. Missing roots are skipped."""
    records: list[LeagueRunRecord] = []
    problems: list[str] = []
    seen: set[Path] = set()

    def visit(folder: Path, depth: int) -> None:
        try:
            children = sorted(p for p in folder.iterdir() if p.is_dir())
        except OSError:
            return
        for child in children:
            if (child / RESULT_JSON).exists():
                key = child.resolve()
                if key in seen:
                    continue
                seen.add(key)
                try:
                    records.append(read_league_run(child))
                except ValueError as e:
                    problems.append(str(e))
            elif depth > 0:
                visit(child, depth - 1)

    for root in roots:
        visit(Path(root), 1)
    records.sort(key=lambda r: (r.robot, r.motion_name, r.seed, r.id))
    return records, problems
