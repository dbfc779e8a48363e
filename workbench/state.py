"""`WorkbenchState`: what the web app's panels share, and the only way they hear of each other.

The state holds the current motion and its :class:`~nao_workbench.mapping.source.SourceSpec`, the
run settings the optimisation panel shows, the run selected under Results, which replay the
player shows, and the last message. A panel reads it and publishes to it; it never reads another
panel's widgets. Each ``set_*`` notifies the listeners of that topic (on the calling thread)
only when the value changes, so a panel that writes a widget back from a notification ends
the exchange there: no re-entrancy guards are needed.
"""

from __future__ import annotations

import logging
import threading
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal, get_args

from nao_workbench.mapping.source import SourceSpec
from nao_workbench.optim.methods import DEFAULT_METHOD
from nao_workbench.optim.request import RunRequest
from nao_workbench.optim.run import RunConfig
from nao_workbench.optim.settings import RUN_SETTINGS, RunConfigError
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.joints import ARM_JOINTS, LEG_JOINTS
from nao_workbench.sim.motion import Motion

__all__ = ["WorkbenchState", "Topic", "TOPICS", "ShowName", "SHOW_NAMES", "Message", "RunSettings"]

Topic = Literal["motion", "settings", "selected_run", "shown", "message", "runs", "compare"]
TOPICS: tuple[str, ...] = get_args(Topic)

log = logging.getLogger("nao-workbench")

ShowName = Literal["captured", "initial fit", "result", "league run"]
SHOW_NAMES: tuple[str, ...] = get_args(ShowName)
"""What the player shows: the captured motion replayed, the least-squares model, an optimised result."""


@dataclass(frozen=True)
class Message:
    """A line for every tab (``error``: shown as an error, ``warning``: as a warning of something that
    worked); ``client``: the tab that acted, if any."""

    text: str
    error: bool = False
    client: Any = None
    warning: bool = False


@dataclass(frozen=True)
class RunSettings:
    """The optimisation panel's settings as the user left them (not yet validated).

    Attributes:
        values: :data:`~nao_workbench.optim.settings.RUN_SETTINGS` name -> value (None: unset budget).
        arms: optimise the arm traces too (the 12 leg traces always).
        options: algorithm options, e.g. ``{"adaptation_sampling": True}`` for xNES.
        method: the named fitness and trace setting (:mod:`optim.methods`: ``ours``, ``paper``).
        full_budget: spend the whole budget instead of ending at the first result that passes the success test.
    """

    values: Mapping[str, Any] = field(
        default_factory=lambda: MappingProxyType({name: s.default for name, s in RUN_SETTINGS.items()})
    )
    arms: bool = False
    options: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    method: str = DEFAULT_METHOD
    full_budget: bool = False

    @property
    def joints(self) -> tuple[str, ...]:
        return LEG_JOINTS + (ARM_JOINTS if self.arms else ())

    def value(self, name: str) -> Any:
        """Setting ``name`` checked against its definition (the error names the web app's label)."""
        s = RUN_SETTINGS[name]
        v = self.values[name]
        return v if v is None else s.check(v, where=s.label)

    def request(self, source: str = "") -> RunRequest:
        """The :class:`~nao_workbench.optim.request.RunRequest` these settings ask for (``source``: the
        loaded motion's, for its command line; a bad field is a RunConfigError naming the web app's label).

        The budget rule is the command line's: a simulated-time budget replaces the default evaluation
        budget, and one beside an evaluation budget changed from its default is an error."""
        values = {name: self.value(name) for name in RUN_SETTINGS}
        sim_s = values.pop("budget_sim_time") or None  # 0 = off
        evals = values.pop("budget_evals")
        if sim_s is not None and evals == RUN_SETTINGS["budget_evals"].default:
            evals = None
        if sim_s is not None and evals is not None:
            raise RunConfigError(
                f"give one budget: {RUN_SETTINGS['budget_evals'].label} ({evals}) or"
                f" {RUN_SETTINGS['budget_sim_time'].label} ({sim_s:g}); set the other back"
                f" ({RUN_SETTINGS['budget_evals'].default} evaluations / 0 s)"
            )
        adaptation = self.options.get("adaptation_sampling")
        return RunRequest(
            source=source,
            method=self.method,
            arms=self.arms,
            full_budget=self.full_budget,
            budget_evals=evals,
            budget_sim_time=sim_s,
            adaptation_sampling=None if adaptation is None or values["algorithm"] != "xnes" else bool(adaptation),
            **values,
        )

    def config(self) -> RunConfig:
        """The :class:`RunConfig` (:meth:`optim.request.RunRequest.config`, the one way a run is built)."""
        return self.request().config()


class WorkbenchState:
    """The shared state of one web app (thread-safe; listeners run on the thread that changed it)."""

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self._listeners: dict[str, list[Callable[[], None]]] = {t: [] for t in TOPICS}
        self._motion: Motion | None = None
        self._spec: SourceSpec | None = None
        self._settings = RunSettings()
        self._selected_run: str | None = None
        self._shown: ShowName = "captured"
        self._compare: str | None = None
        self._message = Message("")
        self.last_error = ""

    # ------------------------------------------------------------------ listening
    def subscribe(self, topic: Topic, fn: Callable[[], None]) -> None:
        """Call ``fn()`` after each change of ``topic`` (one of :data:`TOPICS`)."""
        if topic not in self._listeners:
            raise ValueError(f"unknown topic {topic!r}; valid: {', '.join(TOPICS)}")
        self._listeners[topic].append(fn)

    def _publish(self, topic: Topic) -> None:
        for fn in list(self._listeners[topic]):
            fn()

    # ------------------------------------------------------------------ reading
    @property
    def motion(self) -> Motion | None:
        return self._motion

    @property
    def spec(self) -> SourceSpec | None:
        """The source of the current motion (None: it came from the run store)."""
        return self._spec

    @property
    def settings(self) -> RunSettings:
        return self._settings

    @property
    def selected_run(self) -> str | None:
        return self._selected_run

    @property
    def shown(self) -> ShowName:
        return self._shown

    @property
    def compare(self) -> str | None:
        """What the second robot beside the shown one replays (None: no second robot)."""
        return self._compare

    @property
    def message(self) -> Message:
        return self._message

    # ------------------------------------------------------------------ publishing
    def set_motion(self, motion: Motion, spec: SourceSpec | None) -> None:
        with self._lock:
            changed = motion is not self._motion or spec != self._spec
            self._motion, self._spec = motion, spec
        if changed:
            self._publish("motion")

    def set_settings(self, settings: RunSettings) -> None:
        self._set("_settings", settings, "settings")

    def select_run(self, run_id: str | None) -> None:
        self._set("_selected_run", run_id, "selected_run")

    def set_shown(self, shown: ShowName) -> None:
        if shown not in SHOW_NAMES:
            raise ValueError(f"unknown view {shown!r}; valid: {', '.join(SHOW_NAMES)}")
        self._set("_shown", shown, "shown")

    def set_compare(self, compare: str | None) -> None:
        self._set("_compare", compare, "compare")

    def _set(self, attr: str, value: Any, topic: Topic) -> None:
        """Store ``value`` and tell ``topic``'s subscribers if it changed."""
        with self._lock:
            changed = value != getattr(self, attr)
            setattr(self, attr, value)
        if changed:
            self._publish(topic)

    def runs_changed(self) -> None:
        """The run store changed (a run started, ended or was labelled)."""
        self._publish("runs")

    def callback(self, what: str, fn: Callable[[Any], object]) -> Callable[[Any], None]:
        """An event handler running ``fn(event)`` under :meth:`guard` (a GuiEvent or a CommandEvent; viser
        types handlers as returning None)."""

        def handler(ev: Any) -> None:
            self.guard(ev, what, lambda: fn(ev))

        return handler

    def guard(self, event: Any, what: str, fn: Callable[[], object]) -> bool:
        """Run a callback body; bad input (WorkbenchError) or a bug becomes a message, never a crash.

        A tab's action (an event with a client) that succeeds and says nothing itself clears an earlier error or
        warning from the message line: it was about something before, and no longer describes the page."""
        client = getattr(event, "client", None)
        before = self._message
        try:
            fn()
            if client is not None:  # a tab's own action (a server-side widget write has no client)
                self.clear_stale(before)
            return True
        except WorkbenchError as e:
            self.post(f"{what}: {e}", error=True, client=client)
        except Exception as e:  # keep serving whatever happens
            log.error("%s failed:\n%s", what, traceback.format_exc())
            self.post(f"{what} failed: {type(e).__name__}: {e}", error=True, client=client)
        return False

    def clear_stale(self, seen: Message) -> None:
        """Clear the message line if it still holds ``seen`` and that is an error or a warning."""
        with self._lock:
            if self._message is not seen or not (seen.error or seen.warning):
                return
            self._message = Message("")
        self._publish("message")

    def post(self, text: str, *, error: bool = False, warning: bool = False, client: Any = None) -> None:
        """Show ``text`` to every tab (and as a notification in ``client``'s tab)."""
        with self._lock:
            self._message = Message(text, error, client, warning)
            if error:
                self.last_error = text
        self._publish("message")
