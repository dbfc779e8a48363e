"""Basis fits of the mapped leg traces of the real captures (paper §3.1), with stated RMSE bounds.

Sigmoid, N = 8, on paper-length segments (0.65-3 s), RMS over frames per leg joint, max over the
12 leg joints:
* CMU optical captures (arabesque, kick, knee raises, Macarena): <= 3 deg;
* Bandai Namco's high side kick (three kicks' worth of fast motion in 1.2 s): <= 12 deg;
* the Kinect recording (6 Hz low-pass): <= 25 deg; its HipYawPitch trace jitters by ~20 deg
  (the leg plane of a nearly straight noisy leg), which eight smooth basis functions do not
  follow, as intended.
A 20-parameter polynomial on the same segments stays well conditioned (condition number of the
design matrix < 1e8 on the normalised input) and fits at least as closely as the sigmoid.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from nao_workbench.mapping.retarget import map_capture
from nao_workbench.optim.basis import BasisSpec, TraceModel
from nao_workbench.sim.joints import LEG_JOINTS, joint_indices

SEGMENTS = {  # file: (start s, end s, low-pass Hz, sigmoid N=8 bound deg)
    "cmu/05_14.bvh": (3.9, 4.9, None, 3.0),
    "cmu/10_05.bvh": (2.35, 3.0, None, 3.0),
    "cmu/CMU_13_29.bvh": (23.5, 25.0, None, 3.0),
    "cmu/143_35.bvh": (2.0, 4.0, None, 3.0),
    "bandai-namco/dataset-1_kick_normal_001.bvh": (1.4, 2.6, None, 12.0),
    "kinect-openni/2017-10-19-11-14-48.bvh": (20.0, 23.0, 6.0, 25.0),
}
LEGS = joint_indices(LEG_JOINTS)


@pytest.mark.parametrize("rel", sorted(SEGMENTS))
def test_sigmoid_8_fits_the_mapped_leg_traces(mocap_dir, rel):
    start, end, smooth, bound = SEGMENTS[rel]
    motion = map_capture(mocap_dir / rel, start=start, end=end, smooth_hz=smooth)
    sig = TraceModel.fit(BasisSpec("sigmoid", 8), motion.angles)
    worst = math.degrees(sig.fit_rmse[LEGS].max())
    print(f"{rel}: sigmoid N=8 leg RMSE max {worst:.2f} deg, mean {math.degrees(sig.fit_rmse[LEGS].mean()):.2f} deg")
    assert worst <= bound
    poly = TraceModel.fit(BasisSpec("polynomial", 20), motion.angles)
    print(f"{rel}: polynomial N=20 condition number {poly.condition_number:.2e}")
    assert poly.condition_number < 1e8
    assert np.all(np.isfinite(poly.params))
    assert poly.fit_rmse[LEGS].max() <= sig.fit_rmse[LEGS].max() + 1e-9
