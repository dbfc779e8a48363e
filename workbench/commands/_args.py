"""Argument helpers shared by the commands: the source and run arguments of a run request
(:mod:`optim.request`, each argument derived from its one definition), the robot and the store."""

from __future__ import annotations

import argparse

from nao_workbench.mapping.source import SourceSpec
from nao_workbench.optim.request import (
    STORE_HELP,
    add_request_arguments,
    add_source_arguments,
    request_from_args,
    robot_argument,
)
from nao_workbench.optim.settings import RUN_SETTINGS
from nao_workbench.sim.pd_replay import BOOSTER_NAMES

__all__ = [
    "add_request_arguments",
    "any_robot_argument",
    "add_robot_argument",
    "add_source_arguments",
    "add_store_argument",
    "request_from_args",
    "source_spec",
]


def add_robot_argument(p: argparse.ArgumentParser, what: str) -> None:
    """``--robot NAME``: a robot profile (:mod:`sim.robots`), its choices and default from the ``robot`` run setting."""
    s = RUN_SETTINGS["robot"]
    p.add_argument(
        s.flag,
        default=s.default,
        choices=s.choices,
        help=f"{what}: {s.describe_range()} (default {s.default}, the paper's robot)",
    )


def any_robot_argument(text: str) -> str:
    """A ``--robot`` value that may also be a league robot: a Nao profile (``NAME[:VARIANT]``) or ``booster-t1`` /
    ``booster-k1``; argparse's error lists both kinds."""
    if text in BOOSTER_NAMES:
        return text
    try:
        return robot_argument(text)
    except argparse.ArgumentTypeError as e:
        raise argparse.ArgumentTypeError(f"{e} (or a league robot: {', '.join(BOOSTER_NAMES)})") from None


def add_store_argument(p: argparse.ArgumentParser) -> None:
    """``--store DIR``: the run store folder (one help text for every command)."""
    from pathlib import Path

    p.add_argument("--store", type=Path, default=None, help=STORE_HELP)


def source_spec(args: argparse.Namespace, positional: str = "source") -> SourceSpec:
    """The :class:`SourceSpec` of arguments added by :func:`add_source_arguments` (the method's ankles unless given)."""
    return request_from_args(args, positional).source_spec()
