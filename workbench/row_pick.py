"""A click on a row of the run browser picks that run, through the Run dropdown, as a pick in it would.

The run browser is an HTML table (``gui.add_html``), and viser 1.1.1 sends no clicks from HTML to the
server. So :func:`pick_by_row_click` sends the page a few lines of JavaScript (viser's
``RunJavascriptMessage``, kept for every tab that connects later) that, on a click inside a row with
``data-run="<id>"``, open the Run dropdown (a Mantine ``Select`` whose text box has the widget's id) and
click its option of that id. The dropdown's own ``onChange`` then sends viser's update message: the server
hears the same message as from a pick in the list, and every tab shows the selection. The list opens
only for that moment (hidden meanwhile) and the dropdown is left without the focus, so the page's keys
(S, F, N, Space) work after a row click. A row whose run the dropdown does not list does nothing.
"""

from __future__ import annotations

import json

import viser

from nao_workbench.workbench.viser_private import run_javascript_everywhere, widget_uuid

__all__ = ["ROW_ATTRIBUTE", "PICK_WAIT_MS", "pick_by_row_click"]

ROW_ATTRIBUTE = "data-run"
"""The attribute of a table row (``<tr>``) that holds the dropdown value the row stands for."""

PICK_WAIT_MS = 5000
"""ms: longest wait for the opened dropdown's list to show the row's option (a slow page draws late)."""

_SCRIPT = """
(() => {
  const dropdown = %(uuid)s, attribute = %(attribute)s, waitMs = %(wait)d;
  const flag = "__naoWorkbenchRowPick_" + dropdown;
  if (window[flag]) return;
  window[flag] = true;
  const hiding = document.createElement("style");
  hiding.textContent = "html.nao-row-pick .mantine-Select-dropdown { visibility: hidden !important; }";
  document.head.appendChild(hiding);
  const finish = (input) => {
    if (document.activeElement === input) input.blur();
    document.documentElement.classList.remove("nao-row-pick");
  };
  document.addEventListener("click", (e) => {
    const row = e.target instanceof Element ? e.target.closest("tr[" + attribute + "]") : null;
    const input = document.getElementById(dropdown);
    if (!row || !input) return;
    const value = row.getAttribute(attribute);
    if (input.value === value) return;  // already the selection
    document.documentElement.classList.add("nao-row-pick");
    input.click();  // Mantine opens the list on a click in the text box
    const until = performance.now() + waitMs;
    const pick = () => {
      const list = document.getElementById(input.getAttribute("aria-controls") || "");
      const option = list && [...list.querySelectorAll("[data-combobox-option]")].find(
        (o) => o.getAttribute("value") === value);
      if (option) {
        option.click();  // the Select's onChange: viser's own update message
        finish(input);
      } else if (performance.now() < until) {
        setTimeout(pick, 20);
      } else {
        finish(input);  // not listed: the list closes on the blur, nothing is picked
      }
    };
    pick();
  });
})();
"""


def pick_by_row_click(server: viser.ViserServer, dropdown: viser.GuiDropdownHandle) -> None:
    """In every tab of ``server`` (now and later), a click in a table row ``<tr data-run="V">`` picks ``V`` in
    ``dropdown``, as a pick in its list does (see the module doc)."""
    source = _SCRIPT % {
        "uuid": json.dumps(widget_uuid(dropdown)),  # viser has no public id of a widget
        "attribute": json.dumps(ROW_ATTRIBUTE),
        "wait": PICK_WAIT_MS,
    }
    run_javascript_everywhere(server, source)
