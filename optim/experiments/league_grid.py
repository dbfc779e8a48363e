"""A grid's runs on the league robots: ``robots = ["booster-t1", "booster-k1"]`` in a grid spec
(:mod:`optim.experiments.grid`) runs ``league optimize``'s search (:func:`optim.league.run.run_league`) per motion,
(basis, N), algorithm and seed, into league run folders of the run store.

* Each capture is mapped to each robot once (:func:`mapping.booster.map_to_booster`); a Nao motion file cannot be (it
  holds the Nao's angles, not a skeleton), and the error names ``motions[i]``.
* The spec's bases, N, algorithms, seeds, popsize, sigma0 and ``budget.evals`` (or a motion's own ``evals``) apply;
  ``methods``, ``[robust]``, ``[options]`` and ``all_servo_variants`` are the Nao's. As on the Nao, a grid spends each
  run's whole budget (the first success is recorded on the way).
* A run's folder is ``<store>/league/<grid>/<motion>-<robot>-<basis><N>-<algorithm>-s<seed>-<key>``, the key a digest
  of the capture file, its segment and the settings. Resuming: a folder whose run is ``done`` is skipped, any other
  runs again. Runs go one after another (each replay batch uses every core already).
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from nao_workbench.mapping.booster import BoosterMotion, map_to_booster
from nao_workbench.mapping.retarget import load_segment
from nao_workbench.mapping.rigs import read_joint_map
from nao_workbench.mapping.source import is_motion_file
from nao_workbench.optim.experiments.grid import GridSpec, GridSpecError, MotionEntry, file_digest
from nao_workbench.optim.experiments.grid_runner import GridProgress, GridSummary
from nao_workbench.optim.league.listing import league_dir, read_league_run, safe_name
from nao_workbench.optim.league.problem import LeagueProblemCfg
from nao_workbench.optim.league.run import LeagueRunCfg, run_league
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.pd_replay import PDReplayEngine

__all__ = ["LeagueTask", "expand_league_grid", "run_league_grid"]


@dataclass(frozen=True, eq=False)
class LeagueTask:
    """One league run of a grid: its key, the motion mapped to the robot, the run's settings."""

    key: str
    grid: str
    motion_label: str
    entry: MotionEntry
    motion: BoosterMotion
    cfg: LeagueRunCfg

    @property
    def robot(self) -> str:
        return self.motion.robot

    @property
    def folder_name(self) -> str:
        """The run folder's name inside the grid's folder."""
        p = self.cfg.problem
        name = f"{self.motion_label}-{self.robot}-{p.basis}{p.num_params}-{self.cfg.algorithm}-s{self.cfg.seed}"
        return f"{safe_name(name)}-{self.key[:8]}"

    def folder(self, store_root: str | Path) -> Path:
        """This run's folder under a run store."""
        return league_dir(store_root) / safe_name(self.grid) / self.folder_name


def _key(entry: MotionEntry, digest: str, robot: str, cfg: LeagueRunCfg) -> str:
    doc = {
        "motion": {"sha256": digest, "name": entry.name, "start": entry.start, "end": entry.end},
        "robot": robot,
        "basis": cfg.problem.basis,
        "num_params": cfg.problem.num_params,
        "algorithm": cfg.algorithm,
        "evals": cfg.evals,
        "popsize": cfg.popsize,
        "sigma0": cfg.sigma0,
        "seed": cfg.seed,
    }
    if entry.joint_map is not None:
        doc["joint_map_sha256"] = file_digest(entry.joint_map)
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:24]


def expand_league_grid(spec: GridSpec) -> list[LeagueTask]:
    """Every league run of ``spec`` (robot-, then motion-major order); a motion that cannot be mapped to a league robot
    is a :class:`GridSpecError` naming ``motions[i]``."""
    if not spec.league_robots:
        return []
    if spec.budget_evals is None and any(m.evals is None for m in spec.motions):
        raise GridSpecError(f"{spec.source}: budget: league robots take a budget in evals")
    errors: list[str] = []
    tasks: list[LeagueTask] = []
    for robot in spec.league_robots:
        for i, entry in enumerate(spec.motions):
            where = f"{spec.source}: motions[{i}] ({entry.name}) on {robot}"
            if is_motion_file(entry.path):
                errors.append(f"{where}: a Nao motion file; a league robot needs a capture (BVH, CAD-60, CSV/NPZ)")
                continue
            try:
                jm = None if entry.joint_map is None else read_joint_map(entry.joint_map)
                skeleton, calibration = load_segment(entry.path, start=entry.start, end=entry.end, joint_map=jm)
                motion = map_to_booster(skeleton, robot, calibration=calibration)
            except WorkbenchError as e:
                errors.append(f"{where}: {e}")
                continue
            digest = file_digest(entry.path)
            for basis, n in spec.models:
                for algo in spec.algorithms:
                    for seed in spec.seeds:
                        try:
                            cfg = LeagueRunCfg(
                                problem=LeagueProblemCfg(basis=basis, num_params=n),
                                algorithm=algo,
                                evals=entry.evals if entry.evals is not None else int(spec.budget_evals or 0),
                                popsize=spec.popsize,
                                sigma0=spec.sigma0,
                                seed=seed,
                                stop_at_success=False,  # a grid compares what each budget reaches, as on the Nao
                            )
                        except WorkbenchError as e:
                            errors.append(f"{where}, {basis} N={n} {algo}: {e}")
                            continue
                        key = _key(entry, digest, robot, cfg)
                        tasks.append(LeagueTask(key, spec.name, entry.name, entry, motion, cfg))
    if errors:
        raise GridSpecError("\n".join(errors))
    return tasks


def _done(folder: Path) -> bool:
    try:
        return read_league_run(folder).status == "done"
    except ValueError:
        return False


def run_league_grid(
    tasks: list[LeagueTask], store_root: str | Path, *, progress: Callable[[GridProgress], None] | None = None
) -> GridSummary:
    """Run every task whose folder holds no finished run, one after another; a run that fails is recorded and the grid
    goes on; a Ctrl-C ends the run in flight (its best so far judged and written, :func:`run_league`) and the grid."""
    t0 = time.monotonic()
    todo = [t for t in tasks if not _done(t.folder(store_root))]
    skipped = len(tasks) - len(todo)
    engines: dict[str, PDReplayEngine] = {}
    failed: list[tuple[str, str, str]] = []
    ran = done = evaluations = 0
    try:
        for t in todo:
            ran += 1
            folder = t.folder(store_root)
            segment = {"path": str(t.entry.path), "start": t.entry.start, "end": t.entry.end}
            try:
                engine = engines.get(t.robot) or engines.setdefault(t.robot, PDReplayEngine(t.robot))
                result = run_league(t.motion, t.cfg, out=folder, engine=engine, source=segment, name=t.motion_label)
            except WorkbenchError as e:
                failed.append((t.key, folder.name, str(e)))
            else:
                evaluations += result.evals
                if result.meta.get("status") == "interrupted":
                    failed.append((t.key, folder.name, "interrupted (Ctrl-C); run the grid again to redo it"))
                    break
                done += 1
            if progress is not None:
                progress(GridProgress(len(tasks), skipped, done, len(failed), evaluations, time.monotonic() - t0))
    finally:
        for engine in engines.values():  # the replay threads end with the grid
            engine.close()
    return GridSummary(
        total=len(tasks),
        skipped=skipped,
        ran=ran,
        failed=tuple(failed),
        run_ids={t.key: t.folder_name for t in tasks},
        evaluations=evaluations,
        wall_s=time.monotonic() - t0,
        backend="league",
        workers=1,
    )
