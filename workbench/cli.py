"""The ``nao-workbench`` command line: one subcommand per module in :mod:`workbench.commands`.

Every subcommand module has ``add_parser(subparsers)`` and ``run(args) -> int``. User errors
(:class:`sim.errors.WorkbenchError`) print one line ``nao-workbench: error: ...`` and exit 2;
nothing prints a traceback for bad input.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from nao_workbench.sim.errors import WorkbenchError

COMMANDS: tuple[str, ...] = ("demo", "map", "export", "optimize", "runs", "grid", "report", "robustness", "serve")
"""Subcommand modules under :mod:`workbench.commands`, in help order."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="nao-workbench",
        description="Turn human motion captures into motions a simulated Nao replays without falling.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        module = importlib.import_module(f"nao_workbench.workbench.commands.{name}")
        sp = module.add_parser(sub)
        sp.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``nao-workbench``; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except WorkbenchError as e:
        print(f"nao-workbench: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("nao-workbench: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
