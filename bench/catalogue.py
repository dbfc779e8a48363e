"""The catalogue table (issue 21 part 6): the command line's defaults on every motion of ``examples/catalogue.toml``.

For each entry, what the robot cannot do of it (:func:`sim.contacts.motion_feasibility`). Entries with flight, a spin
or a walk are reported, not run (such a result is never a plain success, or the robot pivots on a foot). The others
(joint limits included: their pose is clamped where the capture leaves the robot's range, and the verdict judges the
clamped trace) run as ``nao-workbench optimize FILE --start S --end E --seed K`` would (:class:`optim.request.RunRequest`:
ours, sigmoid 8, CMA-ES, population 50, sigma0 0.06, 3000 evaluations), each stopped at its first result that passes the
whole success test, margin included (``bench/robust.py``'s protocol: the time to success includes the test's own
replays), then checked in 100 other perturbed worlds. The baselines (captured, stand-still, hold-frame-0, the fit; the
same test) come first, once per motion.

Every finished run is appended to a JSON-lines file at once (``--out``), and a second call skips the runs already there,
so a stopped bench loses nothing and goes on where it stopped. Seeds are the outer loop: an interrupted bench has
every motion's first seeds.

Run: ``python bench/catalogue.py [--motions a,b] [--seeds 5] [--method ours] [--out FILE]``; the default ``--out`` is
``docs/results/catalogue-METHOD.jsonl``, one file per method, so a resumed bench never takes another method's runs for
its own (a row names the method as it was called when it ran: ``docs/results/catalogue.md`` says which is which);
``python bench/catalogue.py --table [--method M]`` prints the markdown table of that file (``docs/results/catalogue.md``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.robust import baselines, run_once  # noqa: E402
from nao_workbench.mapping.source import load_source  # noqa: E402
from nao_workbench.optim.methods import DEFAULT_METHOD, get_method  # noqa: E402
from nao_workbench.optim.request import RunRequest  # noqa: E402
from nao_workbench.sim.contacts import motion_feasibility  # noqa: E402
from nao_workbench.sim.motion import Motion  # noqa: E402
from nao_workbench.sim.perturb import PerturbedReplayEngine  # noqa: E402

CATALOGUE = ROOT / "examples" / "catalogue.toml"
NOT_RUN = ("flight", "spin", "walk")
"""Feasibility kinds whose entries are reported and not run."""


def entries(path: Path = CATALOGUE) -> list[dict]:
    """The catalogue's ``[[motions]]`` tables, paths resolved against the file's folder."""
    out = tomllib.loads(path.read_text())["motions"]
    for e in out:
        e["file"] = (path.parent / e["path"]).resolve()
    return out


def request(entry: dict, seed: int = 1, method: str = DEFAULT_METHOD) -> RunRequest:
    """The command line's request for ``entry`` (``optimize FILE --start S --end E --seed K [--method M]``)."""
    return RunRequest(str(entry["file"]), start=entry["start"], end=entry["end"], seed=seed, method=method)


def load(entry: dict) -> Motion:
    """``entry`` mapped as the command line maps it."""
    m = load_source(request(entry).source_spec())
    return m.with_angles(m.angles, name=entry["name"])


def _commit() -> str:
    """The checkout's commit (``+`` when its tracked files differ), or ``""`` outside git."""
    try:
        head = subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], check=False, capture_output=True, text=True
        )
        dirty = subprocess.run(
            ["git", "-C", str(ROOT), "diff", "--quiet", "HEAD"], check=False, capture_output=True
        ).returncode
    except OSError:
        return ""
    return head.stdout.strip() + ("+" if dirty else "")


def _append(path: Path, row: dict) -> None:
    """One JSON line appended and flushed to disk (a stopped bench keeps every finished run)."""
    with open(path, "a", encoding="utf-8") as f:
        f.write(json.dumps(row) + "\n")
        f.flush()
        os.fsync(f.fileno())


def _rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue  # a line cut by a kill mid-write: that run is run again
    return out


def bench(names: list[str] | None, seeds: list[int], out: Path, method: str = DEFAULT_METHOD) -> None:
    cat = [e for e in entries() if names is None or e["name"] in names]
    done = _rows(out)
    have = {(r["motion"], r.get("seed")) for r in done}
    engine = PerturbedReplayEngine()
    print(
        f"{time.strftime('%Y-%m-%d %H:%M')}, {engine.workers} worker threads, {len(cat)} motions -> {out}", flush=True
    )
    motions: dict[str, Motion] = {}
    for e in cat:
        m = load(e)
        f = motion_feasibility(m)
        if (e["name"], None) not in have:
            row = {"motion": e["name"], "seed": None, "cannot": list(f.kinds), "problems": list(f.problems)}
            row["segment"] = None if f.segment is None else [round(x, 2) for x in f.segment]
            if not set(f.kinds) & set(NOT_RUN):
                row["baselines"] = {k: list(v) for k, v in baselines(m, engine, method).items()}
            _append(out, row)
            print(
                f"{e['name']}: cannot {list(f.kinds) or '-'}; baselines {row.get('baselines', 'not run')}", flush=True
            )
        if not set(f.kinds) & set(NOT_RUN):
            motions[e["name"]] = m
    for seed in seeds:
        for e in cat:
            name = e["name"]
            if name not in motions or (name, seed) in have:
                continue
            config = request(e, seed, method).config()
            r = run_once(motions[name], method, seed, 0, engine, config=config)
            r.update(motion=name, date=time.strftime("%Y-%m-%d %H:%M"), commit=_commit())
            _append(out, r)
            t = "-" if r["t"] is None else f"{r['t']:.1f} s / {r['evals']} evals"
            t += "" if r.get("grown_at") is None else f" (worlds grew after {r['grown_at']} evals)"
            t += "" if not r.get("restarted_at") else f" (restarted after {r['restarted_at']} evals)"
            print(
                f"  {name:14s} seed {seed}: success {'yes' if r['success'] else 'no '} margin {r['margin']:.0%},"
                f" 100 other worlds: pass {r['held_pass']:.0%} stand {r['held_stand']:.0%}; first success {t};"
                f" {r['final_evals']} evals in {r['wall']:.1f} s{'' if r['success'] else ' - ' + '; '.join(r['reasons'])}",
                flush=True,
            )


def table(out: Path) -> None:
    rows = _rows(out)
    info = {r["motion"]: r for r in rows if r.get("seed") is None}
    runs: dict[str, list[dict]] = {}
    for r in rows:
        if r.get("seed") is not None:
            runs.setdefault(r["motion"], []).append(r)
    print(
        "| motion | cannot | runs | success | margin (mean) | 100 other worlds: pass / stand (mean) |"
        " successes: least stand in 100 other worlds | median time to first success | worlds grew | restarted |"
        " baselines passing |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for e in entries():
        name = e["name"]
        i = info.get(name, {})
        cannot = ", ".join(i.get("cannot", e["cannot"])) or "-"
        rs = sorted(runs.get(name, []), key=lambda r: r["seed"])
        base = i.get("baselines")
        passing = "-" if base is None else (", ".join(k for k, (s, _m) in base.items() if s) or "none")
        if not rs:
            why = "not run (" + cannot + ")" if set(i.get("cannot", e["cannot"])) & set(NOT_RUN) else "not run yet"
            print(f"| {name} | {cannot} | 0 | {why} | | | | | | | {passing} |")
            continue
        wins = [r for r in rs if r["success"]]
        times = [r["t"] for r in wins if r["t"] is not None]
        med = f"{statistics.median(times):.0f} s" if times else "-"
        held = f"{statistics.mean(r['held_pass'] for r in rs):.0%} / {statistics.mean(r['held_stand'] for r in rs):.0%}"
        # runs whose worlds grew (RunConfig.grow_worlds); "-": rows from before the setting
        grew = f"{sum(r['grown_at'] is not None for r in rs)}/{len(rs)}" if all("grown_at" in r for r in rs) else "-"
        # runs that restarted (RunConfig.restart_after); a carried row is a run checked to be the same without them
        known = all("restarted_at" in r or "carried" in r for r in rs)
        restarted = f"{sum(bool(r.get('restarted_at')) for r in rs)}/{len(rs)}" if known else "-"
        print(
            f"| {name} | {cannot} | {len(rs)} (seeds {','.join(str(r['seed']) for r in rs)}) | {len(wins)}/{len(rs)} |"
            f" {statistics.mean(r['margin'] for r in rs):.0%} | {held} |"
            f" {format(min(r['held_stand'] for r in wins), '.0%') if wins else '-'} | {med} | {grew} | {restarted} | {passing} |"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--motions", default=None, help="comma-separated names (default: every entry)")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--method", default=DEFAULT_METHOD, help="the run's method (default: the command line's)")
    ap.add_argument("--out", type=Path, default=None, help="default: docs/results/catalogue-METHOD.jsonl")
    ap.add_argument("--table", action="store_true", help="print the table of --out and stop")
    args = ap.parse_args()
    get_method(args.method)  # an unknown method is an error listing the valid ones
    if args.out is None:
        args.out = ROOT / "docs" / "results" / f"catalogue-{args.method}.jsonl"
    if args.table:
        table(args.out)
        return
    names = None if args.motions is None else args.motions.split(",")
    bench(names, list(range(args.first_seed, args.first_seed + args.seeds)), args.out, args.method)


if __name__ == "__main__":
    main()
