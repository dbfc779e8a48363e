"""The report's league section: league runs (:mod:`optim.league.listing`) grouped by robot and motion, beside their
baselines and the real server's verdict.

One :class:`LeagueRow` per (robot, motion, basis and N and optimiser) of finished league runs: how many runs and how many pass the whole success
test (margin included), the mean margin, the median joint error, the median evaluations and wall time to the first
success, the baselines that pass the same test in any run, and of the runs played on the real RCSSServerMJ (``league
verify``) how many stand there, how many agree with our replay and the largest gap. :func:`league_markdown` gives the
section, :data:`LEAGUE_COLUMNS` the CSV's columns.
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from dataclasses import dataclass

from nao_workbench.optim.league.listing import LeagueRunRecord

__all__ = ["LeagueRow", "LEAGUE_COLUMNS", "league_rows", "league_markdown"]


@dataclass(frozen=True)
class LeagueRow:
    """One (robot, motion) group of finished league runs (the module docstring); shares in 0-1, errors in rad^2,
    the gap over the runs that stand on the server and in our replay."""

    robot: str
    motion: str
    runs: int
    successes: int
    margin: float | None
    joint_err: float | None
    torso_err: float | None
    evals_to_success: float | None
    seconds_to_success: float | None
    baselines_passing: tuple[str, ...]
    verified: int
    server_stands: int
    server_agrees: int
    gap_height_mm: float | None
    gap_joint_rad: float | None
    seeds: tuple[int, ...]
    model: str = "sigmoid 8"
    """The basis and N of the group's runs, and their optimiser (``league optimize``'s: sigmoid 8, cmaes)."""


LEAGUE_COLUMNS = tuple(LeagueRow.__dataclass_fields__)
"""Columns of ``league.csv``."""


def _mean(v: list[float]) -> float | None:
    return statistics.fmean(v) if v else None


def _median(v: list[float]) -> float | None:
    return statistics.median(v) if v else None


def league_rows(records: Sequence[LeagueRunRecord], *, robot: str | None = None) -> list[LeagueRow]:
    """The groups of ``records`` that have a judged result (``robot``: only that robot's), by robot, motion, model."""
    groups: dict[tuple[str, str, str], list[LeagueRunRecord]] = {}
    for r in records:
        if r.judged and (robot is None or r.robot == robot):
            groups.setdefault((r.robot, r.motion_name, f"{r.model}, {r.algorithm}"), []).append(r)
    rows = []
    for (rb, motion, model), runs in sorted(groups.items()):
        ok = [r for r in runs if r.success]
        checked = [r for r in runs if r.server_stands is not None]
        upright = [r for r in checked if r.server_stands and r.stands]  # after a fall the two replays part ways
        heights = [r.gap_height_mm for r in upright if r.gap_height_mm is not None]
        joints = [r.gap_joint_rad for r in upright if r.gap_joint_rad is not None]
        rows.append(
            LeagueRow(
                robot=rb,
                motion=motion,
                runs=len(runs),
                successes=len(ok),
                margin=_mean([r.margin for r in runs if r.margin is not None]),
                joint_err=_median([r.joint_error for r in runs if r.joint_error is not None]),
                torso_err=_median([r.torso_error for r in runs if r.torso_error is not None]),
                evals_to_success=_median(
                    [float(r.first_success_evals) for r in ok if r.first_success_evals is not None]
                ),
                seconds_to_success=_median([r.first_success_s for r in ok if r.first_success_s is not None]),
                baselines_passing=tuple(sorted({b for r in runs for b in r.baselines_passing})),
                verified=len(checked),
                server_stands=sum(bool(r.server_stands) for r in checked),
                server_agrees=sum(bool(r.server_agrees) for r in checked),
                gap_height_mm=max(heights) if heights else None,
                gap_joint_rad=max(joints) if joints else None,
                seeds=tuple(sorted(r.seed for r in runs)),
                model=model,
            )
        )
    return rows


def league_markdown(rows: Sequence[LeagueRow], problems: Sequence[str] = ()) -> list[str]:
    """The report's league section as markdown lines, a table per robot (empty when there is nothing to say)."""
    if not rows and not problems:
        return []
    lines = [
        "## League robots (RCSSServerMJ)",
        "",
        "League runs (`nao-workbench league optimize`), grouped by robot and motion. *success*: runs whose result passes",
        "the whole success test, margin included (stands through the hold and 2 s more, kept ratio <= 0.35, every leg",
        "joint moving > 20 deg keeps 65 % of its range, a lean keeps half; 96 % of 50 perturbed worlds); *joint* /",
        "*torso*: median errors of the nominal replay, rad^2; *to success*: median evaluations and wall time to the first",
        "success; *baselines*: stand-still, hold-frame-0, the fit and the captured motion judged by the same test, the",
        "ones that pass in any run (a result is only a result where none does); *server*: of the runs played on the real",
        "server (`league verify`), how many stand there and agree with our replay, and the largest gap (torso height,",
        "joint angle) among those that stand in both (after a fall the two replays part ways).",
        "",
    ]
    for robot in sorted({r.robot for r in rows}):
        lines += [
            f"### {robot}",
            "",
            "| motion | runs | success | margin | joint | torso | to success: evals / s | baselines passing |"
            " server: stands / agree (played) | gap: mm / rad | model |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in (r for r in rows if r.robot == robot):
            to = (
                "-"
                if r.evals_to_success is None
                else f"{r.evals_to_success:.0f} / {0 if r.seconds_to_success is None else r.seconds_to_success:.0f}"
            )
            server = "-" if not r.verified else f"{r.server_stands} / {r.server_agrees} ({r.verified})"
            gap = "-" if r.gap_height_mm is None else f"{r.gap_height_mm:.1f} / {r.gap_joint_rad or 0:.4f}"
            lines.append(
                f"| {r.motion} | {r.runs} | {r.successes}/{r.runs} | {'-' if r.margin is None else f'{100 * r.margin:.0f}%'}"
                f" | {'-' if r.joint_err is None else f'{r.joint_err:.4f}'}"
                f" | {'-' if r.torso_err is None else f'{r.torso_err:.4f}'} | {to}"
                f" | {', '.join(r.baselines_passing) or 'none'} | {server} | {gap} | {r.model} |"
            )
        total = [r for r in rows if r.robot == robot]
        lines += [
            "",
            f"{robot}: {sum(r.successes for r in total)} of {sum(r.runs for r in total)} runs pass, on "
            f"{len({r.motion for r in total if r.successes})} of {len({r.motion for r in total})} motions.",
            "",
        ]
    if problems:
        lines += ["Unreadable league run folders (skipped):", ""] + [f"- {p}" for p in problems] + [""]
    return lines
