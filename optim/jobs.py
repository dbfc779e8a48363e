"""Running an optimisation *with* the store: every generation recorded as it finishes, the result
(or the failure) recorded at the end. Used by the command line and the web app alike."""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Callable
from dataclasses import dataclass

from nao_workbench.optim.run import GenerationReport, OptimizationRun, RunConfig, RunResult
from nao_workbench.optim.store import RunStore
from nao_workbench.sim.motion import Motion
from nao_workbench.sim.rollout import ReplayEngine

__all__ = ["StoredRun", "start_stored_run"]


@dataclass
class StoredRun:
    """A run registered in a store; :meth:`execute` runs it to the end (blocking)."""

    store: RunStore
    run_id: str
    run: OptimizationRun

    def execute(
        self,
        on_generation: Callable[[GenerationReport], None] | None = None,
        on_start: Callable[[GenerationReport], None] | None = None,
    ) -> RunResult:
        """Optimise, writing each generation to the store; write the result (also when stopped). ``on_start``:
        :meth:`optim.run.OptimizationRun.run`'s (the search's start, not stored as a generation)."""

        saved = [float("inf")]

        def record(g: GenerationReport) -> None:
            self.store.add_generation(self.run_id, g)
            if g.best < saved[0]:  # checkpoint the best so far: kill -9 loses at most this generation
                snapshot = self.run.best_so_far()
                if snapshot is not None:
                    self.store.checkpoint_best(self.run_id, *snapshot, generation=g.generation, error=g.best)
                    saved[0] = g.best
            if on_generation is not None:
                on_generation(g)

        try:
            result = self.run.run(record, on_start)
        except BaseException as e:
            self.store.fail_run(self.run_id, f"{type(e).__name__}: {e}")
            raise
        self.store.finish_run(self.run_id, result)
        return result

    def execute_in_thread(
        self,
        on_generation: Callable[[GenerationReport], None] | None = None,
        on_done: Callable[[RunResult | None, BaseException | None], None] | None = None,
        *,
        nice: int = 0,
        on_start: Callable[[GenerationReport], None] | None = None,
    ) -> threading.Thread:
        """Run :meth:`execute` on a daemon thread; ``on_done(result, error)`` is called at the end.

        ``nice`` > 0 lowers the thread's CPU priority by that much below the process's (Linux: per thread,
        inherited by the replay threads it starts), so a server in the same process keeps answering while
        it optimises.
        """

        def target() -> None:
            if nice:
                with contextlib.suppress(AttributeError, OSError):  # not Linux, or not allowed: run at normal priority
                    tid = threading.get_native_id()
                    os.setpriority(os.PRIO_PROCESS, tid, min(19, os.getpriority(os.PRIO_PROCESS, tid) + nice))
            try:
                res = self.execute(on_generation, on_start)
            except BaseException as e:  # reported to the caller, never lost
                if on_done is not None:
                    on_done(None, e)
                return
            if on_done is not None:
                on_done(res, None)

        t = threading.Thread(target=target, name=f"run-{self.run_id}", daemon=True)
        t.start()
        return t


def start_stored_run(
    store: RunStore, motion: Motion, config: RunConfig, *, engine: ReplayEngine | None = None
) -> StoredRun:
    """Validate the settings (building the problem fits the basis), then register the run."""
    run = OptimizationRun(motion, config, engine=engine)
    run_id = store.create_run(motion, config)
    return StoredRun(store=store, run_id=run_id, run=run)
