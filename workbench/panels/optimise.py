"""Optimisation panel: run settings, Start/Stop, live learning curve and status, replay of the best so far."""

from __future__ import annotations

import threading
import time
from typing import TYPE_CHECKING

import numpy as np
import viser

from nao_workbench.optim.basis import BASIS_KINDS, MAX_BASIS_PARAMS
from nao_workbench.optim.jobs import StoredRun, start_stored_run
from nao_workbench.optim.run import GenerationReport, RunConfig, RunResult
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.joints import ARM_JOINTS, LEG_JOINTS

if TYPE_CHECKING:
    from nao_workbench.workbench.app import App

__all__ = ["OptimisePanel", "ALGORITHMS"]

ALGORITHMS = {"CMA-ES": "cmaes", "xNES": "xnes", "PSO": "pso"}
"""Dropdown label -> optimiser name of :mod:`optim.optimizer`."""


def _int(handle, name: str, lo: int, hi: int) -> int:
    v = handle.value
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise WorkbenchError(f"{name} must be a whole number within {lo}..{hi}, got {v!r}") from None
    if not (f == int(f) and lo <= f <= hi):
        raise WorkbenchError(f"{name} must be a whole number within {lo}..{hi}, got {v!r}")
    return int(f)


class OptimisePanel:
    def __init__(self, server: viser.ViserServer, app: "App") -> None:
        self.app = app
        self._lock = threading.Lock()
        self.active: StoredRun | None = None
        self._thread: threading.Thread | None = None
        self._t0 = 0.0
        self._curve: list[tuple[float, float, float]] = []
        gui = server.gui
        self.basis = gui.add_dropdown("Basis", options=BASIS_KINDS, initial_value="sigmoid")
        self.num_params = gui.add_number("Parameters per trace N", initial_value=8, min=1, max=MAX_BASIS_PARAMS, step=1)
        self.algorithm = gui.add_dropdown("Algorithm", options=tuple(ALGORITHMS), initial_value="CMA-ES")
        self.popsize = gui.add_number("Population", initial_value=50, min=2, max=1000, step=1)
        self.sigma0 = gui.add_number("sigma0", initial_value=0.06, min=0.001, max=2.0, step=0.01)
        self.budget = gui.add_number("Budget (evaluations)", initial_value=3000, min=1, max=10_000_000, step=1)
        self.seed = gui.add_number("Seed", initial_value=1, min=0, step=1)
        self.arms = gui.add_checkbox("Optimise arms too", initial_value=False, hint="legs are always optimised (12 joints)")
        self.start = gui.add_button("Start", icon=viser.Icon.PLAYER_PLAY, color="green")
        self.stop = gui.add_button("Stop", icon=viser.Icon.PLAYER_STOP, color="red", disabled=True)
        self.replay_best = gui.add_button("Replay best so far", icon=viser.Icon.EYE)
        self.status = gui.add_markdown("*idle*")
        self.curve = gui.add_uplot(
            data=(np.zeros(2), np.zeros(2), np.zeros(2)),
            series=({"label": "evaluations"}, {"label": "best", "stroke": "#e03131", "width": 2},
                    {"label": "mean", "stroke": "#1971c2", "width": 1}),
            scales={"x": {"time": False}, "y": {"distr": 3}}, title="Learning curve (error, rad²)", height=200,
        )
        self.curve_updates = 0
        self.start.on_click(lambda ev: app.run_guarded(ev, "Start", self.start_run))
        self.stop.on_click(lambda ev: app.run_guarded(ev, "Stop", self.stop_run))
        self.replay_best.on_click(lambda ev: app.run_guarded(ev, "Replay best", self.show_best))

    # ------------------------------------------------------------------ settings
    def joints(self) -> tuple[str, ...]:
        return LEG_JOINTS + (ARM_JOINTS if self.arms.value else ())

    def basis_settings(self) -> tuple[str, int]:
        return str(self.basis.value), _int(self.num_params, "Parameters per trace N", 1, MAX_BASIS_PARAMS)

    def config(self) -> RunConfig:
        basis, n = self.basis_settings()
        sigma0 = float(self.sigma0.value)
        return RunConfig(
            basis=basis, num_params=n, algorithm=ALGORITHMS[self.algorithm.value],
            popsize=_int(self.popsize, "Population", 2, 1000), sigma0=sigma0,
            budget_evals=_int(self.budget, "Budget (evaluations)", 1, 10_000_000),
            seed=_int(self.seed, "Seed", 0, 2**31 - 1), joints=self.joints(),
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
                raise WorkbenchError(f"a run is already optimising (run {rid}); press Stop first, then Start again")
            motion = self.app.workspace.motion
            if motion is None:
                raise WorkbenchError("load a motion first (Motion tab)")
            cfg = self.config()
            stored = start_stored_run(self.app.store, motion, cfg, engine=self.app.optimiser_engine)
            self.active = stored
            self._curve = []
            self.curve_updates = 0
            self._t0 = time.perf_counter()
            self.status.content = f"**running** {stored.run_id} — {cfg.variant()} on {motion.name}, starting…"
            self.stop.disabled = False
            self._thread = stored.execute_in_thread(self._on_generation, self._on_done)
        self.app.refresh_results()

    def stop_run(self) -> None:
        stored = self.active
        if stored is None or not self.running:
            raise WorkbenchError("no run is optimising")
        stored.run.stop()
        self.status.content = f"**stopping** {stored.run_id} after the generation in flight…"

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the run thread to end (tests, shutdown); True if it ended."""
        t = self._thread
        if t is None:
            return True
        t.join(timeout)
        return not t.is_alive()

    def show_best(self) -> None:
        stored = self.active
        if stored is not None:
            best = stored.run.best_so_far()
            if best is None:
                raise WorkbenchError("the run has no best candidate yet; wait for its first generation")
            _x, motion = best
            gen = len(stored.run.history())
            self.app.show_result_motion(stored.run.motion, motion.angles, f"best so far of {stored.run_id} (gen {gen})",
                                        joints=stored.run.config.joints)
            return
        self.app.results.replay_selected()

    # ------------------------------------------------------------------ run thread callbacks
    def _on_generation(self, g: GenerationReport) -> None:
        self._curve.append((g.evaluations, g.best, g.mean))
        a = np.asarray(self._curve, dtype=float)
        if len(a) == 1:
            a = np.vstack([a, a])
        self.curve.data = (a[:, 0], a[:, 1], np.minimum(a[:, 2], 1e3))
        self.curve_updates += 1
        stored = self.active
        rid = stored.run_id if stored else "?"
        self.status.content = (
            f"**running** {rid} — generation {g.generation}, {g.evaluations} evaluations, best error {g.best:.4f} "
            f"(torso {g.best_torso:.4f}, joint {g.best_joint:.4f}{', falls' if g.best_fallen else ''}), "
            f"elapsed {time.perf_counter() - self._t0:.1f} s"
        )

    def _on_done(self, result: RunResult | None, error: BaseException | None) -> None:
        stored = self.active
        rid = stored.run_id if stored else "?"
        if error is not None:
            self.status.content = f"**failed** {rid}: {type(error).__name__}: {error}"
            self.app.message(f"Run {rid} failed: {error}", error=True)
        elif result is not None:
            how = "stopped" if result.stopped else "finished"
            fell = "falls" if result.fallen else "stays up"
            self.status.content = (
                f"**{how}** {rid} — {result.evaluations} evaluations in {result.wall_s:.1f} s; best error "
                f"{result.best_error:.4f} (initial fit {result.initial_error:.4f}, captured {result.captured_error:.4f}); "
                f"best {fell}"
            )
        self.stop.disabled = True
        self.active = None
        self.app.refresh_results(select=rid)
