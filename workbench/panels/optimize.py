"""Optimisation panel: run settings (derived from :data:`~nao_workbench.optim.settings.RUN_SETTINGS`),
Start/Stop, live learning curve and status, replay of the best so far."""

from __future__ import annotations

import threading
import time
from types import MappingProxyType
from typing import Any

import numpy as np
import viser

from nao_workbench.optim.jobs import StoredRun, start_stored_run
from nao_workbench.optim.methods import DEFAULT_METHOD, METHOD_NAMES, METHODS
from nao_workbench.optim.run import GenerationReport, RunResult
from nao_workbench.optim.settings import RUN_SETTINGS, Setting
from nao_workbench.optim.store import RunStore
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.rollout import ReplayEngine
from nao_workbench.workbench.display import Display
from nao_workbench.workbench.run_table import ALGORITHM_LABELS
from nao_workbench.workbench.state import RunSettings, WorkbenchState

__all__ = ["OptimizePanel", "ALGORITHM_LABELS", "JS_SAFE_INT"]

"""Optimiser name -> the dropdown's label (as in the paper)."""
JS_SAFE_INT = 2**53 - 1
"""Largest integer a browser's number field holds exactly (larger bounds are left to the server's check)."""


def _grown(at: int | None, worlds: int) -> str:
    """The status's word on a run whose worlds grew (``RunConfig.grow_worlds``): its best error jumps there, as each
    candidate is judged in more worlds from then on."""
    return (
        ""
        if at is None
        else f"; judged in {worlds} worlds since evaluation {at} (its best stood and failed the margin)"
    )


def _restarted(at: list[int] | tuple[int, ...]) -> str:
    """The status's word on a search that started again from its start (``RunConfig.restart_after``)."""
    if not at:
        return ""
    return f"; the search started again at evaluation {', '.join(str(e) for e in at)} (its best fell in every world)"


def _widget(gui: viser.GuiApi, s: Setting) -> Any:
    """The widget of one run setting: its label, default, range and help (as the hint)."""
    if s.kind == "choice":
        labels = tuple(ALGORITHM_LABELS.get(c, c) for c in s.choices)
        return gui.add_dropdown(
            s.label, options=labels, initial_value=ALGORITHM_LABELS.get(s.default, s.default), hint=s.help
        )
    hint = f"{s.help}; {s.describe_range()}"
    default = s.default
    if default is None:  # an optional budget: 0 = not used
        default, hint = 0, f"{hint}; 0 = off (the evaluation budget applies)"
    lo = s.low if s.low is not None and not s.low_open else None
    hi = s.high if s.high is not None and abs(s.high) <= JS_SAFE_INT else None
    return gui.add_number(s.label, initial_value=default, min=lo, max=hi, step=s.step, hint=hint)


OPTIMIZER_NICE = 10
"""CPU priority drop of a web-app optimisation (Linux nice): the page's scrubs and clicks come first."""


class OptimizePanel:
    """Publishes its settings to the state on every change; runs one optimisation at a time."""

    def __init__(
        self, server: viser.ViserServer, state: WorkbenchState, store: RunStore, engine: ReplayEngine, display: Display
    ) -> None:
        self.state, self.store, self.engine, self.display = state, store, engine, display
        self._lock = threading.Lock()
        self.active: StoredRun | None = None
        self._stopping = False
        self._thread: threading.Thread | None = None
        self._t0 = 0.0
        self._curve: list[tuple[float, float, float]] = []
        gui = server.gui
        self.widgets = {name: _widget(gui, s) for name, s in RUN_SETTINGS.items()}
        w = self.widgets
        self.basis, self.num_params, self.algorithm = w["basis"], w["num_params"], w["algorithm"]
        self.popsize, self.sigma0, self.budget = w["popsize"], w["sigma0"], w["budget_evals"]
        self.budget_sim_time, self.seed = w["budget_sim_time"], w["seed"]
        self.adaptation_sampling = gui.add_checkbox(
            "xNES adaptation sampling",
            initial_value=False,
            hint="xNES only: adapt the step-size learning rate online (the paper's xNES-as)",
        )
        self.method = gui.add_dropdown(
            "Method",
            options=METHOD_NAMES,
            initial_value=DEFAULT_METHOD,
            hint="; ".join(f"{m.name}: {m.description}" for m in METHODS.values()),
        )
        self.arms = gui.add_checkbox(
            "Optimize arms too", initial_value=False, hint="legs are always optimized (12 joints)"
        )
        self.full_budget = gui.add_checkbox(
            "Full budget",
            initial_value=False,
            hint="spend the whole budget; off: the run ends at its first result that passes the success test"
            " (margin included), so the budget is a cap",
        )
        self.start = gui.add_button("Start", icon=viser.Icon.PLAYER_PLAY, color="green")
        self.stop = gui.add_button("Stop", icon=viser.Icon.PLAYER_STOP, color="red", disabled=True)
        self.replay_best = gui.add_button(
            "Replay best so far",
            icon=viser.Icon.EYE,
            disabled=True,
            hint="the running run's best candidate, or the selected run's result",
        )
        self.status = gui.add_markdown("*idle*")
        self.curve = gui.add_uplot(
            data=(np.zeros(2), np.zeros(2), np.zeros(2)),
            series=(
                {"label": "evaluations"},
                {"label": "best", "stroke": "#e03131", "width": 2},
                {"label": "mean", "stroke": "#1971c2", "width": 1},
            ),
            scales={"x": {"time": False}, "y": {"distr": 3}},
            axes=({"label": "evaluations"}, {"label": "error (rad²)", "size": 60}),
            title="Learning curve",
            height=200,
            padding=(14, 28, 0, 0),
            visible=False,
        )
        self.curve_updates = 0
        for handle in (*self.widgets.values(), self.adaptation_sampling, self.method, self.arms, self.full_budget):
            handle.on_update(lambda _ev: state.set_settings(self.settings()))
        state.set_settings(self.settings())

        self.start.on_click(state.callback("Start", lambda _ev: self.start_run()))
        self.stop.on_click(state.callback("Stop", lambda _ev: self.stop_run()))
        self.replay_best.on_click(state.callback("Replay best", lambda _ev: self.show_best()))
        state.subscribe("selected_run", self._update_replay_best)
        state.subscribe("runs", self._update_replay_best)

    def _update_replay_best(self) -> None:
        """Replay best so far is offered only where a best exists: the running run's, or the selected run's result."""
        stored = self.active
        if stored is not None:
            has = stored.run.best_so_far() is not None
        else:
            rid = self.state.selected_run
            try:
                has = rid is not None and self.store.get_run(rid).best_motion is not None
            except WorkbenchError:
                has = False
        self.replay_best.disabled = not has

    # ------------------------------------------------------------------ settings
    def settings(self) -> RunSettings:
        """The widgets' values as run settings (checked when a run starts)."""
        values: dict[str, Any] = {}
        for name, s in RUN_SETTINGS.items():
            v = self.widgets[name].value
            if s.kind == "choice":
                v = next((c for c in s.choices if ALGORITHM_LABELS.get(c, c) == v), v)
            elif s.kind == "int" and isinstance(v, float) and v.is_integer():
                v = int(v)
            values[name] = v
        if not values["budget_sim_time"]:
            values["budget_sim_time"] = None  # 0 = off; the budget rule is RunSettings.request's
        options = {"adaptation_sampling": bool(self.adaptation_sampling.value)} if values["algorithm"] == "xnes" else {}
        return RunSettings(
            values=MappingProxyType(values),
            arms=bool(self.arms.value),
            options=MappingProxyType(options),
            method=str(self.method.value),
            full_budget=bool(self.full_budget.value),
        )

    @property
    def running(self) -> bool:
        t = self._thread
        return t is not None and t.is_alive()

    # ------------------------------------------------------------------ actions
    def start_run(self) -> None:
        with self._lock:
            if self.running:
                rid = self.active.run_id if self.active else "?"
                raise WorkbenchError(f"a run is already optimizing (run {rid}); press Stop first, then Start again")
            motion = self.state.motion
            if motion is None:
                raise WorkbenchError("load a motion first (Motion tab)")
            cfg = self.state.settings.config()
            self.start.disabled = True
            self.status.content = (
                f"**starting** {cfg.variant()} on {motion.name}: replaying the baselines and the start…"
            )
            engine = (
                self.engine
                if self.engine.robot.name == cfg.robot
                else ReplayEngine(robot=cfg.robot, nthread=self.engine.nthread)
            )
            try:
                stored = start_stored_run(self.store, motion, cfg, engine=engine)
            except BaseException:
                self.status.content = "*idle*"
                self.start.disabled = False
                raise
            self.active = stored  # Start stays disabled until the run ends (one run at a time)
            self._stopping = False
            self._curve = []
            self.curve_updates = 0
            self._t0 = time.perf_counter()
            self.status.content = f"**running** {stored.run_id} — {cfg.variant()} on {motion.name}, first generation…"
            self.stop.disabled = False
            self.curve.visible = False
            self._thread = stored.execute_in_thread(
                self._on_generation, self._on_done, nice=OPTIMIZER_NICE, on_start=self._on_start
            )
        self.state.select_run(stored.run_id)
        self.state.runs_changed()

    def stop_run(self) -> None:
        stored = self.active
        if stored is None or not self.running:
            raise WorkbenchError("no run is optimizing")
        stored.run.stop()
        self._stopping = True  # a generation that ends meanwhile must not say "running" again
        self.status.content = f"**stopping** {stored.run_id} after the generation in flight…"

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the run thread to end (tests, shutdown); True if it ended."""
        t = self._thread
        if t is None:
            return True
        t.join(timeout)
        return not t.is_alive()

    def show_best(self) -> None:
        """The active run's best so far (on the run's motion); with no run active, the selected run's result."""
        stored = self.active
        if stored is not None:
            best = stored.run.best_so_far()
            if best is None:
                raise WorkbenchError("the run has no best candidate yet; wait for its first generation")
            _x, motion = best
            gen = len(stored.run.history())
            self.display.show_result(
                stored.run.motion,
                motion.angles,
                f"best so far of {stored.run_id} (gen {gen})",
                joints=stored.run.config.joints,
                robot=stored.run.config.robot,
            )
            return
        rid = self.state.selected_run
        if rid is None:
            raise WorkbenchError("no run selected (start an optimization first)")
        self.display.replay_run(rid)

    # ------------------------------------------------------------------ run thread callbacks
    def _on_start(self, g: GenerationReport) -> None:
        """The curve's first point: the error of the traces the search starts from, at 0 evaluations, drawn before
        the first generation ends (with the default method that generation replays 50 x 8 worlds: seconds)."""
        self._plot_point(g)
        rid = self.active.run_id if self.active else "?"
        self.status.content = (
            f"**{'stopping' if self._stopping else 'running'}** {rid} — the start's error {g.best:.4f}"
            f"{' (falls)' if g.best_fallen else ''}; first generation…"
        )

    def _plot_point(self, g: GenerationReport) -> None:
        self._curve.append((g.evaluations, g.best, g.mean))
        a = np.asarray(self._curve, dtype=float)
        if len(a) == 1:
            a = np.vstack([a, a])
        self.curve.data = (a[:, 0], a[:, 1], np.minimum(a[:, 2], 1e3))
        self.curve.visible = True
        self.curve_updates += 1

    def _on_generation(self, g: GenerationReport) -> None:
        self._plot_point(g)
        if self.replay_best.disabled:
            self.replay_best.disabled = False
        stored = self.active
        rid = stored.run_id if stored else "?"
        self.status.content = (
            f"**{'stopping' if self._stopping else 'running'}** {rid} — generation {g.generation}, {g.evaluations} evaluations, best error {g.best:.4f} "
            f"(torso {g.best_torso:.4f}, joint {g.best_joint:.4f}{', falls' if g.best_fallen else ''}), "
            f"elapsed {time.perf_counter() - self._t0:.1f} s"
            + (_grown(stored.run.grown_at[0], stored.run.config.grow_worlds) if stored and stored.run.grown_at else "")
            + (_restarted([e for e, _ in stored.run.restarted_at]) if stored else "")
        )

    def _on_done(self, result: RunResult | None, error: BaseException | None) -> None:
        stored = self.active
        rid = stored.run_id if stored else "?"
        if error is not None:
            self.status.content = f"**failed** {rid}: {type(error).__name__}: {error}"
            self.state.post(f"Run {rid} failed: {error}", error=True)
        elif result is not None:
            how = (
                "stopped" if result.stopped else ("passed the success test" if result.ended_at_success else "finished")
            )
            fell = "falls" if result.fallen else "stays up"
            self.status.content = (
                f"**{how}** {rid} — {result.evaluations} evaluations in {result.wall_s:.1f} s; best error "
                f"{result.best_error:.4f} (initial fit {result.initial_error:.4f}, captured {result.captured_error:.4f}); "
                f"best {fell}" + _grown(result.grown_at, result.config.grow_worlds) + _restarted(result.restarted_at)
            )
        self.stop.disabled = True
        self.start.disabled = False
        self.active = None
        if stored is not None:
            self.state.select_run(rid)
        self.state.runs_changed()
        self._update_replay_best()
