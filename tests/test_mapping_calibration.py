"""Torso-target calibration: upright people of any proportions give roll and pitch targets near 0."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nao_workbench.mapping.retarget import MappingOptions, map_capture

# (file, a standing stretch, s): people whose skeletons differ (CMU neck above the shoulders,
# Kinect template neck at shoulder height, a Bandai actor standing ready, a CMU dancer)
STANDING = [
    ("cmu/05_14.bvh", 0.1, 0.6),
    ("cmu/10_05.bvh", 0.1, 0.6),
    ("cmu/143_35.bvh", 0.1, 1.0),
    ("bandai-namco/dataset-1_kick_normal_001.bvh", 0.1, 1.4),
    ("kinect-openni/2017-10-19-11-14-48.bvh", 1.0, 8.0),
]


@pytest.mark.parametrize("path,start,end", STANDING, ids=[s[0].split("/")[-1] for s in STANDING])
def test_upright_person_gives_level_torso_target(mocap_dir, path, start, end):
    cal = map_capture(mocap_dir / path, start=start, end=end)
    raw = map_capture(mocap_dir / path, start=start, end=end, options=MappingOptions(calibrate_torso=False))
    level = np.degrees(cal.torso.mean(axis=0))
    offset = np.degrees(raw.torso.mean(axis=0))
    assert np.all(np.abs(level) < 2.0), f"calibrated roll/pitch {level} deg"
    meta = cal.meta["mapping"]["torso_calibration"]
    assert meta["found"]
    # without it the same person gets a proportion-dependent offset (5-24 deg on these files)
    assert np.abs(offset).max() > 4.0, f"uncalibrated roll/pitch {offset} deg"


def test_calibration_keeps_leans(mocap_dir):
    """A lean away from the standing stance keeps its size: the kick's trunk tilt survives calibration."""
    f = "bandai-namco/dataset-1_kick_normal_001.bvh"
    cal = map_capture(mocap_dir / f, start=1.2, end=3.4)
    raw = map_capture(mocap_dir / f, start=1.2, end=3.4, options=MappingOptions(calibrate_torso=False))
    swing_cal = np.ptp(cal.torso[:, 0])
    swing_raw = np.ptp(raw.torso[:, 0])
    assert swing_cal > math.radians(15)
    assert swing_cal == pytest.approx(swing_raw, rel=0.15)
    some_offset = max(abs(np.degrees(raw.torso[:10].mean(axis=0))))
    assert some_offset > 5.0
