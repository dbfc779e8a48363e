"""The evidence behind the success test's thresholds (:mod:`optim.success`), printed as a Markdown table.

For whole-motion segments (the four of ``examples/paper-motions.toml`` plus three more with a moving
leg), sole-parallel mapping, replayed on the real Nao and on one whose torso is welded to the world
(:mod:`sim.welded`, it cannot fall): the captured motion, the same motion with the moving leg's
angles halved ("half height"), and the baselines (stand-still, hold-frame-0, the sigmoid N = 8
least-squares fit). Per replay: success, falls (motion + hold / + 2 s), kept ratio, the moving leg's
smallest hip/knee range ratio, the swing-lift ratio. Run: ``python bench/success_thresholds.py``.

History: the evidence of the first success test (2026-12-16, ``docs/success-thresholds.md``); the capture-following
criteria and their thresholds come from ``bench/verdict_thresholds.py``, the margin from ``bench/robust.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from nao_workbench.mapping.retarget import MappingOptions, map_capture  # noqa: E402
from nao_workbench.optim.basis import BasisSpec, TraceModel  # noqa: E402
from nao_workbench.optim.success import assess  # noqa: E402
from nao_workbench.sim.joints import LEG_JOINTS, joint_indices  # noqa: E402
from nao_workbench.sim.metrics import reference_features  # noqa: E402
from nao_workbench.sim.rollout import ReplayEngine  # noqa: E402
from nao_workbench.sim.welded import welded_torso_model  # noqa: E402

MOCAP = Path(__file__).resolve().parents[2] / "shared" / "mocap"
SEGMENTS = {
    "leg (CMU 13_29 22.9-24.75)": ("cmu/CMU_13_29.bvh", 22.9, 24.75),
    "kick (Bandai 1.2-3.4)": ("bandai-namco/dataset-1_kick_normal_001.bvh", 1.2, 3.4),
    "balance (CMU 05_14 4.0-5.3)": ("cmu/05_14.bvh", 4.0, 5.3),
    "side (CMU 13_29 4.4-6.4)": ("cmu/CMU_13_29.bvh", 4.4, 6.4),
    "kick (CMU 10_05 2.3-3.1)": ("cmu/10_05.bvh", 2.3, 3.1),
    "retire (CMU 05_14 2.3-3.4)": ("cmu/05_14.bvh", 2.3, 3.4),
    "side kick (Bandai 5.6-7.6)": ("bandai-namco/dataset-1_kick_normal_001.bvh", 5.6, 7.6),
}


def main() -> None:
    real, welded = ReplayEngine(), ReplayEngine(model=welded_torso_model())
    print("| segment | robot | replay | success | falls | +2 s | kept | min range | swing |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, (f, a, b) in SEGMENTS.items():
        m = map_capture(MOCAP / f, start=a, end=b, options=MappingOptions(sole_parallel=True))
        fit = TraceModel.fit(BasisSpec("sigmoid", 8), m.angles, LEG_JOINTS).traces()
        ref = reference_features(m)
        named = {"captured": m.angles}
        if ref.moving_leg:
            half = m.angles.copy()
            half[:, joint_indices([j for j in LEG_JOINTS if j[0] == ref.moving_leg[0].upper()])] *= 0.5
            named["half height"] = half
        for robot, eng in (("welded", welded), ("real", real)):
            for name, v in assess(m, named, engine=eng, fit=fit).verdicts.items():
                f_ = v.metrics.features
                prefix = "L" if ref.moving_leg == "left" else "R"
                rr = [
                    f_.range_ratio[prefix + j]
                    for j in ("HipPitch", "HipRoll", "KneePitch")
                    if prefix + j in f_.range_ratio
                ]
                print(
                    f"| {label} | {robot} | {name} | {'yes' if v.success else 'no'} | {'yes' if v.metrics.fallen else 'no'} |"
                    f" {'yes' if v.fallen_extended else 'no'} | {v.kept_ratio:.2f} | {min(rr) if rr else float('nan'):.2f} |"
                    f" {f_.swing_ratio:.2f} (of {100 * ref.swing_peak:.0f} cm) |"
                )


if __name__ == "__main__":
    main()
