"""The few private viser calls the web app needs, in one place, checked against the pinned viser.

viser (pinned ``>=1.1.1,<1.2`` in ``pyproject.toml``) has no public way to change a slider's marks
after it is made, to run a script in every tab, to name the page element of a widget (a script that
drives a widget finds it by that id), or to look at an upload before it is buffered. The web app does
these four things only through this module; :func:`private_api_problems` lists what
is missing from the installed viser, and ``tests/test_viser_private.py`` fails when viser changes
any of them (a new viser then needs this module checked, not the panels).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from typing import Any

import viser
from viser import _gui_handles, _messages

__all__ = [
    "TESTED_VISER",
    "UploadHandlers",
    "private_api_problems",
    "run_javascript_everywhere",
    "set_slider_marks",
    "upload_handlers",
    "widget_uuid",
]

TESTED_VISER = "1.1.1"
"""The viser release these calls were written and tested against."""


def set_slider_marks(handle: Any, marks: Sequence[tuple[float, str | None]]) -> None:
    """Replace the marks under a slider or multi-slider (``(value, label)``; label None: a tick only).
    viser sets marks only when the slider is made; its ``_marks`` prop is synced to every tab."""
    handle._marks = tuple(_messages.GuiSliderMark(value=float(v), label=label) for v, label in marks)


def run_javascript_everywhere(server: viser.ViserServer, source: str) -> None:
    """Run ``source`` in every tab of ``server``, now and in tabs opened later (the message is kept in the
    scene state viser replays to a new tab)."""
    server._websock_server.queue_message(_messages.RunJavascriptMessage(source=source))


def widget_uuid(handle: Any) -> str:
    """The id viser gives a GUI widget: its messages carry it, and the page gives the widget's input (a
    dropdown's text box, a button) that ``id``."""
    return str(handle._impl.uuid)


@dataclass(frozen=True)
class UploadHandlers:
    """viser's own handlers of the two upload messages, and the state of the transfers in flight."""

    register: Callable[[type, Callable[[Any, Any], None]], None]
    unregister: Callable[[type, Callable[[Any, Any], None]], None]
    start: Callable[[Any, Any], None]
    part: Callable[[Any, Any], None]
    states: dict[str, dict[str, Any]]
    start_message: type = _messages.FileTransferStartUpload
    part_message: type = _messages.FileTransferPart


def upload_handlers(server: viser.ViserServer) -> UploadHandlers | None:
    """The upload handlers of ``server`` to wrap (None: this viser has none by these names)."""
    gui: Any = server.gui
    try:
        ws = gui._websock_interface
        return UploadHandlers(
            register=ws.register_handler,
            unregister=ws.unregister_handler,
            start=gui._handle_file_transfer_start,
            part=gui._handle_file_transfer_part,
            states=gui._current_file_upload_states,
        )
    except AttributeError:
        return None


def private_api_problems(server: viser.ViserServer | None = None) -> list[str]:
    """What this module relies on and the installed viser lacks (empty: all there). With ``server``,
    its instance attributes are checked too."""
    problems = []
    for cls, names in (
        (_messages.GuiSliderMark, {"value", "label"}),
        (_messages.RunJavascriptMessage, {"source"}),
        (_messages.FileTransferStartUpload, {"transfer_uuid", "filename", "size_bytes"}),
        (_messages.FileTransferPart, {"transfer_uuid", "content"}),
        (_gui_handles._GuiHandleState, {"uuid"}),
    ):
        have = {f.name for f in fields(cls)} if hasattr(cls, "__dataclass_fields__") else set()
        if not names <= have:
            problems.append(f"{cls.__module__}.{cls.__name__} lacks {sorted(names - have)}")
    if server is not None:
        if not hasattr(getattr(server, "_websock_server", None), "queue_message"):
            problems.append("ViserServer._websock_server.queue_message is gone")
        if upload_handlers(server) is None:
            problems.append("the GUI API's upload handlers (_handle_file_transfer_*, _websock_interface) are gone")
    return problems
