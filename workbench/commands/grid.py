"""``nao-workbench grid``: run a TOML grid of experiments (locally or on Ray) into the run store; a league robot's runs
(``robots = ["booster-k1"]``) go to league run folders in the store's ``league/`` (:mod:`optim.experiments.league_grid`)."""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

from nao_workbench.optim.experiments.grid import expand_grid, load_grid
from nao_workbench.optim.experiments.grid_runner import GridProgress, GridSummary, format_progress, run_grid
from nao_workbench.optim.experiments.league_grid import LeagueTask, expand_league_grid, run_league_grid
from nao_workbench.optim.league.listing import league_dir, safe_name
from nao_workbench.optim.store import RunStore
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.workbench.commands._args import add_store_argument, any_robot_argument


def add_parser(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> argparse.ArgumentParser:
    p = sub.add_parser("grid", help="run a grid of experiments (motions x bases x N x algorithms x seeds)")
    p.add_argument("spec", metavar="SPEC", type=Path, help="grid spec (.toml; see examples/grid-small.toml)")
    add_store_argument(p)
    p.add_argument(
        "--ray",
        default=None,
        metavar="auto|ADDRESS|local",
        help="run on Ray: 'local' starts Ray here, 'auto' joins the running cluster, or a cluster address",
    )
    p.add_argument("--workers", type=int, default=None, help="parallel runs (default: all cores / all cluster CPUs)")
    p.add_argument(
        "--only",
        action="append",
        default=[],
        metavar="FIELD=VALUE[,VALUE]",
        help="run only the part of the grid whose FIELD (motion, basis, N, algorithm, method, seed, robot) has one of"
        " the values, e.g. --only basis=sigmoid --only algorithm=cmaes (the rest can run later: keys stay the same)",
    )
    p.add_argument(
        "--robot",
        default=None,
        type=any_robot_argument,
        metavar="ROBOT[:VARIANT]",
        help="run every run on this robot profile instead of the spec's robots (default: the spec's, else simspark)",
    )
    p.add_argument("--dry-run", action="store_true", help="validate and list the runs, run nothing")
    p.add_argument("--json", action="store_true", help="print a JSON summary instead of the text one")
    return p


_ONLY = {
    "motion": lambda t: t.motion_label,
    "basis": lambda t: t.config.basis,
    "N": lambda t: str(t.config.num_params),
    "algorithm": lambda t: t.config.variant(),
    "method": lambda t: t.config.method(),
    "seed": lambda t: str(t.config.seed),
    "robot": lambda t: t.config.robot,
}
_ONLY_LEAGUE = {
    "motion": lambda t: t.motion_label,
    "basis": lambda t: t.cfg.problem.basis,
    "N": lambda t: str(t.cfg.problem.num_params),
    "algorithm": lambda t: t.cfg.algorithm,
    "method": lambda t: "league",
    "seed": lambda t: str(t.cfg.seed),
    "robot": lambda t: t.robot,
}


def select_tasks(tasks: list, only: list[str]) -> list:
    """The tasks (Nao or league) matching every ``FIELD=VALUE[,VALUE...]`` of ``only`` (fields: see :data:`_ONLY`)."""
    for item in only:
        field, _, values = item.partition("=")
        if field not in _ONLY or not values:
            raise WorkbenchError(f"--only {item!r}: give FIELD=VALUE with FIELD one of {', '.join(_ONLY)}")
        keep = set(values.split(","))
        tasks = [t for t in tasks if (_ONLY_LEAGUE if isinstance(t, LeagueTask) else _ONLY)[field](t) in keep]
    return tasks


def _summary_json(s: GridSummary) -> dict:
    return {
        "total": s.total,
        "skipped": s.skipped,
        "ran": s.ran,
        "failed": [{"key": k, "run_id": r, "error": e} for k, r, e in s.failed],
        "evaluations": s.evaluations,
        "wall_s": s.wall_s,
        "evals_per_s": s.evals_per_s,
        "backend": s.backend,
        "workers": s.workers,
    }


def run(args: argparse.Namespace) -> int:
    spec = load_grid(args.spec)
    if args.robot is not None:
        spec = replace(spec, robots=(args.robot,))
    tasks = select_tasks(expand_grid(spec), args.only)  # loads (maps) every motion: bad motions fail here
    league = select_tasks(expand_league_grid(spec), args.only)
    if args.dry_run:
        for t in tasks:
            c = t.config
            print(
                f"{t.key}  {t.motion_label:16s} {c.basis:10s} N={c.num_params:<2d} {c.variant():8s} seed {c.seed}"
                f"  {c.robot}"
            )
        for lt in league:
            p = lt.cfg.problem
            print(
                f"{lt.key}  {lt.motion_label:16s} {p.basis:10s} N={p.num_params:<2d} {lt.cfg.algorithm:8s} "
                f"seed {lt.cfg.seed}  {lt.robot} (league)"
            )
        print(f"{len(tasks) + len(league)} runs")
        return 0
    store = RunStore(args.store)

    def show(p: GridProgress) -> None:
        sys.stderr.write("\r" + format_progress(spec.name, p))
        sys.stderr.flush()

    summaries: list[tuple[str, GridSummary]] = []
    if tasks or not league:
        s = run_grid(tasks, store, workers=args.workers, ray=args.ray, progress=None if args.json else show)
        if not args.json and s.ran:
            sys.stderr.write("\n")
        summaries.append(("", s))
    elif args.json:  # the Nao's part of the summary says that it had nothing to run
        summaries.append(("", GridSummary(0, 0, 0, (), {}, 0, 0.0, "local", 0)))
    if league:
        s = run_league_grid(league, store.root, progress=None if args.json else show)
        if not args.json and s.ran:
            sys.stderr.write("\n")
        summaries.append((" league", s))
    if args.json:
        out: dict[str, object] = {"grid": spec.name, "store": str(store.root)}
        for what, s in summaries:
            out.update(_summary_json(s) if not what else {"league": _summary_json(s)})
        print(json.dumps(out))
    else:
        for what, s in summaries:
            where = (
                f"store {store.root}" if not what else f"folders under {league_dir(store.root) / safe_name(spec.name)}"
            )
            print(
                f"grid {spec.name}{what}: {s.total} runs, {s.skipped} already done, {s.ran - len(s.failed)} run now, "
                f"{len(s.failed)} failed; {s.evaluations} evals in {s.wall_s:.1f} s ({s.evals_per_s:.1f} evals/s, "
                f"{s.backend}, {s.workers} workers); {where}"
            )
            for k, r, e in s.failed:
                print(f"  failed: run {r} (grid key {k}): {e}")
    return 1 if any(s.failed for _, s in summaries) else 0
