"""An oversized upload is refused before viser buffers any of it (the size check of the web app's upload)."""

from __future__ import annotations

import viser
from viser import _messages

from nao_workbench.workbench.app import build_app


def _handlers(server, cls):
    return server.gui._websock_interface._incoming_handlers[cls]


def test_an_upload_over_the_limit_is_refused_before_it_is_buffered(tmp_path):
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        app = build_app(server, store=tmp_path / "store", upload_limit=1000, load_initial=False, shadows=False)
        button = app.motion.upload._impl.uuid
        states = server.gui._current_file_upload_states
        (start,) = _handlers(server, _messages.FileTransferStartUpload)
        (part,) = _handlers(server, _messages.FileTransferPart)
        # declared 1 GB: no transfer is started, nothing is held, the page says why
        start(0, _messages.FileTransferStartUpload(button, "t1", "huge.bvh", "application/octet-stream", 1000, 10**9))
        assert "t1" not in states
        part(0, _messages.FileTransferPart(button, "t1", 0, b"x" * 1000))  # its parts are ignored
        assert "t1" not in states
        assert "huge.bvh: the file is" in app.state.message.text and "limited to" in app.state.message.text
        # declared small, sends more: dropped with what it had buffered
        start(0, _messages.FileTransferStartUpload(button, "t2", "liar.bvh", "application/octet-stream", 3, 600))
        assert "t2" in states
        part(0, _messages.FileTransferPart(button, "t2", 0, b"x" * 500))
        part(0, _messages.FileTransferPart(button, "t2", 1, b"x" * 500))
        assert "t2" not in states
        assert "liar.bvh: the file sent more than it declared" in app.state.message.text
        # within the limit: viser's own handling goes on
        start(0, _messages.FileTransferStartUpload(button, "t3", "ok.bvh", "application/octet-stream", 1, 10))
        assert "t3" in states
        app.close()
    finally:
        server.stop()
