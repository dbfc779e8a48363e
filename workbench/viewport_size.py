"""The size of each tab's 3-D view in CSS pixels, as the page measures it.

viser reports a tab's view size in canvas pixels (``client.camera.image_width``): the screen's device pixel ratio
(2 on most laptops' screens) times viser's adaptive resolution, which drops to 0.75-0.875 of it while the page draws
slowly and comes back later. The control panel and the notifications cover CSS pixels, so a camera preset framed
from canvas pixels puts the robots under the panel on such a screen, and in a different place after the page slowed.

:class:`ViewportSizes` sends every tab (viser's ``RunJavascriptMessage``, kept for tabs that connect later) a few
lines of JavaScript that write the view's CSS width and height (``"1100x720"``, and the tab's own mark) into a hidden
text widget whenever the view changes size. The widget's update message carries the tab that sent it: the server
keeps the latest size per tab. viser 1.1.1 has no public way for a page to tell the server anything else; the script
finds the widget by viser's label (``label[for=<widget id>]``), which ``tests/test_workbench_compare_browser.py``
checks in a real page.
"""

from __future__ import annotations

import json
import re
import threading

import viser

from nao_workbench.workbench.viser_private import run_javascript_everywhere, widget_uuid

__all__ = ["VIEWPORT_LABEL", "ViewportSizes", "parse_size"]

VIEWPORT_LABEL = "view size"
"""The label of the hidden text widget the pages write their view size into."""

_SIZE = re.compile(r"^(\d{1,5})x(\d{1,5})(?: [0-9a-z]{1,16})?$")

_SCRIPT = """
(() => {
  const uuid = %(uuid)s, flag = "__naoWorkbenchViewport_" + uuid;
  if (window[flag]) return;
  window[flag] = true;
  const hiding = document.createElement("style");  // the widget's row (label and box) takes no room, even redrawn
  hiding.textContent = 'div:has(> .mantine-Flex-root label[for="' + uuid + '"]) { display: none !important; }';
  document.head.appendChild(hiding);
  const setValue = Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, "value").set;
  // a tab's own mark: a size another tab already wrote in the box would not change it, and React sends no change
  const mark = Math.random().toString(36).slice(2, 10);
  let last = "";
  const view = () => document.querySelector("canvas[data-engine]")
    || [...document.querySelectorAll("canvas")].sort((a, b) => b.clientWidth - a.clientWidth)[0];
  const report = () => {
    // viser labels the box by the widget's id (the box's own id is Mantine's)
    const label = document.querySelector('label[for="' + uuid + '"]');
    const row = label && label.closest(".mantine-Flex-root");
    const input = row && row.querySelector("input"), canvas = view();
    if (!input || !canvas || !canvas.clientWidth) return false;
    const size = Math.round(canvas.clientWidth) + "x" + Math.round(canvas.clientHeight) + " " + mark;
    if (size === last) return true;  // this tab's own last report (another tab's value may stand in the box)
    last = size;
    setValue.call(input, size);
    input.dispatchEvent(new Event("input", { bubbles: true }));  // the box's onChange: viser's update message
    return true;
  };
  const start = () => {
    if (!report()) { setTimeout(start, 200); return; }
    new ResizeObserver(report).observe(view());
  };
  start();
})();
"""


def parse_size(text: str) -> tuple[int, int] | None:
    """``"1100x720"`` or ``"1100x720 k3x9q2mw"`` (a tab's mark after the size) -> (1100, 720) CSS px; anything else
    (empty, malformed, zero) -> None."""
    m = _SIZE.match(str(text).strip())
    if m is None:
        return None
    w, h = int(m.group(1)), int(m.group(2))
    return (w, h) if w > 0 and h > 0 else None


class ViewportSizes:
    """The latest CSS size of each tab's view (see the module docstring)."""

    def __init__(self, server: viser.ViserServer) -> None:
        self._lock = threading.Lock()
        self._sizes: dict[int, tuple[int, int]] = {}
        self.widget = server.gui.add_text(VIEWPORT_LABEL, initial_value="", hint="written by the page: its view's size")
        self.widget.on_update(self._on_update)
        server.on_client_disconnect(self._forget)
        run_javascript_everywhere(server, _SCRIPT % {"uuid": json.dumps(widget_uuid(self.widget))})

    def _on_update(self, ev: viser.GuiEvent) -> None:
        size = parse_size(str(self.widget.value))
        if ev.client is None or size is None:
            return
        with self._lock:
            self._sizes[ev.client.client_id] = size

    def _forget(self, client: viser.ClientHandle) -> None:
        with self._lock:
            self._sizes.pop(client.client_id, None)

    def size(self, client: viser.ClientHandle) -> tuple[int, int] | None:
        """(width, height) CSS px of ``client``'s view, or None before its page has said."""
        with self._lock:
            return self._sizes.get(client.client_id)
