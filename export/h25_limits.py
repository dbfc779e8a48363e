"""Joint ranges of the real NAO H25 V5 (NAOqi names and signs), the target of the NAOqi exports.

The table lives with the H25 robot profile in :mod:`sim.h25_joints` (nao-model.md §2.2); this
module keeps the exporters' names for it.
"""

from __future__ import annotations

from nao_workbench.sim.h25_joints import H25_V5_RANGES_DEG, h25_lower_limits, h25_upper_limits

__all__ = ["H25_V5_RANGES_DEG", "h25_lower_limits", "h25_upper_limits"]
