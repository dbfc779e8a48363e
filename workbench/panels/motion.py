"""Motion panel: pick a demo or a capture (server folder or upload), the segment, the mapping options; load it."""

from __future__ import annotations

import threading
from pathlib import Path

import viser

from nao_workbench.mapping.demo import DEMO_MOTIONS, DEMO_PREFIX
from nao_workbench.mapping.retarget import MappingOptions
from nao_workbench.mapping.source import SourceSpec
from nao_workbench.optim.methods import DEFAULT_METHOD, get_method
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.limits import format_bytes
from nao_workbench.workbench.display import Display
from nao_workbench.workbench.state import WorkbenchState
from nao_workbench.workbench.workspace import list_capture_files, store_upload

__all__ = ["MotionPanel"]


class MotionPanel:
    def __init__(self, server: viser.ViserServer, state: WorkbenchState, display: Display, *,
                 captures_dir: Path | None, initial_sources: list[str], uploads_dir: Path, upload_limit: int) -> None:
        self.state, self.display = state, display
        self.captures_dir = captures_dir
        self.uploads_dir = uploads_dir
        self.upload_limit = int(upload_limit)
        self._lock = threading.Lock()
        self._paths: dict[str, str] = {}  # option label -> source (demo:... or a file path)
        for name in DEMO_MOTIONS:
            self._paths[f"{DEMO_PREFIX}{name}"] = f"{DEMO_PREFIX}{name}"
        for src in initial_sources:
            p = Path(src)
            self._paths[f"file: {p.name}"] = str(p.resolve())
        if captures_dir is not None:  # list_capture_files(None) is empty
            for rel in list_capture_files(captures_dir):
                self._paths.setdefault(f"captures: {rel}", str(captures_dir / rel))
        if uploads_dir.is_dir():
            for f in sorted(uploads_dir.iterdir()):
                if f.is_file() and not f.name.startswith("."):  # dot files: uploads being validated
                    self._paths.setdefault(f"upload: {f.name}", str(f))
        first = f"file: {Path(initial_sources[0]).name}" if initial_sources else f"{DEMO_PREFIX}{next(iter(DEMO_MOTIONS))}"
        gui = server.gui
        self.source = gui.add_dropdown("Capture", options=tuple(self._paths), initial_value=first,
                                       hint=f"demo motions, files under {captures_dir or '(no captures folder)'}, and uploads")
        self.upload = gui.add_upload_button("Upload capture", icon=viser.Icon.UPLOAD,
                                            hint=f"BVH, CAD-60 .txt, CSV, NPZ or a video (the video extra); at most {format_bytes(self.upload_limit)}")
        self.start = gui.add_number("Segment start (s)", initial_value=0.0, min=0.0, step=0.1)
        self.end = gui.add_number("Segment end (s)", initial_value=0.0, min=0.0, step=0.1, hint="0 = to the end of the capture")
        self.smooth = gui.add_number("Low-pass (Hz)", initial_value=0.0, min=0.0, max=25.0, step=0.5,
                                     hint="zero-phase Butterworth before mapping; 6 Hz suits Kinect noise; 0 = off")
        self.sole = gui.add_checkbox("Sole-parallel ankles", initial_value=get_method(DEFAULT_METHOD).sole_parallel,
                                     hint="soles kept parallel to the ground (the 'ours' method); off: ankles 0, the paper's mapping")
        self.shared = gui.add_checkbox("Shared HipYawPitch", initial_value=False)
        self.load = gui.add_button("Load motion", icon=viser.Icon.DOWNLOAD, color="blue")
        self.info = gui.add_markdown("")

        # viser types click and upload handlers as returning None; state.guard's bool is not needed here
        def on_load(ev: viser.GuiEvent) -> None:
            state.guard(ev, "Load motion", self.load_selected)

        def on_upload(ev: viser.GuiEvent) -> None:
            state.guard(ev, "Upload", lambda: self._on_upload(ev))

        self.load.on_click(on_load)
        self.upload.on_upload(on_upload)
        state.subscribe("motion", self.describe)

    # ------------------------------------------------------------------ actions
    def spec(self) -> SourceSpec:
        label = self.source.value
        if label not in self._paths:
            raise WorkbenchError(f"unknown capture {label!r}")
        start, end = float(self.start.value), float(self.end.value)
        if start < 0 or end < 0:
            raise WorkbenchError("segment start and end must be >= 0 s")
        if end > 0 and not start < end:
            raise WorkbenchError(f"empty segment: start ({start:g} s) must be before end ({end:g} s)")
        smooth = float(self.smooth.value)
        if not 0 <= smooth <= 25:
            raise WorkbenchError(f"low-pass cut-off must be within 0..25 Hz (0 = off), got {smooth:g}")
        return SourceSpec(
            source=self._paths[label], start=start if start > 0 else None, end=end if end > 0 else None,
            mapping=MappingOptions(sole_parallel=bool(self.sole.value), shared_hip_yaw_pitch=bool(self.shared.value)),
            smooth_hz=smooth or None,
        )

    def load_selected(self) -> None:
        spec = self.spec()
        self.load.disabled = True
        self.info.content = f"*loading {self.source.value} …*"
        try:
            self.display.load(spec)
        except BaseException:
            self.describe()
            raise
        finally:
            self.load.disabled = False

    def describe(self) -> None:
        m = self.state.motion
        if m is None:
            self.info.content = ""
            return
        seg = m.meta.get("segment", {}) or {}
        mapping = m.meta.get("mapping", {}) if isinstance(m.meta.get("mapping"), dict) else {}
        clamp = mapping.get("clamp", {}) if isinstance(mapping.get("clamp"), dict) else {}
        clamped = ", ".join(sorted(j for j, r in clamp.items() if isinstance(r, dict) and r.get("max_excursion_rad", 0) > 1e-6)) or "none"
        span = ""
        if "first_frame_s" in seg:
            span = f"; capture time {seg['first_frame_s']:.2f}–{seg['last_frame_s']:.2f} s"
        self.info.content = (
            f"**{m.name}** — {m.num_frames} frames, {m.duration:.2f} s at {m.fps:g} Hz{span}"
            f"  \nclamped joints: {clamped}"
        )

    def _on_upload(self, ev: viser.GuiEvent) -> None:
        f = ev.target.value
        path = store_upload(self.uploads_dir, f.name, f.content, self.upload_limit)  # temporary name, then renamed
        label = f"upload: {path.name}"
        with self._lock:
            self._paths[label] = str(path)
            self.source.options = tuple(self._paths)
        self.source.value = label
        self.start.value = 0.0
        self.end.value = 0.0
        self.load_selected()
