"""The catalogue on the league's robots (issue 24's table): ``league optimize`` with its defaults on every feasible
catalogue motion, per robot and seed, the baselines beside it, each result played on the real server.

For each robot (``booster-t1``, ``booster-k1``) and each entry of ``examples/catalogue.toml`` that ``bench/catalogue.py``
runs on the Nao (no flight, spin or walk), the capture is mapped to the robot (:func:`mapping.booster.map_to_booster`)
and stabilised as ``nao-workbench league optimize FILE --robot R --start S --end E --seed K`` does
(:func:`optim.league.run.run_league`: sigmoid 8, elitist CMA-ES, population 50, sigma0 0.06, 3000 evaluations x 8
worlds, 16 once a best passes nominally and fails the margin, ending at the first result that passes the whole success
test, margin included). The baselines (stand-still,
hold-frame-0, the fit, the captured motion) are judged by the same test, once per robot and motion. With
``--verify`` every result is played on the real RCSSServerMJ (:func:`optim.league.verify.verify_result`): stands or
falls there, and the gap to our replay.

Every finished run is appended to a JSON-lines file at once (``--out``, default
``docs/results/league-catalogue.jsonl``) and a second call skips what is there, so a stopped bench loses nothing.
Seeds are the outer loop, then robots, then motions. ``--table`` prints the markdown table of the file and stops.

Run: ``python bench/league_catalogue.py [--robots booster-t1,booster-k1] [--motions leg,squat] [--seeds 5]
[--first-seed 1] [--evals 3000] [--verify] [--runs DIR] [--out FILE] [--table]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.catalogue import NOT_RUN, _append, _commit, _rows, entries, load  # noqa: E402
from nao_workbench.mapping.booster import BoosterMotion, map_to_booster  # noqa: E402
from nao_workbench.mapping.retarget import load_segment  # noqa: E402
from nao_workbench.optim.league.problem import LeagueProblem  # noqa: E402
from nao_workbench.optim.league.run import LeagueRunCfg, run_league  # noqa: E402
from nao_workbench.optim.league.verdict import LEAGUE_BASELINES, baseline_commands, judge_commands  # noqa: E402
from nao_workbench.sim.contacts import motion_feasibility  # noqa: E402
from nao_workbench.sim.pd_replay import BOOSTER_NAMES, PDReplayEngine  # noqa: E402

OUT = ROOT / "docs" / "results" / "league-catalogue.jsonl"


def booster_motion(entry: dict, robot: str) -> BoosterMotion:
    """``entry``'s segment mapped to ``robot`` as ``league optimize`` maps it."""
    skeleton, calibration = load_segment(entry["file"], start=entry["start"], end=entry["end"])
    return map_to_booster(skeleton, robot, calibration=calibration)


def feasible(names: list[str] | None) -> list[dict]:
    """The catalogue entries the Nao's bench runs (no flight, spin or walk), in the file's order."""
    out = []
    for e in entries():
        if names is not None and e["name"] not in names:
            continue
        if set(motion_feasibility(load(e)).kinds) & set(NOT_RUN):
            continue
        out.append(e)
    return out


def bench(
    robots: list[str], names: list[str] | None, seeds: list[int], out: Path, evals: int, verify: bool, runs: Path
) -> None:
    cat = feasible(names)
    have = {(r["robot"], r["motion"], r.get("seed")) for r in _rows(out)}
    engines = {r: PDReplayEngine(r) for r in robots}
    commit = _commit()  # the code this process runs (a commit made while it runs is not it)
    print(f"{time.strftime('%Y-%m-%d %H:%M')}, {len(cat)} motions x {robots} -> {out}", flush=True)
    motions: dict[tuple[str, str], BoosterMotion] = {}
    for robot in robots:
        for e in cat:
            m = motions[robot, e["name"]] = booster_motion(e, robot)
            if (robot, e["name"], None) in have:
                continue
            problem = LeagueProblem(m, LeagueRunCfg().problem, engine=engines[robot])
            judged = judge_commands(problem, baseline_commands(problem))
            row = {
                "robot": robot,
                "motion": e["name"],
                "seed": None,
                "moving_leg": problem.features.moving_leg,
                "baselines": {k: judged[k].as_dict() for k in LEAGUE_BASELINES},
            }
            _append(out, row)
            passing = [k for k in LEAGUE_BASELINES if judged[k].success]
            print(f"{robot} {e['name']}: baselines passing: {passing or 'none'}", flush=True)
    for seed in seeds:
        for robot in robots:
            for e in cat:
                name = e["name"]
                if (robot, name, seed) in have:
                    continue
                folder = runs / f"{name}-{robot}-s{seed}"
                segment = {"path": str(e["file"]), "start": e["start"], "end": e["end"]}
                res = run_league(
                    motions[robot, name],
                    LeagueRunCfg(evals=evals, seed=seed),
                    out=folder,
                    engine=engines[robot],
                    source=segment,
                    name=name,
                )
                v = res.verdict.as_dict() if res.verdict is not None else {}
                row = {
                    "robot": robot,
                    "motion": name,
                    "seed": seed,
                    "success": bool(v.get("success")),
                    "stands": v.get("stands"),
                    "fall_time": v.get("fall_time"),
                    "margin": v.get("margin_share"),
                    "joint": v.get("joint_error"),
                    "torso": v.get("torso_error"),
                    "kept": v.get("kept_ratio"),
                    "kept_range": v.get("kept_range"),
                    "first_success": res.first_success,
                    "first_nominal_success": res.first_nominal_success,
                    "grown_at": res.grown_at,
                    "restarted_at": list(res.restarted_at),
                    "evals": res.evals,
                    "wall": res.wall_s,
                    "folder": str(folder),
                }
                if verify:
                    from nao_workbench.optim.league.verify import verify_result

                    report = verify_result(folder)
                    row["server"] = {
                        "stands": report["on_server"]["stands"],
                        "fall_time": report["on_server"]["fall_time"],
                        "joint": report["on_server"]["joint_error"],
                        "agree": report["agree"],
                        "gap": report["gap"]["episode"],
                    }
                row.update(date=time.strftime("%Y-%m-%d %H:%M"), commit=commit)
                _append(out, row)
                first = res.first_success
                t = "-" if first is None else f"{first['wall_s']:.0f} s / {first['evals']} evals"
                server = "" if "server" not in row else f"; server: {'stands' if row['server']['stands'] else 'FALLS'}"
                print(
                    f"  {robot} {name:14s} seed {seed}: success {'yes' if row['success'] else 'no '}"
                    f" margin {row['margin'] or 0:.0%}, joint {row['joint']:.4f}; first success {t};"
                    f" {res.evals} evals in {res.wall_s:.0f} s{server}",
                    flush=True,
                )


def table(out: Path) -> str:
    """The markdown table of ``out``: per robot and motion, over its seeds."""
    rows = _rows(out)
    base = {(r["robot"], r["motion"]): r["baselines"] for r in rows if r.get("seed") is None}
    runs: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        if r.get("seed") is not None:
            runs.setdefault((r["robot"], r["motion"]), []).append(r)
    lines = [
        "| robot | motion | seeds | success | margin (mean) | joint error (median, rad^2) | median time to first success"
        " | worlds grew | restarted | stands on the server | baselines passing |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for key in sorted(set(base) | set(runs)):
        rs = runs.get(key, [])
        ok = [r for r in rs if r["success"]]
        times = [r["first_success"]["wall_s"] for r in ok if r.get("first_success")]
        served = [r for r in rs if "server" in r]
        passing = [k for k, v in base.get(key, {}).items() if v["success"]]
        margin = f"{statistics.mean(r['margin'] or 0.0 for r in rs):.0%}" if rs else "-"
        joint = f"{statistics.median(r['joint'] for r in rs):.4f}" if rs else "-"
        first = f"{statistics.median(times):.0f} s" if times else "-"
        server = f"{sum(r['server']['stands'] for r in served)}/{len(served)}" if served else "-"
        done = f"{len(ok)}/{len(rs)}" if rs else "not run yet"
        # rows written before the league run grew its worlds and restarted have neither key
        grew = f"{sum(bool(r.get('grown_at')) for r in rs)}/{len(rs)}" if rs and "grown_at" in rs[0] else "-"
        again = f"{sum(bool(r.get('restarted_at')) for r in rs)}/{len(rs)}" if rs and "restarted_at" in rs[0] else "-"
        lines.append(
            f"| {key[0]} | {key[1]} | {len(rs)} | {done} | {margin} | {joint} | {first} | {grew} | {again} | {server}"
            f" | {', '.join(passing) or 'none'} |"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default=",".join(BOOSTER_NAMES))
    ap.add_argument("--motions", default=None, help="comma-separated names (default: every feasible entry)")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--evals", type=int, default=3000)
    ap.add_argument("--verify", action="store_true", help="play every result on the real RCSSServerMJ")
    ap.add_argument("--runs", type=Path, default=Path("league-runs"), help="folder of the run folders")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--table", action="store_true")
    args = ap.parse_args()
    if args.table:
        print(table(args.out))
        return
    robots = args.robots.split(",")
    bad = [r for r in robots if r not in BOOSTER_NAMES]
    if bad:
        ap.error(f"unknown robots {bad}; valid: {', '.join(BOOSTER_NAMES)}")
    bench(
        robots,
        args.motions.split(",") if args.motions else None,
        list(range(args.first_seed, args.first_seed + args.seeds)),
        args.out,
        args.evals,
        args.verify,
        args.runs,
    )


if __name__ == "__main__":
    main()
