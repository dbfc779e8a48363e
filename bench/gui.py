"""The workbench's GUI costs, measured side by side in one run.

1. **Frame cost** (server side, no browser): ``Scene.show(i)`` (one ``server.atomic()`` block) for
   the ``"frames"`` drawing (one viser frame per body, the first implementation) and the
   ``"batched"`` drawing (one batched mesh per geom shape), ghost hidden, shown, and shown with the
   comparison's second robot, in interleaved rounds so that all meet the same machine load. Prints mean / p95 ms and messages per frame.
2. **Scrub latency, server side**: the web app on a local server; a websocket client speaking the
   browser's protocol moves the Frame slider; a probe in the server's websocket loop stamps the
   scrub message's arrival and the moment the window carrying the new robot pose has been written
   to the socket. Quiet, then with an optimisation running (CMA-ES, pop 50, N 8, the kick) and one
   extra CPU-bound process beside it (goal p95 <= 50 ms).
3. **Scrub latency in the real browser** (headless Chromium, software WebGL): from the Frame value
   committed in the page to the first drawn frame whose 3-D view differs (the canvas read back each
   animation frame), same two conditions; the server's share of each scrub is printed beside it.
4. **First curve point** (headless Chromium, 1600 x 1000): from the click on Start in the page to the
   first drawn animation frame in which the live learning curve holds a point, with the web app's own
   settings (the first demo, CMA-ES, population 50, N 8, the optimiser at nice 10); quiet, then with one
   extra CPU-bound process beside it (from a second before Start to the first point), then that with the
   optimiser at nice 0. The server's share (the click's arrival to the first generation's report) is
   printed beside it; since the curve's first point is the search's start (0 evaluations, the error of the
   traces it starts from, reported before the first generation is replayed), it comes well before that. This is the wait a person has between Start and the first sign of progress.

Run: ``python bench/gui.py`` (``--no-browser`` skips 3 and 4). The date and the machine load from other
processes are printed.
"""

from __future__ import annotations

import argparse
import asyncio
import datetime
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import msgspec  # noqa: E402
import numpy as np  # noqa: E402
import viser  # noqa: E402
import viser.infra._infra as viser_infra  # noqa: E402
import websockets  # noqa: E402
import zstandard  # noqa: E402

from bench._common import _busy_jiffies  # noqa: E402
from nao_workbench.mapping.demo import demo_motion  # noqa: E402
from nao_workbench.optim.run import GenerationReport  # noqa: E402
from nao_workbench.workbench.scene import DRAW_MODES, Scene  # noqa: E402
from nao_workbench.workbench.viser_private import widget_uuid  # noqa: E402
from nao_workbench.workbench.workspace import Workspace  # noqa: E402

FRAME_GOAL_MS = 5.0
SCRUB_GOAL_MS = 50.0
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


def _other_load(b0: float, p0: float, wall: float) -> float:
    b1, p1 = _busy_jiffies()
    return max(0.0, (b1 - b0) - (p1 - p0)) / wall


def _stats(ms: np.ndarray) -> str:
    return f"mean {ms.mean():7.3f} ms, p50 {np.percentile(ms, 50):7.3f}, p95 {np.percentile(ms, 95):7.3f}, max {ms.max():7.3f}"


# ---------------------------------------------------------------------------------------------- 1
def frame_cost(frames: int, rounds: int = 4) -> bool:
    ws = Workspace()
    ws.set_motion(demo_motion("kick"))
    t0 = time.perf_counter()
    track = ws.track("captured")
    print(
        f"track precompute (replay + kinematics of {track.num_frames} frames): {(time.perf_counter() - t0) * 1e3:.0f} ms"
    )
    servers, scenes, counts = [], {}, {}
    for draw in DRAW_MODES:
        server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
        servers.append(server)
        scene = Scene(server, draw=draw)
        scene.set_track(track)
        n = [0]
        ws_server = server._websock_server
        queue = ws_server.queue_message

        def counting(message, queue=queue, n=n):
            n[0] += 1
            queue(message)

        ws_server.queue_message = counting  # count what one frame sends
        scenes[draw], counts[draw] = scene, n
    try:
        cases = {
            "robot": "robot + skeleton                      ",
            "ghost": "robot + ghost + skeleton              ",
            "compare": "robot + ghost + skeleton + second robot",
        }
        times = {(d, c): [] for d in DRAW_MODES for c in cases}
        msgs = {(d, c): 0 for d in DRAW_MODES for c in cases}
        per = max(1, frames // rounds)
        b0, p0 = _busy_jiffies()
        w0 = time.perf_counter()
        k = 0
        for _ in range(rounds):
            for case in cases:
                for draw in DRAW_MODES if _ % 2 == 0 else DRAW_MODES[::-1]:
                    scene = scenes[draw]
                    scene.set_ghost_visible(case != "robot")
                    scene.set_compare(track if case == "compare" else None)  # the side-by-side view's second robot
                    for i in range(10):  # warm-up
                        scene.show(k + i)
                    c0 = counts[draw][0]
                    for j in range(per):
                        i = (k + j) % track.num_frames
                        t = time.perf_counter()
                        scene.show(i)
                        times[(draw, case)].append(time.perf_counter() - t)
                    msgs[(draw, case)] += counts[draw][0] - c0
            k += per
        other = _other_load(b0, p0, time.perf_counter() - w0)
        print(
            f"frame update cost, {per * rounds} frames each, {rounds} interleaved rounds; other processes' load "
            f"{other:.2f} cores"
        )
        ok = True
        p95 = {}
        for case, title in cases.items():
            for draw in DRAW_MODES:
                ms = np.asarray(times[(draw, case)]) * 1e3
                p95[(draw, case)] = float(np.percentile(ms, 95))
                nmsg = msgs[(draw, case)] / len(ms)
                print(f"  {draw:8s} {title}: {_stats(ms)}; {nmsg:.1f} messages/frame")
                if draw == "batched":
                    ok = ok and p95[(draw, case)] <= FRAME_GOAL_MS
            print(
                f"  -> p95 frames / batched = {p95[('frames', case)] / p95[('batched', case)]:.1f}x "
                f"({title.strip()}; goal p95 <= {FRAME_GOAL_MS:g} ms for batched)"
            )
        return ok
    finally:
        for s in servers:
            s.stop()


# ---------------------------------------------------------------------------------------------- probe
class ScrubProbe:
    """Stamps, inside the server's websocket loop, when a Frame-slider update arrives and when the
    next window carrying robot poses has been written to that client's socket (perf_counter s)."""

    def __init__(self, frame_uuid: str) -> None:
        self.frame_uuid = frame_uuid
        self.arrived: list[tuple[int, float]] = []  # (frame, t)
        self.left: list[float] = []
        self._pending: float | None = None
        self._zstd = zstandard.ZstdDecompressor()
        self._lock = threading.Lock()

    def install(self) -> None:
        probe = self

        async def consumer(websocket, handle_message, message_class):
            send = websocket.send

            async def timed_send(data, *a, **kw):
                await send(data, *a, **kw)
                t = time.perf_counter()
                if probe._pending is not None and probe._carries_robot_pose(data):
                    with probe._lock:
                        probe.left.append(t)
                        probe._pending = None

            websocket.send = timed_send
            while True:
                raw = await websocket.recv()
                t = time.perf_counter()
                message = message_class.deserialize(raw)
                if getattr(message, "uuid", None) == probe.frame_uuid and "value" in getattr(message, "updates", {}):
                    with probe._lock:  # the Time slider: s at 50 Hz
                        probe.arrived.append((int(round(float(message.updates["value"]) * 50)), t))
                        probe._pending = t
                handle_message(message)

        viser_infra._message_consumer = consumer

    def _carries_robot_pose(self, data: bytes) -> bool:
        n = int.from_bytes(data[8:16], "little")
        inner = self._zstd.decompress(data[16 : 16 + n])
        return b"/robot/" in inner

    def latencies_ms(self) -> np.ndarray:
        """Arrival -> departure of each answered scrub, ms."""
        with self._lock:
            pairs = list(zip((t for _, t in self.arrived), self.left))
        return np.array([(b - a) * 1e3 for a, b in pairs])

    def reset(self) -> None:
        with self._lock:
            self.arrived.clear()
            self.left.clear()
            self._pending = None


def _scrub_frames(n: int, num_frames: int, rng: np.random.Generator) -> list[int]:
    """``n`` frames, each far from the previous one (the pose visibly changes)."""
    out, cur = [], 0
    for _ in range(n):
        f = int(rng.integers(0, num_frames))
        while abs(f - cur) < num_frames // 5:
            f = int(rng.integers(0, num_frames))
        out.append(f)
        cur = f
    return out


async def _ws_scrubs(url: str, uuid: str, frames: list[int], probe: ScrubProbe, gap: float) -> None:
    async with websockets.connect(url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None) as ws:

        async def drain():
            while True:
                await ws.recv()

        drainer = asyncio.create_task(drain())
        # the server registers a client (and runs its GUI callbacks) after its first camera message
        await ws.send(
            msgspec.msgpack.encode(
                {
                    "type": "ViewerCameraMessage",
                    "wxyz": (1.0, 0.0, 0.0, 0.0),
                    "position": (1.0, -0.85, 0.62),
                    "fov": 1.0,
                    "near": 0.01,
                    "far": 100.0,
                    "image_height": 720,
                    "image_width": 1100,
                    "look_at": (0.0, 0.12, 0.26),
                    "up_direction": (0.0, 0.0, 1.0),
                }
            )
        )
        await asyncio.sleep(1.0)  # the initial scene state
        for f in frames:
            n = len(probe.left)
            await ws.send(
                msgspec.msgpack.encode({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": f / 50}})
            )
            end = time.perf_counter() + 10
            while len(probe.left) == n and time.perf_counter() < end:
                await asyncio.sleep(0.001)
            await asyncio.sleep(gap * (0.5 + np.random.random()))
        drainer.cancel()


# ---------------------------------------------------------------------------------------------- browser
_PAGE_PROBE = """
(() => {
  const orig = HTMLCanvasElement.prototype.getContext;
  HTMLCanvasElement.prototype.getContext = function (kind, attrs) {
    if (kind === 'webgl2' || kind === 'webgl') {
      attrs = Object.assign({}, attrs || {}, {preserveDrawingBuffer: true});
      window.__glCanvas = this;
    }
    return orig.call(this, kind, attrs);
  };
  window.__changes = [];
  window.__commits = [];
  let small = null, last = null;
  function sample() {
    const c = window.__glCanvas;
    if (c && c.width > 0) {
      if (!small) { small = document.createElement('canvas'); small.width = 96; small.height = 64; }
      const g = small.getContext('2d', {willReadFrequently: true});
      g.drawImage(c, 0, 0, 96, 64);
      const px = g.getImageData(0, 0, 96, 64).data;
      if (last) {
        let diff = 0;
        for (let i = 0; i < px.length; i += 4) diff += Math.abs(px[i] - last[i]) + Math.abs(px[i + 2] - last[i + 2]);
        if (diff > 300) window.__changes.push(performance.now());
      }
      last = px;
    }
    requestAnimationFrame(sample);
  }
  requestAnimationFrame(sample);
  document.addEventListener('input', () => window.__commits.push(performance.now()), true);
})();
"""


def browser_scrubs(page, frames: list[int], probe: ScrubProbe) -> tuple[np.ndarray, np.ndarray]:
    """Commit -> first changed drawn frame (ms) per scrub in the page, and the server's share (ms)."""
    slider = page.get_by_role("slider")
    box = slider.locator("xpath=ancestor::div[.//input[@inputmode='decimal']][1]").locator("input[inputmode=decimal]")
    drawn, server = [], []
    for f in frames:
        settle_end = time.perf_counter() + 15  # the view settles: no drawn change for 0.5 s
        while time.perf_counter() < settle_end and page.evaluate(
            "() => { const c = window.__changes; return c.length > 0 && performance.now() - c[c.length - 1] < 500; }"
        ):
            time.sleep(0.05)
        page.wait_for_timeout(200)
        page.evaluate("window.__changes = []; window.__commits = []")
        n = len(probe.left)
        box.fill(f"{f / 50:.2f}")  # the Time slider, s at 50 Hz
        end = time.perf_counter() + 60
        while len(probe.left) == n and time.perf_counter() < end:
            time.sleep(0.005)
        got = None
        while got is None and time.perf_counter() < end:
            got = page.evaluate("""() => {
                const c = window.__commits[0]; if (c === undefined) return null;
                const d = window.__changes.find(t => t > c); return d === undefined ? null : d - c; }""")
            if got is None:
                time.sleep(0.02)
        if got is not None and len(probe.left) > n:
            drawn.append(got)
            server.append((probe.left[n] - probe.arrived[n][1]) * 1e3)
    return np.array(drawn), np.array(server)


# ---------------------------------------------------------------------------------------------- 2 + 3
LOADED = "optimising (web app: nice 10) + 1 CPU hog"
"""The loaded case the goal is judged on: the web app's own setting (OPTIMIZER_NICE)."""


def scrub_latency(scrubs: int, browser_scrubs_n: int, with_browser: bool) -> bool:
    from nao_workbench.workbench.app import build_app

    rng = np.random.default_rng(0)
    tmp = Path(tempfile.mkdtemp(prefix="bench-gui-"))
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = build_app(server, store=tmp / "store", captures_dir=None, shadows=False)
    probe = ScrubProbe(widget_uuid(app.timeline.time))
    probe.install()  # before any client connects
    url = f"ws://127.0.0.1:{server.get_port()}"
    nf = app.player.num_frames
    results: dict[str, np.ndarray] = {}
    hog = None
    pw = browser = page = None
    try:
        if with_browser:
            from playwright.sync_api import sync_playwright

            chromium = shutil.which("chromium") or shutil.which("chromium-browser")
            if chromium is None:
                print("no chromium: browser case skipped")
                with_browser = False
            else:
                pw = sync_playwright().start()
                browser = pw.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
                ctx = browser.new_context(viewport={"width": 1100, "height": 720})
                ctx.set_default_timeout(120_000)
                page = ctx.new_page()
                page.add_init_script(_PAGE_PROBE)
        from nao_workbench.workbench.panels import optimize as optimize_panel

        shipped_nice = optimize_panel.OPTIMIZER_NICE
        for condition in ("quiet", "optimising at nice 0 + 1 CPU hog", LOADED):
            if condition != "quiet":
                o = app.optimize
                if o.running:  # the previous loaded case: stop its run and its hog
                    o.stop_run()
                    o.wait(60)
                if hog is not None:
                    hog.kill()
                    hog.wait()
                optimize_panel.OPTIMIZER_NICE = 0 if "nice 0" in condition else shipped_nice
                o.popsize.value, o.num_params.value, o.budget.value = 50, 8, 1_000_000
                app.run_guarded(None, "Start", o.start_run)
                if not o.running:
                    raise RuntimeError(f"the optimisation did not start: {app.last_error}")
                while o.curve_updates < 1:
                    time.sleep(0.1)
                hog = subprocess.Popen([sys.executable, "-c", "while True: pass"])
                time.sleep(1.0)
            app.player.pause()
            probe.reset()
            b0, p0 = _busy_jiffies()
            w0 = time.perf_counter()
            frames = _scrub_frames(scrubs, nf, rng)
            client = threading.Thread(
                target=lambda frames=frames: asyncio.run(  # its own loop (Playwright holds this thread's)
                    _ws_scrubs(url, widget_uuid(app.timeline.time), frames, probe, gap=0.05)
                )
            )
            client.start()
            client.join()
            results[f"server, {condition}"] = probe.latencies_ms()
            load = _other_load(b0, p0, time.perf_counter() - w0)
            print(
                f"  [{condition}] other processes' load during the server case {load:.2f} cores"
                + (f"; run at {app.optimize.curve_updates} generations" if app.optimize.running else "")
            )
            if with_browser:
                probe.reset()
                if page.url == "about:blank":
                    page.goto(f"http://127.0.0.1:{server.get_port()}/")
                    page.get_by_role("slider").wait_for()
                    page.wait_for_timeout(3000)
                drawn, share = browser_scrubs(page, _scrub_frames(browser_scrubs_n, nf, rng), probe)
                results[f"browser, {condition}"] = drawn
                results[f"browser (server share), {condition}"] = share
        print("scrub latency (ms):")
        for name, ms in results.items():
            if ms.size:
                print(f"  {name:42s} n={ms.size:3d}: {_stats(ms)}")
            else:
                print(f"  {name:42s} no answered scrub")
        loaded = results.get(f"server, {LOADED}", np.array([np.inf]))
        ok = loaded.size > 0 and float(np.percentile(loaded, 95)) <= SCRUB_GOAL_MS
        print(
            f"  server p95 while optimising with a hog: {np.percentile(loaded, 95):.1f} ms "
            f"(goal <= {SCRUB_GOAL_MS:g} ms) -> {'OK' if ok else 'ABOVE GOAL'}"
        )
        return ok
    finally:
        if hog is not None:
            hog.kill()
            hog.wait()
        app.close()
        if browser is not None:
            browser.close()
        if pw is not None:
            pw.stop()
        server.stop()
        shutil.rmtree(tmp, ignore_errors=True)


# ---------------------------------------------------------------------------------------------- 4
_CURVE_PROBE = """
(() => {
  window.__startClick = null;
  window.__curveAt = null;
  document.addEventListener('click', (e) => {
    const b = e.target instanceof Element ? e.target.closest('button') : null;
    if (b && b.innerText.trim() === 'Start') window.__startClick = performance.now();
  }, true);
  function sample() {
    const tp = window.__viserTestpoints?.uplots?.[window.__curveUuid];
    const x = tp?.chart?.data?.[0];
    if (window.__startClick !== null && window.__curveAt === null && x && x.length > 0) {
      window.__curveAt = performance.now();
    }
    requestAnimationFrame(sample);
  }
  requestAnimationFrame(sample);
})();
"""
"""Stamps (page clock, ms) the click on Start and the first drawn animation frame whose live learning curve
(the uPlot of ``window.__curveUuid``, which the page mounts once the server makes it visible) holds a point."""

CURVE_CONDITIONS = ("quiet", "1 CPU hog", "1 CPU hog, optimiser at nice 0")
"""The web app's own optimiser nice (10) quiet and beside one CPU-bound process; then at nice 0 beside it, to
show what the nice costs the first point."""


def first_curve_point(repeats: int) -> None:
    """Start clicked in the page -> the live learning curve's first point drawn there, s (see the module doc)."""
    from playwright.sync_api import sync_playwright

    from nao_workbench.workbench.app import build_app
    from nao_workbench.workbench.panels import optimize as optimize_panel

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        print("no chromium: first-curve-point case skipped")
        return
    tmp = Path(tempfile.mkdtemp(prefix="bench-gui-curve-"))
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = build_app(server, store=tmp / "store", captures_dir=None, shadows=False)
    o = app.optimize
    stamps: dict[str, float] = {}
    start_run, on_generation = o.start_run, o._on_generation

    def timed_start() -> None:
        stamps["click"] = time.perf_counter()
        start_run()

    def timed_generation(g: GenerationReport) -> None:
        on_generation(g)
        stamps.setdefault("generation", time.perf_counter())

    o.start_run = timed_start  # type: ignore[method-assign]  # the Start button calls it by name
    o._on_generation = timed_generation  # type: ignore[method-assign]  # bound when a run starts
    pw = sync_playwright().start()
    browser = pw.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
    hog = None
    shipped_nice = optimize_panel.OPTIMIZER_NICE
    try:
        page = browser.new_context(viewport={"width": 1600, "height": 1000}).new_page()
        page.set_default_timeout(120_000)
        page.add_init_script(_CURVE_PROBE)
        page.goto(f"http://127.0.0.1:{server.get_port()}/")
        page.evaluate("(u) => { window.__curveUuid = u; }", widget_uuid(o.curve))
        page.get_by_role("tab", name="Optimize").click()
        start = page.get_by_role("button", name="Start", exact=True)
        start.wait_for()
        page.wait_for_timeout(3000)  # the first scene state drawn
        o.budget.value = 1_000_000  # the run ends by Stop once its first point is drawn
        print(
            f"first curve point: Start clicked in the page -> the live learning curve's first point drawn "
            f"({app.state.motion.name if app.state.motion else '?'}, {app.state.settings.config().variant()}, "
            f"pop {o.popsize.value}, N {o.num_params.value})"
        )
        results = {}
        for condition in CURVE_CONDITIONS:
            optimize_panel.OPTIMIZER_NICE = 0 if "nice 0" in condition else shipped_nice
            page_s, server_s, loads = [], [], []
            for _ in range(repeats):
                o.curve.visible = False  # the last run's curve leaves the page before the next Start
                page.wait_for_function("(u) => !window.__viserTestpoints?.uplots?.[u]", arg=widget_uuid(o.curve))
                page.evaluate("() => { window.__startClick = null; window.__curveAt = null; }")
                stamps.clear()
                if condition != "quiet":
                    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"])
                    time.sleep(1.0)
                b0, p0 = _busy_jiffies()
                w0 = time.perf_counter()
                start.click()
                page.wait_for_function("() => window.__curveAt !== null", timeout=600_000, polling=50)
                loads.append(_other_load(b0, p0, time.perf_counter() - w0))
                page_s.append(page.evaluate("() => (window.__curveAt - window.__startClick) / 1000"))
                if hog is not None:  # measured: the run winds down without it
                    hog.kill()
                    hog.wait()
                    hog = None
                while "generation" not in stamps:
                    time.sleep(0.01)
                server_s.append(stamps["generation"] - stamps["click"])
                o.stop_run()
                if not o.wait(600):
                    raise RuntimeError("Stop did not end the run")
                page.wait_for_function(
                    "() => [...document.querySelectorAll('button')].some(b => "
                    "b.innerText.trim() === 'Start' && !b.disabled)"
                )
            results[condition] = (np.array(page_s), np.array(server_s), float(np.mean(loads)))
        for condition, (pg, sv, load) in results.items():
            print(
                f"  {condition:31s} n={pg.size}: page {', '.join(f'{v:.2f}' for v in pg)} s, median {np.median(pg):.2f} s; "
                f"server share (click arrives -> first generation reported) median {np.median(sv):.2f} s; "
                f"other processes' load (the hog included) {load:.2f} cores"
            )
    finally:
        optimize_panel.OPTIMIZER_NICE = shipped_nice
        if hog is not None:
            hog.kill()
            hog.wait()
        app.close()
        browser.close()
        pw.stop()
        server.stop()
        shutil.rmtree(tmp, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=800, help="frames per frame-cost case")
    ap.add_argument("--scrubs", type=int, default=100, help="scrubs per server-side latency case")
    ap.add_argument("--browser-scrubs", type=int, default=12, help="scrubs per browser latency case")
    ap.add_argument("--curve-repeats", type=int, default=3, help="Starts per first-curve-point case")
    ap.add_argument("--no-browser", action="store_true", help="skip the browser cases")
    ap.add_argument("--only", choices=("frames", "scrub", "curve"), help="run one part")
    a = ap.parse_args(argv)
    now = datetime.datetime.now(datetime.UTC)
    print(
        f"date: {now:%Y-%m-%d %H:%M} UTC; machine: {os.cpu_count()} CPUs; "
        f"load average {' / '.join(f'{v:.2f}' for v in os.getloadavg())} (1 / 5 / 15 min)"
    )
    ok = True
    if a.only in (None, "frames"):
        ok &= frame_cost(a.frames)
    if a.only in (None, "scrub"):
        ok &= scrub_latency(a.scrubs, a.browser_scrubs, not a.no_browser)
    if a.only in (None, "curve") and not a.no_browser:
        first_curve_point(a.curve_repeats)
    print("OK" if ok else "ABOVE GOAL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
