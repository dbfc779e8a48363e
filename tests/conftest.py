"""Shared test fixtures: where ``../shared`` lives, and small helpers."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("NAO_SHARED_DIR", REPO.parent / "shared"))
MOCAP = SHARED / "mocap"


@pytest.fixture(scope="session")
def mocap_dir() -> Path:
    """``../shared/mocap``: the real captures (never copied into the repo)."""
    if not MOCAP.is_dir():
        pytest.fail(f"real captures not found at {MOCAP}; put the shared folder beside the repo or set NAO_SHARED_DIR")
    return MOCAP
