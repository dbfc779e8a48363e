"""``nao-workbench optimize``: stabilise a motion in physics and store the run."""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from pathlib import Path

from nao_workbench.mapping.rigs import format_joint_match
from nao_workbench.mapping.source import load_source
from nao_workbench.optim.jobs import start_stored_run
from nao_workbench.optim.run import GenerationReport
from nao_workbench.optim.store import RunStore
from nao_workbench.optim.success import verdict_rows
from nao_workbench.optim.swing_legs import swing_legs
from nao_workbench.sim.contacts import feasibility_notes
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.workbench.commands._args import add_request_arguments, request_from_args


def add_parser(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> argparse.ArgumentParser:
    p = sub.add_parser("optimize", help="optimise the leg traces of a capture or motion until it stands")
    add_request_arguments(
        p, help="a capture (.bvh, .csv, .npz positions, CAD-60 .txt), a project motion (.npz) or demo:NAME"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the summary")
    return p


def _progress(g: GenerationReport, budget: int, t0: float, worlds: int | None = None) -> None:
    """One progress line; ``worlds``: the worlds each candidate is judged in once they grew (the best jumps there)."""
    frac = min(1.0, g.evaluations / budget)
    bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
    sys.stderr.write(
        f"\r[{bar}] gen {g.generation:4d}  evals {g.evaluations:6d}/{budget}  best {g.best:.4f}"
        f"  {'FALLS' if g.best_fallen else 'stands'}  {time.perf_counter() - t0:6.1f} s"
        + ("" if worlds is None else f"  in {worlds} worlds")
    )
    sys.stderr.flush()


def success_fields(assessment: dict | None) -> dict:
    """The ``--json`` fields of the success test: ``success``, ``fallen_extended``, ``kept_ratio``, the
    result's metrics and features, and the baselines (stand-still, hold-frame-0, fit) with the same figures."""
    if not assessment:
        return {"success": None}
    v = assessment["verdicts"]
    res = v["result"]
    return {
        "success": res["success"],
        "fallen_extended": res["fallen_extended"],
        "kept_ratio": res["kept_ratio"],
        "margin_share": res.get("margin_share"),
        "standing_share": res.get("standing_share"),
        "margin_replays": res.get("margin_replays", 0),
        "success_reasons": res["reasons"],
        "metrics": {k: x for k, x in res.items() if k not in ("success", "reasons")},
        "reference_features": assessment["reference"],
        "criteria": assessment["criteria"],
        "baselines": {k: x for k, x in v.items() if k != "result"},
        **(
            {
                "success": bool(assessment["servo_variants_success"]),
                "servo_variants": {
                    name: {
                        "success": x["success"],
                        "stands": not x["fallen_extended"],
                        "margin_share": x.get("margin_share"),
                        "reasons": x["reasons"],
                    }
                    for name, x in assessment["servo_variants"].items()
                },
            }
            if "servo_variants" in assessment
            else {}
        ),
    }


def success_lines(assessment: dict | None) -> list[str]:
    """Text lines: the result and each baseline with success, kept ratio, errors, MPJPE and features."""
    rows = verdict_rows(assessment)
    if not rows:
        return []

    def yn(v: bool) -> str:
        return "yes" if v else "no"

    out = [
        f"{'':14s} {'success':7s} {'falls':5s} {'+2 s':5s} {'kept':>5s} {'joint':>6s} {'torso':>6s} {'MPJPE':>6s}"
        f" {'range':>5s} {'swing':>5s} {'skating':>9s} {'pen.':>5s} {'margin':>6s}"
    ]
    for x in rows:
        out.append(
            f"{x['name']:14s} {yn(x['success']):7s} {yn(x['fallen']):5s} {yn(x['fallen_extended']):5s} {x['kept_ratio']:5.2f}"
            f" {x['joint_error']:6.3f} {x['torso_error']:6.3f} {x['mpjpe_mm']:4.0f}mm {x['min_range_ratio']:5.2f}"
            f" {x['swing_ratio']:5.2f} {x['skate_mm_s']:4.0f}mm/s {x['penetration_max_mm']:3.0f}mm"
            f" {'-' if x['margin_share'] is None else format(x['margin_share'], '6.0%')}"
        )
    if rows[0]["margin_replays"]:
        out.append(
            f"margin: the share of {rows[0]['margin_replays']} perturbed replays (real-robot sizes) that stand and"
            " keep the motion; success needs 96% (48 of 50: evidence of 9 in 10)"
        )
        if any(x["margin_share"] is None for x in rows[1:]):
            out.append("margin -: a baseline that already fails unperturbed is not replayed in the perturbed worlds")
    if rows[0]["reasons"]:
        out.append("not a success: " + "; ".join(rows[0]["reasons"]))
    for name, x in (assessment or {}).get("servo_variants", {}).items():  # a run on every servo variant
        margin = "-" if x.get("margin_share") is None else format(x["margin_share"], ".0%")
        out.append(
            f"on servos {name}: {'FALLS' if x['fallen_extended'] else 'stands'}, success {yn(x['success'])},"
            f" margin {margin}" + ("" if x["success"] else " (" + "; ".join(x["reasons"]) + ")")
        )
    if assessment and "servo_variants_success" in assessment:
        out.append(f"success on every servo variant: {yn(bool(assessment['servo_variants_success']))}")
    return out


def run(args: argparse.Namespace) -> int:
    request = request_from_args(args)
    config = request.config()  # a bad setting is an error before the capture is read
    spec = request.source_spec()
    motion = load_source(spec)
    mapped_for = (motion.meta.get("mapping") or {}).get("robot", "simspark")
    if mapped_for != request.mapping().robot:  # the mapping is the robot's, whatever its servo variant
        sys.stderr.write(f"note: {spec.source} was mapped to robot {mapped_for}; it is stabilised on {request.robot}\n")
    matched = format_joint_match(motion.meta.get("capture") or {})
    if matched and not args.json:
        print(matched)
    for line in feasibility_notes(motion):
        sys.stderr.write(line + "\n")
    if config.keep_moving_leg:
        sys.stderr.write(f"note: {swing_legs(motion).reason}\n")
    store = RunStore(None if request.store is None else Path(request.store))
    job = start_stored_run(store, motion, config)
    t0 = time.perf_counter()
    budget = job.run.budget
    done = threading.Event()
    box: dict = {}

    def on_done(res, err) -> None:
        box["res"], box["err"] = res, err
        done.set()

    def show(g: GenerationReport) -> None:
        _progress(g, budget, t0, config.grow_worlds if job.run.grown_at is not None else None)

    job.execute_in_thread(None if args.json else show, on_done)
    try:
        while not done.wait(0.2):
            pass
    except KeyboardInterrupt:  # Ctrl-C, SIGTERM or SIGHUP (workbench.cli)
        sys.stderr.write("\nstopping after this generation (the best so far is kept)...\n")
        job.run.stop()
        while True:
            try:
                done.wait()
                break
            except KeyboardInterrupt:  # already stopping: a second signal changes nothing
                continue
    if not args.json:
        sys.stderr.write("\n")
    if box.get("err") is not None:
        err = box["err"]
        if isinstance(err, WorkbenchError):
            raise err
        raise WorkbenchError(f"run {job.run_id} failed: {type(err).__name__}: {err}")
    res = box["res"]
    out = {
        "run_id": job.run_id,
        "evals": res.evaluations,
        "best_error": res.best_error,
        "torso_error": res.torso_error,
        "joint_error": res.joint_error,
        "fallen": res.fallen,
        "initial_error": res.initial_error,
        "initial_fallen": res.initial_fallen,
        "captured_error": res.captured_error,
        "captured_fallen": res.captured_fallen,
        "wall_s": res.wall_s,
        "sim_time_s": res.sim_time,
        "stopped": res.stopped,
        "ended_at_success": res.ended_at_success,
        "grown_at": res.grown_at,
        "restarted_at": list(res.restarted_at),
        "store": str(store.root),
        "method": config.method(),
        "robot": config.robot,
        "feedback": None if res.best_motion.feedback is None else res.best_motion.feedback.to_dict(),
        **success_fields(res.assessment),
    }
    if args.json:
        print(json.dumps(out))
    else:
        print(
            f"run {job.run_id}: {motion.name} on robot {config.robot}, {config.basis} N={config.num_params}, {config.variant()},"
            f" seed {config.seed}"
        )
        print(
            f"  captured motion replayed:  error {res.captured_error:.4f}  {'FALLS' if res.captured_fallen else 'stands'}"
        )
        print(
            f"  least-squares model:       error {res.initial_error:.4f}  {'FALLS' if res.initial_fallen else 'stands'}"
        )
        print(
            f"  best after {res.evaluations} evals: error {res.best_error:.4f} (torso {res.torso_error:.4f}, joint {res.joint_error:.4f})"
            f"  {'FALLS' if res.fallen else 'stands'}"
        )
        if res.best_motion.feedback is not None:  # a closed-loop result: the angles and the law it plays with
            print(f"  plays with {res.best_motion.feedback.describe()}; the baselines are judged with it too")
        for line in success_lines(res.assessment):
            print("  " + line)
        if res.grown_at is not None:
            print(
                f"  every candidate judged in {config.grow_worlds} worlds after {res.grown_at} evaluations (a best"
                " stood in its nominal replay and failed the margin)"
            )
        if res.restarted_at:
            at = ", ".join(str(e) for e in res.restarted_at)
            print(
                f"  the search started again from its start after {at} evaluations (its best still fell in every world"
                f" after {config.restart_after} generations)"
            )
        if res.ended_at_success:
            print(
                f"  ended at its first result that passes the success test ({res.evaluations} of {budget} evaluations;"
                " --full-budget spends them all)"
            )
        print(f"  {res.wall_s:.1f} s wall, {res.sim_time / 3600:.2f} h simulated; stored in {store.root}")
    return 0
