"""``nao-workbench league``: motions for the league's Booster T1 / K1, stabilised here and proven on RCSSServerMJ.

* ``league optimize CAPTURE --robot booster-t1|booster-k1 [--start S --end S] [--evals N --seed K --worlds K
  --grow-worlds K --restart-after G --full-budget --name NAME --store DIR --out DIR --force] [--json]``: map the capture to the robot (:func:`mapping.booster.map_to_booster`), stabilise it
  (:func:`optim.league.run.run_league`), write the run folder (by default in the run store's ``league/``, where
  ``runs`` and ``report`` find it); exit 0 on success, 1 if the result fails the test;
* ``league verify RESULT_DIR [--json]``: play the result on the real server, beside our replay
  (:func:`optim.league.verify.verify_result`); exit 0 when the server's robot stands, 1 when it falls;
* ``league export RESULT_DIR OUT [--force]``: the motion file and agent script (:func:`export.league.export_league`)
  that play the result's episode after the agent's 1 s ramp.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from nao_workbench.export.league import export_league, league_motion
from nao_workbench.mapping.booster import map_to_booster
from nao_workbench.mapping.retarget import load_segment
from nao_workbench.mapping.rigs import read_joint_map
from nao_workbench.mapping.source import is_motion_file
from nao_workbench.optim.league.episode import LeagueEpisodeCfg
from nao_workbench.optim.league.listing import default_run_name, league_dir
from nao_workbench.optim.league.problem import LeagueProblemCfg
from nao_workbench.optim.league.result import RESULT_JSON, problem_cfg_from_dict, read_result
from nao_workbench.optim.league.run import Generation, LeagueRunCfg, run_league
from nao_workbench.optim.league.verify import verify_result
from nao_workbench.optim.optimizers.base import OPTIMIZER_NAMES
from nao_workbench.optim.request import add_capture_arguments
from nao_workbench.optim.store import default_store_dir
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.pd_replay import BOOSTER_NAMES
from nao_workbench.workbench.commands._args import add_store_argument

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``league`` and its subcommands."""
    p = subparsers.add_parser(
        "league",
        help="motions for the league's Booster T1/K1: optimize a capture, verify on RCSSServerMJ, export",
        description="Stabilise a capture on the Booster T1 or K1 as RCSSServerMJ runs them, prove it on the real "
        "server, export it for a league agent.",
    )
    sub = p.add_subparsers(dest="league_command", metavar="SUBCOMMAND", required=True)
    o = sub.add_parser("optimize", help="stabilise a capture on a Booster robot; writes a run folder")
    add_capture_arguments(o, positional="capture", help="a capture file (BVH, CAD-60 text, CSV/NPZ positions)")
    o.add_argument("--robot", required=True, choices=BOOSTER_NAMES, help="the league robot")
    o.add_argument("--evals", type=int, default=3000, metavar="N", help="budget in evaluations (default 3000)")
    o.add_argument("--seed", type=int, default=1, metavar="K", help="seed of the search and its worlds (default 1)")
    o.add_argument("--worlds", type=int, default=8, metavar="K", help="replays per candidate: nominal + K-1 perturbed")
    o.add_argument(
        "--grow-worlds",
        type=int,
        default=LeagueRunCfg.grow_worlds,
        metavar="K",
        help="worlds per candidate once a best passes nominally and fails the margin (default %(default)s; 0: off)",
    )
    o.add_argument(
        "--restart-after",
        type=int,
        default=LeagueRunCfg.restart_after,
        metavar="G",
        help="restart from the capture after G generations whose best falls in every world (default %(default)s: off)",
    )
    o.add_argument("--popsize", type=int, default=50, help="candidates per generation (default 50)")
    o.add_argument("--sigma0", type=float, default=0.06, help="initial step size, rad (default 0.06)")
    o.add_argument("--algo", default="cmaes", choices=OPTIMIZER_NAMES, help="optimiser (default cmaes)")
    o.add_argument(
        "--full-budget",
        action="store_true",
        help="spend the whole budget (default: end at the first result that passes the success test, margin included)",
    )
    o.add_argument("--name", default=None, help="the motion's name in listings and reports (default: the file's stem)")
    add_store_argument(o)
    o.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="DIR",
        help="run folder (default: the store's league/NAME[-START-END]-ROBOT-sSEED, listed by 'runs' and 'report')",
    )
    o.add_argument("--force", action="store_true", help="replace a finished run in the run folder")
    o.add_argument("--json", action="store_true", help="print one JSON object instead of the summary")
    v = sub.add_parser("verify", help="play a result on the real RCSSServerMJ beside our replay")
    v.add_argument("result", type=Path, metavar="RESULT_DIR", help="a folder written by 'league optimize'")
    v.add_argument("--json", action="store_true", help="print the report as JSON")
    e = sub.add_parser("export", help="write the result as a league motion file and agent script")
    e.add_argument("result", type=Path, metavar="RESULT_DIR", help="a folder written by 'league optimize'")
    e.add_argument("output", type=Path, metavar="OUT", help="OUT.json and OUT_agent.py are written")
    e.add_argument("--force", action="store_true", help="overwrite existing files")
    return p


def _row(name: str, v: dict[str, Any]) -> str:
    margin = v.get("margin_share")
    fall = "stands" if v["stands"] else f"falls {v['fall_time']:+.2f} s"
    return (
        f"  {name:<12} {fall:<14} joint {v['joint_error']:.4f}  torso {v['torso_error']:.4f}  kept {v['kept_ratio']:.2f}"
        f"  margin {'-' if margin is None else f'{margin:.0%}'}  {'SUCCESS' if v['success'] else 'fail'}"
    )


def _optimize(args: argparse.Namespace) -> int:
    path = Path(args.capture)
    if not path.exists():
        raise WorkbenchError(f"{path}: no such file")
    if is_motion_file(path):
        raise WorkbenchError(f"{path}: a Nao motion file; 'league optimize' maps a capture file (BVH, CAD-60, CSV/NPZ)")
    name = args.name or path.stem
    out = args.out or league_dir(args.store or default_store_dir()) / default_run_name(
        name, args.robot, args.seed, args.start, args.end
    )
    if not args.force and (out / RESULT_JSON).exists():  # before the capture is read and mapped
        raise WorkbenchError(
            f"{out}: holds a league run already; give another --out or --name, or --force to replace it"
        )
    joint_map = read_joint_map(args.joint_map) if args.joint_map else None
    skeleton, calibration = load_segment(
        path, start=args.start, end=args.end, units=args.units, smooth_hz=args.smooth_hz, joint_map=joint_map
    )
    motion = map_to_booster(skeleton, args.robot, calibration=calibration)
    cfg = LeagueRunCfg(
        problem=LeagueProblemCfg(worlds=args.worlds),
        algorithm=args.algo,
        evals=args.evals,
        popsize=args.popsize,
        sigma0=args.sigma0,
        seed=args.seed,
        stop_at_success=not args.full_budget,
        grow_worlds=args.grow_worlds,
        restart_after=args.restart_after,
    )

    def progress(g: Generation) -> None:
        if not args.json:
            print(f"  {g.evals:>6} evals  best {g.best:.4f}  stood {g.stood:.0%}  {g.wall_s:.0f} s", file=sys.stderr)

    segment = {"path": str(path), "start": args.start, "end": args.end}
    result = run_league(motion, cfg, out=out, progress=progress, source=segment, name=name)
    meta = result.meta
    if args.json:
        print(json.dumps({"folder": str(out), **{k: meta[k] for k in meta if k not in ("history",)}}))
    else:
        first = result.first_success
        when = "none" if first is None else f"after {first['evals']} evals, {first['wall_s']:.0f} s"
        ended = " (ended there)" if result.ended_at_success else ""
        grew = "" if result.grown_at is None else f"; worlds grew to {args.grow_worlds} at {result.grown_at['evals']}"
        again = "".join(f"; restarted at {r['evals']}" for r in result.restarted_at)
        print(
            f"{out}: {motion.robot}, {result.evals} evals in {result.wall_s:.0f} s; first success: {when}{ended}"
            f"{grew}{again}"
        )
        print(_row("result", meta["verdict"]))
        for name, v in meta["baselines"].items():
            print(_row(name, v))
    return 0 if meta["verdict"]["success"] else 1


def _verify(args: argparse.Namespace) -> int:
    report = verify_result(args.result)
    if args.json:
        print(json.dumps(report))
    else:
        s, o, g = report["on_server"], report["our_replay"], report["gap"]["episode"]
        for name, v in (("server", s), ("our replay", o)):
            fall = "stands" if v["stands"] else f"falls at {v['fall_time']:+.2f} s"
            print(f"{name:<10} {fall:<18} joint error {v['joint_error']:.4f} rad^2  torso {v['torso_error']:.4f} rad^2")
        print(
            f"gap over {g['frames']} frames: torso height max {g['height_max_m'] * 1000:.1f} mm, "
            f"joints max {g['joint_max_rad']:.5f} rad; {'agree' if report['agree'] else 'DISAGREE'}"
        )
    return 0 if report["on_server"]["stands"] else 1


def _export(args: argparse.Namespace) -> int:
    meta, arrays = read_result(args.result)
    episode: LeagueEpisodeCfg = problem_cfg_from_dict(meta["cfg"]["problem"]).episode
    verdict = meta.get("verdict") or {}
    if not verdict.get("success"):
        print(f"nao-workbench: warning: {args.result} did not pass the success test", file=sys.stderr)
    q = episode.league_q(arrays["commands"], meta["robot"])
    motion = league_motion(
        meta["robot"],
        q,
        provenance={
            "result": str(args.result),
            "source": meta.get("segment"),
            "success": verdict.get("success"),
            "margin_share": verdict.get("margin_share"),
            "play_with": f"--ramp {episode.ramp_s:g} (q holds the settle, the motion, the hold and the fall check)",
        },
    )
    for p in export_league(motion, args.output, force=args.force):
        print(p)
    return 0


def run(args: argparse.Namespace) -> int:
    """Run ``league SUBCOMMAND``."""
    return {"optimize": _optimize, "verify": _verify, "export": _export}[args.league_command](args)
