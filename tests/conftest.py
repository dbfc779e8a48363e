"""Shared test fixtures: where ``../shared`` lives, small helpers, and the two test tiers.

Tiers: ``python -m pytest`` runs the fast tier (what a change is checked with while working: every
module, without the long optimisations, grids, fuzzing and the browser); ``python -m pytest --all``
runs everything (``.ci/run`` and the README's test command). A test is in the full tier only when it
is marked ``slow`` or ``browser`` (or its module is, by ``pytestmark``), so a new test is fast unless
it says otherwise.

Tests that read ``../shared/mocap`` (through the ``mocap_dir`` fixture or the ``needs_shared``
marker) skip with a message when it is absent, except under ``--all``, where a missing folder fails
them: CI never passes by skipping the real captures.
"""

from __future__ import annotations

import os
from importlib.metadata import PackageNotFoundError, files
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("NAO_SHARED_DIR", REPO.parent / "shared"))
MOCAP = SHARED / "mocap"


FULL_TIER_MARKERS = ("slow", "browser")
"""Markers that put a test in the full tier only."""


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--all",
        action="store_true",
        dest="all_tiers",
        help="run every test (the full tier: long optimisations, grids, fuzzing, the browser); default: the fast tier",
    )


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "needs_shared: reads ../shared/mocap (skips without it, fails under --all)")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if config.getoption("all_tiers"):
        return
    full = [it for it in items if any(it.get_closest_marker(m) for m in FULL_TIER_MARKERS)]
    if full:
        keep = [it for it in items if it not in set(full)]
        config.hook.pytest_deselected(items=full)
        items[:] = keep


def pytest_report_header(config: pytest.Config) -> str:
    if config.getoption("all_tiers"):
        return "test tier: all (--all)"
    return f"test tier: fast (tests marked {' or '.join(FULL_TIER_MARKERS)} deselected; --all runs everything)"


def require_shared(config: pytest.Config) -> Path:
    """``../shared/mocap``, or skip (fail under ``--all``) when it is absent."""
    if not MOCAP.is_dir():
        message = f"real captures not found at {MOCAP}; put the shared folder beside the repo or set NAO_SHARED_DIR"
        if config.getoption("all_tiers"):
            pytest.fail(message)
        pytest.skip(message)
    return MOCAP


@pytest.fixture(scope="session")
def mocap_dir(pytestconfig: pytest.Config) -> Path:
    """``../shared/mocap``: the real captures (never copied into the repo)."""
    return require_shared(pytestconfig)


@pytest.fixture
def leg_lift(mocap_dir: Path):
    """The paper's leg lift (the catalogue's ``leg``: CMU 13_29, 22.9-24.75 s), mapped as the command line maps it."""
    from nao_workbench.mapping.retarget import MappingOptions, map_capture

    return map_capture(
        mocap_dir / "cmu/CMU_13_29.bvh", start=22.9, end=24.75, options=MappingOptions(sole_parallel=True)
    )


@pytest.fixture(autouse=True)
def _needs_shared(request: pytest.FixtureRequest) -> None:
    if request.node.get_closest_marker("needs_shared"):
        require_shared(request.config)


def sports2d_demo_video() -> Path:
    """The sports2d wheel's ``Sports2D/Demo/demo.mp4`` (BSD-3-Clause, a real test video; never copied
    into the repo); the calling test is skipped when the wheel is not installed."""
    try:
        found = [f for f in files("sports2d") or [] if f.name == "demo.mp4"]
    except PackageNotFoundError:
        pytest.skip("sports2d (the test video) is not installed: pip install --no-deps sports2d==0.8.34")
    if not found:
        pytest.skip("sports2d has no Demo/demo.mp4")
    return Path(str(found[0].locate()))
