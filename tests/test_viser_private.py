"""The private viser calls (workbench/viser_private.py) still exist and still do what the web app needs:
this fails when a viser release changes them (pyproject pins viser below 1.2)."""

from __future__ import annotations

from importlib.metadata import version

import pytest
import viser
from viser import _messages

from nao_workbench.workbench.viser_private import (
    TESTED_VISER,
    private_api_problems,
    run_javascript_everywhere,
    set_slider_marks,
    upload_handlers,
    widget_uuid,
)


@pytest.fixture(scope="module")
def server():
    s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield s
    s.stop()


def test_the_installed_viser_is_the_pinned_one():
    major_minor = tuple(int(x) for x in version("viser").split(".")[:2])
    assert major_minor == tuple(int(x) for x in TESTED_VISER.split(".")[:2]), version("viser")


def test_nothing_the_adapter_uses_is_missing(server):
    assert private_api_problems(server) == []


def test_slider_marks_change_after_the_slider_is_made(server):
    for make in (
        lambda: server.gui.add_slider("t", min=0.0, max=2.0, step=0.1, initial_value=0.0),
        lambda: server.gui.add_multi_slider("m", min=0.0, max=2.0, step=0.1, initial_value=(0.0, 1.0)),
    ):
        handle = make()
        set_slider_marks(handle, [(0.5, "hold"), (1.5, None)])
        assert handle._impl.props._marks == (_messages.GuiSliderMark(0.5, "hold"), _messages.GuiSliderMark(1.5, None))
        handle.remove()


def test_a_script_for_every_tab_is_queued_and_kept_for_new_tabs(server):
    before = len(server._websock_server._broadcast_buffer.message_from_id)
    run_javascript_everywhere(server, "window.__x = 1;")
    kept = list(server._websock_server._broadcast_buffer.message_from_id.values())
    assert len(kept) > before and any(
        isinstance(m, _messages.RunJavascriptMessage) and m.source == "window.__x = 1;" for m in kept
    )


def test_a_widget_uuid_is_the_id_its_creation_message_carries(server):
    """The id the row-click script finds the Run dropdown by (the page gives its input that id)."""
    a, b = server.gui.add_dropdown("a", options=("x", "y")), server.gui.add_dropdown("b", options=("x", "y"))
    ids = widget_uuid(a), widget_uuid(b)
    assert all(isinstance(i, str) and i for i in ids) and ids[0] != ids[1]
    kept = list(server._websock_server._broadcast_buffer.message_from_id.values())
    assert any(isinstance(m, _messages.GuiDropdownMessage) and m.uuid == ids[0] for m in kept)
    a.remove()
    b.remove()


def test_the_upload_handlers_can_be_wrapped(server):
    h = upload_handlers(server)
    assert h is not None and callable(h.start) and callable(h.part) and isinstance(h.states, dict)
    # viser's own handlers are registered under the two message types: unregistering them succeeds
    # (it raises for a handler that is not registered), and they go back for the other tests
    for message, handler in ((h.start_message, h.start), (h.part_message, h.part)):
        h.unregister(message, handler)
        h.register(message, handler)
    with pytest.raises(ValueError):
        h.unregister(h.start_message, lambda client, message: None)
