"""Servo variants: does a motion stabilised on the H25 stand on each servo model, and does a run on all of them at once?

On the catalogue's whole motions (``examples/paper-tables.toml``, the motions of ``examples/paper-motions.toml``,
whose joint ranges ``nao-h25`` has; the kick spins 364 deg on its feet, which :func:`sim.contacts.feasibility_notes`
says since 2026-12-20), mapped to ``nao-h25``:

* ``plain``: the CLI defaults on ``--robot nao-h25`` (method ``ours``: 8 worlds per candidate; sigmoid N = 8,
  CMA-ES, population 50, sigma0 0.06, each motion's catalogue budget), i.e. stabilised on the ``derived``
  servos only;
* ``all``: the same with ``all_servo_variants`` (``--all-servo-variants``): every candidate replayed on every
  servo variant of the H25 (``derived``, ``hulks``), the 8 worlds on each, 16 replays in one batched call, the
  fitness the mean + the fall-rate charge over all 16;

then each result judged by the success test on each variant (the margin test's 50 perturbed worlds on that
variant included): **stands** = no fall through settle, motion, hold and 2 s more (the nominal replay);
**success** = the whole test, margin included. Beside them the baselines (stand-still, hold-frame-0, the
least-squares fit, the captured motion) under the same test on each variant.

Run: ``nice -n 19 python bench/servo_variants.py --kinds plain,all --seeds 1-5 --log runs.jsonl``; every
run appends one JSON line to ``--log`` (a later call with the same log skips what is there and adds to it),
``--table-only`` prints the tables of a log, ``--out FILE.md`` writes them.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from nao_workbench.optim.experiments.grid import load_grid, load_motions  # noqa: E402
from nao_workbench.optim.methods import get_method  # noqa: E402
from nao_workbench.optim.run import OptimizationRun, RunConfig  # noqa: E402
from nao_workbench.optim.success import assess  # noqa: E402
from nao_workbench.sim.robots import servo_variant_names  # noqa: E402
from nao_workbench.sim.rollout import ReplayEngine  # noqa: E402

CATALOGUE = Path(__file__).resolve().parents[1] / "examples" / "paper-tables.toml"
ROBOT = "nao-h25"
VARIANTS = tuple(f"{ROBOT}:{v}" for v in servo_variant_names(ROBOT))
BASELINES = ("stand_still", "hold_frame0", "fit", "captured")
KIND_TEXT = {"plain": "stabilised on derived (CLI defaults)", "all": "stabilised on all variants at once"}


def _load() -> str:
    a, b, c = os.getloadavg()
    return f"{a:.1f} / {b:.1f} / {c:.1f}"


def _seeds(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-", 1)
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def _verdict(v) -> dict:
    return {
        "stands": not v.fallen_extended,
        "success": bool(v.success),
        "margin": v.margin_share,
        "standing_share": v.standing_share,
        "kept_ratio": float(v.kept_ratio),
        "reasons": list(v.reasons),
    }


def read_log(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def run_once(name, motion, kind, seed, budget, engines) -> dict:
    method = get_method("ours")
    cfg = RunConfig(
        robot=ROBOT,
        budget_evals=budget,
        seed=seed,
        stop_at_success=False,  # the protocol of docs/results/servo-variants.md: the whole budget
        **method.run_fields(),
        **({"all_servo_variants": True} if kind == "all" else {}),
    )
    t0 = time.perf_counter()
    run = OptimizationRun(motion, cfg, engine=engines[VARIANTS[0]])
    res = run.run()
    wall = time.perf_counter() - t0
    fit = run.problem.model.traces()
    on = {}
    for variant in VARIANTS:
        a = assess(
            motion,
            {"result": res.best_motion.angles},
            engine=engines[variant],
            fit=fit,
            joints=cfg.joints,
            margin_for=("result",),
        )
        on[variant] = _verdict(a.verdicts["result"])
    return {
        "type": "run",
        "motion": name,
        "kind": kind,
        "seed": seed,
        "evals": res.evaluations,
        "wall": wall,
        "replays_per_candidate": run.problem.replays,
        "on": on,
        "run_success": res.success,
        "stored_variants": sorted((res.assessment or {}).get("servo_variants", {})),
    }


def baselines(name, motion, engines) -> dict:
    cfg = RunConfig(robot=ROBOT, budget_evals=50, seed=1)
    fit = OptimizationRun(motion, cfg, engine=engines[VARIANTS[0]]).problem.model.traces()
    on = {}
    for variant in VARIANTS:
        a = assess(motion, {"captured": motion.angles}, engine=engines[variant], fit=fit, joints=cfg.joints)
        on[variant] = {b: _verdict(a.verdicts[b]) for b in BASELINES}
    return {"type": "baselines", "motion": name, "on": on}


def _share(rows: list[dict], test) -> str:
    return f"{sum(bool(test(r)) for r in rows)}/{len(rows)}"


def tables(log: list[dict]) -> str:
    runs = [r for r in log if r["type"] == "run"]
    base = {r["motion"]: r for r in log if r["type"] == "baselines"}
    motions = list(dict.fromkeys([r["motion"] for r in log]))
    short = [v.split(":", 1)[1] for v in VARIANTS]
    head = (
        "| motion | run | runs (seeds) | "
        + " | ".join(f"stands on {s}" for s in short)
        + " | "
        + " | ".join(f"success on {s} (margin)" for s in short)
        + " | stands on both | **success on both** |"
        + " mean margin "
        + " / ".join(short)
        + " | evals, wall per run |"
    )
    out = [head, "|" + "---|" * (head.count("|") - 1)]
    for kind in ("plain", "all"):
        for m in motions + ["all motions"]:
            rs = [r for r in runs if r["kind"] == kind and (m == "all motions" or r["motion"] == m)]
            if not rs:
                continue
            seeds = ",".join(str(r["seed"]) for r in rs) if m != "all motions" else f"{len(rs)} runs"
            cells = [_share(rs, lambda r, v=v: r["on"][v]["stands"]) for v in VARIANTS]
            cells += [_share(rs, lambda r, v=v: r["on"][v]["success"]) for v in VARIANTS]
            cells.append(_share(rs, lambda r: all(r["on"][v]["stands"] for v in VARIANTS)))
            cells.append("**" + _share(rs, lambda r: all(r["on"][v]["success"] for v in VARIANTS)) + "**")
            cells.append(" / ".join(f"{sum(r['on'][v]['margin'] or 0 for r in rs) / len(rs):.0%}" for v in VARIANTS))
            cells.append(f"{sum(r['evals'] for r in rs) / len(rs):.0f}, {sum(r['wall'] for r in rs) / len(rs):.0f} s")
            out.append(f"| {m} | {kind} | {seeds} | " + " | ".join(cells) + " |")
    out += [
        "",
        "Baselines under the same test on each variant: stands / success (margin share).",
        "",
        "| motion | servos | " + " | ".join(BASELINES) + " |",
        "|---|---|" + "---|" * len(BASELINES),
    ]
    for m in motions:
        if m not in base:
            continue
        for v in VARIANTS:
            b = base[m]["on"][v]
            out.append(
                f"| {m} | {v.split(':', 1)[1]} | "
                + " | ".join(
                    f"{'yes' if b[k]['stands'] else 'no'} / {'yes' if b[k]['success'] else 'no'} ({(b[k]['margin'] or 0):.0%})"
                    for k in BASELINES
                )
                + " |"
            )
    out += ["", "Per run:", "", "```"]
    for r in runs:
        parts = [
            f"{r['motion']:8s} {r['kind']:5s} seed {r['seed']}: {r['evals']} evals, {r['replays_per_candidate']} replays"
            f" per candidate, {r['wall']:.0f} s"
        ]
        for v in VARIANTS:
            x = r["on"][v]
            why = "" if x["success"] else f" ({'; '.join(x['reasons'])})"
            parts.append(
                f"on {v.split(':', 1)[1]}: {'stands' if x['stands'] else 'FALLS'},"
                f" {'success' if x['success'] else 'no success'}, margin {(x['margin'] or 0):.0%},"
                f" kept ratio {x['kept_ratio']:.2f}{why}"
            )
        out.append(" | ".join(parts))
    out.append("```")
    return "\n".join(out) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--motions", default="leg,kick,balance,side")
    ap.add_argument("--seeds", default="1-5", help="e.g. 1-5 or 1,3")
    ap.add_argument("--kinds", default="plain,all", help="plain (stabilised on derived), all (on all variants at once)")
    ap.add_argument("--log", type=Path, default=Path("servo-variants.jsonl"), help="JSON lines, one per run (appended)")
    ap.add_argument("--table-only", action="store_true", help="print the tables of --log and stop")
    ap.add_argument("--no-baselines", action="store_true", help="leave the baselines out (another call's log has them)")
    ap.add_argument("--merge", type=Path, action="append", default=[], help="also read these logs for the tables")
    ap.add_argument("--out", type=Path, default=None, help="also write the tables as Markdown here")
    args = ap.parse_args()
    if not args.table_only:
        names = args.motions.split(",")
        spec = load_grid(CATALOGUE)
        motions = {
            e.name: (m, e.evals or spec.budget_evals or 3000)
            for e, m, _ in load_motions(spec, method="ours", robot=ROBOT)
            if e.name in names
        }
        engines = {v: ReplayEngine(robot=v) for v in VARIANTS}
        print(
            f"{dt.datetime.now(dt.UTC):%Y-%m-%d %H:%M} UTC, {os.cpu_count()} cores, load {_load()}; kinds {args.kinds},"
            f" seeds {args.seeds}, motions {args.motions}",
            flush=True,
        )
        for seed in _seeds(args.seeds):
            for name in names:
                motion, budget = motions[name]
                for kind in args.kinds.split(","):
                    log = read_log(args.log)
                    if not args.no_baselines and not any(r["type"] == "baselines" and r["motion"] == name for r in log):
                        b = baselines(name, motion, engines)
                        with args.log.open("a") as f:
                            f.write(json.dumps(b) + "\n")
                        print(
                            f"{name}: baselines "
                            + "; ".join(
                                f"{v}: "
                                + ", ".join(
                                    f"{k} {'stands' if x['stands'] else 'falls'}/{'yes' if x['success'] else 'no'}"
                                    for k, x in b["on"][v].items()
                                )
                                for v in VARIANTS
                            ),
                            flush=True,
                        )
                    if any(
                        r["type"] == "run" and (r["motion"], r["kind"], r["seed"]) == (name, kind, seed) for r in log
                    ):
                        continue
                    r = run_once(name, motion, kind, seed, budget, engines)
                    with args.log.open("a") as f:
                        f.write(json.dumps(r) + "\n")
                    print(
                        f"{dt.datetime.now(dt.UTC):%H:%M} {name} {kind} seed {seed}: {r['evals']} evals {r['wall']:.0f} s | "
                        + " | ".join(
                            f"{v}: {'stands' if x['stands'] else 'FALLS'}, {'success' if x['success'] else 'no'}"
                            f" (margin {(x['margin'] or 0):.0%})"
                            for v, x in r["on"].items()
                        )
                        + f" | load {_load()}",
                        flush=True,
                    )
    text = tables(read_log(args.log) + [r for m in args.merge for r in read_log(m)])
    print("\n" + text, flush=True)
    if args.out is not None:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
