"""The evidence behind the success test's capture-following thresholds (:mod:`optim.success`, issue 21 part 3).

Motions *outside* the catalogue (``examples/paper-tables.toml``), sole-parallel mapping, each replayed on the Nao whose
torso is welded to the captured pelvis's world path (:func:`sim.welded.capture_welded_engine`: balance is no issue, the
torso leans and moves as captured), commanded 80 ms ahead (the led capture), and its degraded versions
(:func:`optim.success.degraded_targets`). Per replay the figures each criterion judges: the smallest range ratio over
every leg joint moving > 20 deg, the smallest lift ratio (lifted phases of >= 5 cm), the largest unplanned lift and
slide of a planted foot (mm, beyond the captured pose's own), the lean ratio, torso error (rad^2), MPJPE (mm), kept ratio.
Run: ``python bench/verdict_thresholds.py [--catalogue]`` (``--catalogue``: the four catalogue motions instead).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from nao_workbench.mapping.retarget import MappingOptions, map_capture  # noqa: E402
from nao_workbench.optim.problem import led_angles  # noqa: E402
from nao_workbench.optim.success import SuccessCriteria, assess, capture_pelvis, degraded_targets  # noqa: E402
from nao_workbench.sim.model import AGENT_CYCLE  # noqa: E402
from nao_workbench.sim.robots import ROBOTS  # noqa: E402
from nao_workbench.sim.welded import capture_welded_engine  # noqa: E402

MOCAP = Path(__file__).resolve().parents[2] / "shared" / "mocap"
OUTSIDE = {
    "kick (CMU 10_05 1.8-3.3)": ("cmu/10_05.bvh", 1.8, 3.3),
    "retire (CMU 05_14 2.3-3.4)": ("cmu/05_14.bvh", 2.3, 3.4),
    "side kick (Bandai 5.6-7.6)": ("bandai-namco/dataset-1_kick_normal_001.bvh", 5.6, 7.6),
    "left knee (CMU 13_29 24.8-26.0)": ("cmu/CMU_13_29.bvh", 24.8, 26.0),
    "squat (CMU 13_29 32.0-35.0)": ("cmu/CMU_13_29.bvh", 32.0, 35.0),
    "windmill (CMU 13_29 16.0-19.0)": ("cmu/CMU_13_29.bvh", 16.0, 19.0),
    "macarena (CMU 143_35 2.0-5.0)": ("cmu/143_35.bvh", 2.0, 5.0),
    "kinect knee (NiTE 20.0-23.0)": ("kinect-openni/2017-10-19-11-14-48.bvh", 20.0, 23.0),
    "squat scoop (iClone 002_06 0.5-3.5)": ("cmu-iclone/002_06.bvh", 0.5, 3.5),
}
CATALOGUE = {
    "leg (CMU 13_29 22.9-24.75)": ("cmu/CMU_13_29.bvh", 22.9, 24.75),
    "kick (Bandai 1.2-3.4)": ("bandai-namco/dataset-1_kick_normal_001.bvh", 1.2, 3.4),
    "balance (CMU 05_14 4.0-5.3)": ("cmu/05_14.bvh", 4.0, 5.3),
    "side (CMU 13_29 4.4-6.4)": ("cmu/CMU_13_29.bvh", 4.4, 6.4),
}
NOMINAL = SuccessCriteria(margin_replays=0)


def figures(v) -> dict[str, float]:
    """The worst figure of each criterion family from a verdict's checks (smallest ratio, largest excess or error)."""
    out: dict[str, float] = {}
    for c in v.checks:
        fam = c.key.split(":")[0]
        if fam in ("range", "lift", "lean"):
            out[fam] = min(out.get(fam, float("inf")), c.value)
        elif fam in ("planted", "slide", "torso_error", "mpjpe", "kept_ratio"):
            out[fam] = max(out.get(fam, float("-inf")), c.value)
    return out


def main() -> None:
    segments = CATALOGUE if "--catalogue" in sys.argv else OUTSIDE
    lead = int(round(ROBOTS["simspark"].command_lead / AGENT_CYCLE))
    cols = ("range", "lift", "planted", "slide", "lean", "torso_error", "mpjpe", "kept_ratio")
    print("| segment | replay | success | " + " | ".join(cols) + " | failed |")
    print("|---|---|---|" + "---|" * len(cols) + "---|")
    for label, (f, a, b) in segments.items():
        try:
            m = map_capture(MOCAP / f, start=a, end=b, options=MappingOptions(sole_parallel=True))
        except Exception as e:  # a reader that does not take the file yet
            print(f"| {label} | - | cannot map: {e} |")
            continue
        pelvis = capture_pelvis(m)
        led = led_angles(m.angles, lead)
        engines = {
            False: capture_welded_engine(m, pelvis=pelvis),
            True: capture_welded_engine(m, pelvis=pelvis, upright=True),
        }
        runs = {"captured": (led, False), **degraded_targets(m, led)}
        for name, (targets, upright) in runs.items():
            v = assess(m, {name: targets}, engine=engines[upright], criteria=NOMINAL).verdicts[name]
            fig = figures(v)
            cells = [
                "-" if k not in fig else (f"{1000 * fig[k]:.0f}" if k in ("planted", "slide") else f"{fig[k]:.3g}")
                for k in cols
            ]
            failed = sorted({c.key.split(":")[0] for c in v.checks if not c.kept})
            print(
                f"| {label} | {name} | {'yes' if v.success else 'no'} | "
                + " | ".join(cells)
                + f" | {', '.join(failed)} |"
            )


if __name__ == "__main__":
    main()
