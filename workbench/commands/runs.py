"""``nao-workbench runs``: list the run store: the Nao's runs, and the league runs in its ``league/`` folder."""

from __future__ import annotations

import argparse
import json
import sys

from nao_workbench.optim.league.listing import LeagueRunRecord, league_dir, list_league_runs
from nao_workbench.optim.store import RunStore
from nao_workbench.workbench.commands._args import add_store_argument


def add_parser(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> argparse.ArgumentParser:
    p = sub.add_parser("runs", help="list the runs in the store")
    add_store_argument(p)
    p.add_argument("--json", action="store_true", help="print a JSON list")
    return p


def run(args: argparse.Namespace) -> int:
    store = RunStore(args.store)
    runs = store.list_runs()
    league, problems = list_league_runs(league_dir(store.root))
    for p in problems:
        print(f"warning: {p}", file=sys.stderr)
    if args.json:
        keep = (
            "id",
            "status",
            "motion_name",
            "variant",
            "evaluations",
            "best_error",
            "torso_error",
            "joint_error",
            "fallen",
            "initial_error",
            "label",
            "note",
            "wall_s",
            "success",
            "fallen_extended",
            "kept_ratio",
        )
        rows = []
        for r in runs:
            d = {k: getattr(r, k) for k in keep}
            d.update(
                kind="nao",
                basis=r.config.basis,
                num_params=r.config.num_params,
                seed=r.config.seed,
                method=r.config.method(),
                robot=r.config.robot,
            )
            rows.append(d)
        rows += [{"kind": "league", **lr.as_dict()} for lr in league]
        print(json.dumps(rows))
        return 0
    if not runs and not league:
        print(f"no runs in {store.root}")
        return 0
    if league:
        _print_league(league)
    if not runs:
        return 0
    print(
        f"{'run id':24s} {'status':11s} {'motion':18s} {'basis':10s} {'N':>2s} {'algo':8s} {'seed':>4s} {'evals':>6s} "
        f"{'error':>8s} {'fallen':6s} {'kept':>5s} {'success':7s} {'robot':8s} label"
    )
    for r in runs:
        err = f"{r.best_error:.4f}" if r.best_error is not None else "-"
        fl = "-" if r.fallen is None else ("yes" if r.fallen else "no")
        kept = "-" if r.kept_ratio is None else f"{r.kept_ratio:.2f}"
        ok = "-" if r.success is None else ("yes" if r.success else "no")
        print(
            f"{r.id:24s} {r.status:11s} {r.motion_name[:18]:18s} {r.config.basis:10s} {r.config.num_params:2d} "
            f"{r.variant:8s} {r.config.seed:4d} {r.evaluations:6d} {err:>8s} {fl:6s} {kept:>5s} {ok:7s} {r.config.robot:8s} {r.label or '-'}"
        )
    return 0


def _yes(v: bool | None) -> str:
    return "-" if v is None else ("yes" if v else "no")


def _print_league(runs: list[LeagueRunRecord]) -> None:
    w = max(len("league run"), *(len(r.id) for r in runs))
    print(
        f"{'league run':{w}s} {'status':11s} {'robot':10s} {'motion':18s} {'seed':>4s} {'evals':>6s} {'joint':>7s} "
        f"{'stands':6s} {'margin':>6s} {'success':7s} server"
    )
    for r in runs:
        joint = "-" if r.joint_error is None else f"{r.joint_error:.4f}"
        margin = "-" if r.margin is None else f"{r.margin:.0%}"
        server = "-" if r.server_stands is None else ("stands" if r.server_stands else "falls")
        print(
            f"{r.id:{w}s} {r.status:11s} {r.robot:10s} {r.motion_name[:18]:18s} {r.seed:4d} {r.evals:6d} "
            f"{joint:>7s} {_yes(r.stands):6s} {margin:>6s} {_yes(r.success):7s} {server}"
        )
    print()
