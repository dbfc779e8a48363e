"""The ``nao-workbench`` command line: one subcommand per module in :mod:`workbench.commands`.

Every subcommand module has ``add_parser(subparsers)`` and ``run(args) -> int``. User errors
(:class:`sim.errors.WorkbenchError`) print one line ``nao-workbench: error: ...`` and exit 2;
nothing prints a traceback for bad input. SIGTERM and SIGHUP (``kill``, systemd, ``docker stop``,
a closed terminal) act as Ctrl-C: ``optimize`` finishes the generation in flight and keeps its best.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from types import FrameType

from nao_workbench.sim.errors import WorkbenchError

# What signal.signal accepts and returns (typeshed's private signal._HANDLER).
SignalHandler = Callable[[int, FrameType | None], object] | int | signal.Handlers | None

COMMANDS: tuple[str, ...] = (
    "demo",
    "map",
    "export",
    "check",
    "optimize",
    "runs",
    "grid",
    "report",
    "robustness",
    "identify",
    "league",
    "serve",
)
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
    previous = _stop_signals_interrupt()
    try:
        return int(args._run(args) or 0)
    except WorkbenchError as e:
        print(f"nao-workbench: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("nao-workbench: interrupted", file=sys.stderr)
        return 130
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _stop_signals_interrupt() -> dict[int, SignalHandler]:
    """Make SIGTERM and SIGHUP raise KeyboardInterrupt in the main thread, as Ctrl-C does; returns the old handlers."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    previous: dict[int, SignalHandler] = {}
    for name in ("SIGTERM", "SIGHUP"):
        sig = getattr(signal, name, None)
        if sig is not None:
            previous[sig] = signal.signal(sig, signal.default_int_handler)
    return previous


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
