"""``nao-workbench report``: the paper's Tables 1/2 and learning curves (Figs. 4/6) from the run store."""

from __future__ import annotations

import argparse
from pathlib import Path

from nao_workbench.optim.experiments.report import write_report
from nao_workbench.optim.store import RunStore
from nao_workbench.sim.pd_replay import BOOSTER_NAMES
from nao_workbench.workbench.commands._args import add_store_argument, any_robot_argument


def add_parser(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> argparse.ArgumentParser:
    p = sub.add_parser(
        "report", help="tables (evals, errors, success, robustness) and learning curves of the stored runs"
    )
    add_store_argument(p)
    p.add_argument(
        "-o", "--output", type=Path, required=True, metavar="REPORT_DIR", help="folder to write the report into"
    )
    p.add_argument(
        "--robot",
        default=None,
        type=any_robot_argument,
        metavar="ROBOT[:VARIANT]",
        help="only the runs stabilised on this robot (a Nao profile or "
        f"{', '.join(BOOSTER_NAMES)}; default: every robot, grouped by robot)",
    )
    p.add_argument(
        "--league",
        type=Path,
        action="append",
        default=None,
        metavar="DIR",
        help="a folder of league run folders to report beside the store's own league/ (repeatable)",
    )
    return p


def run(args: argparse.Namespace) -> int:
    store = RunStore(args.store)
    files = write_report(store, args.output, robot=args.robot, league=args.league or ())
    league = "" if files.league is None else f" and {files.league.name}"
    print(
        f"report: {files.summary} ({len(files.figures) // 2} learning-curve figures, table {files.table.name}{league})"
    )
    return 0
