"""Motion panel: pick a demo or a capture (server folder or upload), the segment (two handles on the
capture's own timeline, or typed seconds), the mapping options; load it.

"Segment end (s)" always says where the segment ends: the clip's end (e.g. "4.00") when the whole clip is
chosen, never an empty field (it read as "no end"). An end equal to the clip's end, as shown (to 0.01 s),
is the whole clip (a load without an end, as ``--end`` left out); empty and 0 still mean the same."""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import viser

from nao_workbench.mapping.bvh import JointSource
from nao_workbench.mapping.demo import DEMO_MOTIONS, DEMO_PREFIX
from nao_workbench.mapping.retarget import MappingOptions
from nao_workbench.mapping.source import SourceSpec, is_motion_file
from nao_workbench.optim.methods import DEFAULT_METHOD, get_method
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.files.limits import format_bytes
from nao_workbench.workbench.display import Display
from nao_workbench.workbench.state import WorkbenchState
from nao_workbench.workbench.verdict import feasibility_text
from nao_workbench.workbench.viser_private import set_slider_marks
from nao_workbench.workbench.workspace import list_capture_files, store_upload

__all__ = ["MotionPanel", "clip_duration", "end_text", "parse_seconds", "START_LABEL", "END_LABEL"]

START_LABEL = "Segment start (s)"
END_LABEL = "Segment end (s)"
SEGMENT_STEP = 0.02
"""s: the segment handles' step (one 50 Hz frame)."""
_CLIP_SLACK = 1e-3
"""s: an end this close past the clip's last frame is the clip's end (rounding of a typed or dragged value)."""
_END_SHOWN = 0.005
"""s: an end this close to the clip's end is the clip's end as the field shows it (two decimals): the whole clip."""


def end_text(clip: float) -> str:
    """What "Segment end (s)" shows for the whole clip of ``clip`` s: its end, to 0.01 s."""
    return f"{clip:.2f}"


def clip_duration(source: str, joint_map: Mapping[str, JointSource] | None = None) -> float | None:
    """The time of the last frame of ``source`` in its own clock, s (None: a video, whose length needs its pose pass)."""
    from nao_workbench.mapping.capture import detect_format, read_capture
    from nao_workbench.mapping.demo import demo_skeleton
    from nao_workbench.mapping.source import is_motion_file
    from nao_workbench.mapping.video import VIDEO_FORMATS
    from nao_workbench.sim.motion import Motion

    if source.startswith(DEMO_PREFIX):
        return float(demo_skeleton(source[len(DEMO_PREFIX) :]).times[-1])
    path = Path(source)
    if is_motion_file(path):
        return Motion.load(path).duration
    if detect_format(path) in VIDEO_FORMATS:
        return None
    return float(read_capture(path, joint_map=joint_map).times[-1])


def parse_seconds(value: Any, label: str) -> float | None:
    """A segment field's value as seconds >= 0 (None: empty); the error names the field and what it holds."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        v = float(value)
    else:
        text = str(value).strip()
        if not text:
            return None
        try:
            v = float(text)
        except ValueError:
            raise WorkbenchError(
                f"{label}: {text!r} is not a number of seconds (e.g. 1.5; empty = the whole clip)"
            ) from None
    if not math.isfinite(v):
        raise WorkbenchError(f"{label}: {value!r} is not a finite number of seconds")
    if v < 0:
        raise WorkbenchError(f"{label}: {v:g} s is before the start of the capture; give a time >= 0 s")
    return v


class MotionPanel:
    def __init__(
        self,
        server: viser.ViserServer,
        state: WorkbenchState,
        display: Display,
        *,
        captures_dir: Path | None,
        initial_sources: list[str],
        uploads_dir: Path,
        upload_limit: int,
        joint_map: Mapping[str, JointSource] | None = None,
    ) -> None:
        self.state, self.display = state, display
        self._joint_maps: dict[str, Mapping[str, JointSource]] = {}  # source -> its joint map (serve --joint-map)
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
            if joint_map is not None:
                self._joint_maps[str(p.resolve())] = joint_map
        if captures_dir is not None:  # list_capture_files(None) is empty
            for rel in list_capture_files(captures_dir):
                self._paths.setdefault(f"captures: {rel}", str(captures_dir / rel))
        if uploads_dir.is_dir():
            for f in sorted(uploads_dir.iterdir()):
                if f.is_file() and not f.name.startswith("."):  # dot files: uploads being validated
                    self._paths.setdefault(f"upload: {f.name}", str(f))
        first = (
            f"file: {Path(initial_sources[0]).name}" if initial_sources else f"{DEMO_PREFIX}{next(iter(DEMO_MOTIONS))}"
        )
        gui = server.gui
        self.source = gui.add_dropdown(
            "Capture",
            options=tuple(self._paths),
            initial_value=first,
            hint="demo motions, "
            + ("the capture files the server offers" if captures_dir is not None else "no capture folder")
            + ", and uploads",
        )
        self.upload = gui.add_upload_button(
            "Upload capture",
            icon=viser.Icon.UPLOAD,
            hint=f"BVH, CAD-60 .txt, CSV, NPZ or a video (the video extra); at most {format_bytes(self.upload_limit)}",
        )
        self._clips: dict[str, float | None] = {}  # source -> clip length (s), probed once
        self._from_handles = False  # the handles are writing the fields (both change at once: no check between)
        self.segment = gui.add_multi_slider(
            "Segment",
            min=0.0,
            max=1.0,
            step=SEGMENT_STEP,
            initial_value=(0.0, 1.0),
            min_range=2 * SEGMENT_STEP,
            hint="drag the handles: the part of the capture to load, s in its own clock",
        )
        self.start = gui.add_text(
            START_LABEL, initial_value="0", hint="s in the capture's clock; empty or 0 = from its start"
        )
        self.end = gui.add_text(
            END_LABEL,
            initial_value="",
            hint="s in the capture's clock; the clip's end (shown when the whole clip is chosen), empty or 0 = to "
            "the end of the capture",
        )
        self._whole_end: str | None = None  # the end text last written for the whole clip
        self.segment_info = gui.add_markdown("")
        self.smooth = gui.add_number(
            "Low-pass (Hz)",
            initial_value=0.0,
            min=0.0,
            max=25.0,
            step=0.5,
            hint="zero-phase Butterworth before mapping; 6 Hz suits Kinect noise; 0 = off",
        )
        self.sole = gui.add_checkbox(
            "Sole-parallel ankles",
            initial_value=get_method(DEFAULT_METHOD).sole_parallel,
            hint="soles kept parallel to the ground (the 'ours' method); off: ankles 0, the paper's mapping",
        )
        self.shared = gui.add_checkbox("Shared HipYawPitch", initial_value=False)
        self.load = gui.add_button("Load motion", icon=viser.Icon.DOWNLOAD, color="blue")
        self.info = gui.add_markdown("")

        self.load.on_click(state.callback("Load motion", lambda _ev: self.load_selected()))
        self.upload.on_upload(state.callback("Upload", self._on_upload))
        self.start.on_update(state.callback("Motion", lambda _ev: self._on_field()))
        self.end.on_update(state.callback("Motion", lambda _ev: self._on_field()))
        self.segment.on_update(state.callback("Motion", lambda _ev: self._on_handles()))
        self.source.on_update(state.callback("Capture", lambda _ev: self._probe_clip()))
        state.subscribe("motion", self.follow_motion)
        state.subscribe("motion", self.describe)
        self._method = state.settings.method
        state.subscribe("settings", self.follow_method)
        state.guard(None, "Capture", self._probe_clip)

    # ------------------------------------------------------------------ segment
    @property
    def clip(self) -> float | None:
        """Length of the selected capture's clock, s (None: not known before loading, a video)."""
        return self._clips.get(self._paths.get(str(self.source.value), ""))

    def segment_values(self) -> tuple[float | None, float | None]:
        """(start, end) typed in the fields, s (None: from the start / to the end); a WorkbenchError names a
        field holding no time, a negative one, an end before the start or a time beyond the clip."""
        start = parse_seconds(self.start.value, START_LABEL)
        # the end written for a whole clip is the whole clip, also while a new capture's length is being read (a
        # Load motion clicked meanwhile runs beside the probe: it must not take the last clip's end as a segment)
        whole = self._whole_end is not None and str(self.end.value).strip() == self._whole_end
        end = None if whole else parse_seconds(self.end.value, END_LABEL)
        start = start or None  # 0 = from the start
        end = end or None  # 0 = to the end
        clip = self.clip
        if clip is not None:
            if end is not None and abs(end - clip) <= _END_SHOWN:
                end = None  # the clip's end, as the field shows it: the whole clip
            if start is not None and start >= clip:
                raise WorkbenchError(f"{START_LABEL}: {start:g} s is beyond the clip, which ends at {clip:.2f} s")
            if end is not None and end > clip + _CLIP_SLACK:
                raise WorkbenchError(f"{END_LABEL}: {end:g} s is beyond the clip, which ends at {clip:.2f} s")
        if start is not None and end is not None and not start < end:
            raise WorkbenchError(f"{END_LABEL}: {end:g} s is not after the segment start ({start:g} s); empty segment")
        return start, end

    def _describe_segment(self) -> None:
        clip = self.clip
        try:
            start, end = self.segment_values()
        except WorkbenchError as e:
            self.segment_info.content = f"**⚠ {e}**"
            return
        a = start or 0.0
        if clip is None:
            to = f"{end:.2f} s" if end is not None else "the end"
            self.segment_info.content = f"segment {a:.2f} s – {to} (the clip's length is known once loaded)"
            return
        b = min(end, clip) if end is not None else clip
        self.segment_info.content = f"segment **{a:.2f}–{b:.2f} s** ({b - a:.2f} s) of a **{clip:.2f} s** clip"

    def _on_field(self) -> None:
        """A typed start or end: checked at once (the message names the field); the handles follow a valid one."""
        if self._from_handles:
            return
        try:
            start, end = self.segment_values()
        finally:
            self._describe_segment()
        clip = self.clip
        if clip is not None:
            if end is None and str(self.end.value).strip():  # the clip's end typed: the whole clip, the next one's too
                self._whole_end = str(self.end.value).strip()
            handles = (start or 0.0, min(end, clip) if end is not None else clip)
            if tuple(self.segment.value) != handles:
                self.segment.value = handles

    def _on_handles(self) -> None:
        """Dragged handles write the fields (the clip's end as its end: to the end); fields that already say the
        same times are left as typed."""
        clip = self.clip
        if clip is None:
            return
        a, b = (float(v) for v in self.segment.value)
        try:
            start, end = self.segment_values()
            same = abs((start or 0.0) - a) < 1e-6 and abs((end if end is not None else clip) - b) < 1e-6
        except WorkbenchError:
            same = False
        if not same:
            self._from_handles = True
            try:
                self.start.value = "0" if a <= 0 else f"{a:.2f}"
                self.end.value = self._end_of_whole(clip) if b >= clip - SEGMENT_STEP / 2 else f"{b:.2f}"
            finally:
                self._from_handles = False
        self._describe_segment()

    def _end_of_whole(self, clip: float | None) -> str:
        """The end text of the whole clip (its end; empty while the length is unknown), remembered as such."""
        self._whole_end = end_text(clip) if clip is not None else ""
        return self._whole_end

    def _means_whole_clip(self) -> bool:
        """The end field says "to the end": empty, 0, or the end last written for a whole clip (another clip's)."""
        text = str(self.end.value).strip()
        if text == self._whole_end:
            return True
        try:
            return not parse_seconds(text, END_LABEL)
        except WorkbenchError:
            return False  # typed nonsense stays, and its message

    def _probe_clip(self) -> None:
        """Read the selected capture's length once, put the handles on its timeline, and show its end in
        "Segment end (s)" when the whole clip is chosen."""
        src = self._paths.get(str(self.source.value))
        if src is None:
            return
        if src not in self._clips:
            try:
                self._clips[src] = clip_duration(src, self._joint_maps.get(src))
            except WorkbenchError:
                self._clips[src] = None  # Load motion says what is wrong with the file
        clip = self._clips[src]
        if self._means_whole_clip():
            self._from_handles = True  # the handles are set below
            try:
                self.end.value = self._end_of_whole(clip)
            finally:
                self._from_handles = False
        self.segment.disabled = clip is None
        if clip is not None:
            clip = max(clip, 2 * SEGMENT_STEP)
            self.segment.max = clip
            # viser sets marks only at creation: the private prop; the end's time is in the text below (a label
            # at the right end is cut off by the panel's edge)
            set_slider_marks(self.segment, [(0.0, "0 s"), (clip, None)])
            try:
                start, end = self.segment_values()
            except WorkbenchError:
                start, end = None, None
            handles = (min(start or 0.0, clip - 2 * SEGMENT_STEP), min(end, clip) if end is not None else clip)
            if tuple(self.segment.value) != handles:
                self.segment.value = handles
        self._describe_segment()

    # ------------------------------------------------------------------ actions
    def spec(self) -> SourceSpec:
        label = self.source.value
        if label not in self._paths:
            raise WorkbenchError(f"unknown capture {label!r}")
        start, end = self.segment_values()
        smooth = float(self.smooth.value)
        if not 0 <= smooth <= 25:
            raise WorkbenchError(f"low-pass cut-off must be within 0..25 Hz (0 = off), got {smooth:g}")
        return SourceSpec(
            source=self._paths[label],
            start=start,
            end=end,
            mapping=MappingOptions(sole_parallel=bool(self.sole.value), shared_hip_yaw_pitch=bool(self.shared.value)),
            smooth_hz=smooth or None,
            joint_map=self._joint_maps.get(self._paths[label]),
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

    def follow_method(self) -> None:
        """The ankles follow the method, as on the command line (``ours``: sole-parallel, ``paper``: 0): a new
        method sets the checkbox to its ankles and maps a loaded capture again with them, so what is shown
        and what Start optimises is the method's mapping (the checkbox still overrides it afterwards)."""
        method = self.state.settings.method
        if method == self._method:
            return
        self._method = method
        sole = get_method(method).sole_parallel
        if bool(self.sole.value) == sole:
            return
        self.sole.value = sole
        spec = self.state.spec
        if spec is None or spec.mapping.sole_parallel == sole or is_motion_file(Path(spec.source)):
            return
        again = replace(spec, mapping=replace(spec.mapping, sole_parallel=sole))
        if self.state.guard(None, "Method", lambda: self.display.load(again)):
            self.state.post(
                f"mapped **{spec.source}** again with {'sole-parallel ankles' if sole else 'ankles at 0'},"
                f" as {method} maps"
            )

    def follow_motion(self) -> None:
        """A motion made current elsewhere (a run's own, by Results or Replay best so far): Capture, the segment
        and the mapping options are set to the ones it was loaded with, so the tab says what is loaded and
        Load motion loads it again (a motion loaded by this panel has a spec: nothing to do)."""
        m = self.state.motion
        if m is None or self.state.spec is not None:
            return
        src = str(m.meta.get("source") or m.name)
        label = next((lb for lb, p in self._paths.items() if p == src), None)
        if label is None:
            label = next((lb for lb, p in self._paths.items() if Path(p).name == Path(src).name), None)
        if label is None:
            return  # not offered (an upload since removed): the info line says what is loaded
        seg = m.meta.get("segment", {}) if isinstance(m.meta.get("segment"), dict) else {}
        demo = src.startswith(DEMO_PREFIX)
        start = seg.get("start") if seg.get("start") is not None else (seg.get("first_frame_s") if demo else None)
        end = seg.get("end") if seg.get("end") is not None else (seg.get("last_frame_s") if demo else None)
        mapping = m.meta.get("mapping", {}) if isinstance(m.meta.get("mapping"), dict) else {}
        options = mapping.get("options", {}) if isinstance(mapping.get("options"), dict) else {}
        self._from_handles = True  # the fields and handles are written together: no check between
        try:
            self.source.value = label
            self.start.value = f"{float(start):.2f}" if start else "0"
            self.end.value = f"{float(end):.2f}" if end else ""
            if "sole_parallel" in options:
                self.sole.value = bool(options["sole_parallel"])
            if "shared_hip_yaw_pitch" in options:
                self.shared.value = bool(options["shared_hip_yaw_pitch"])
        finally:
            self._from_handles = False
        self._probe_clip()
        clip = self.clip
        if clip is not None and end is not None and float(end) >= clip - SEGMENT_STEP / 2:
            self.end.value = self._end_of_whole(clip)  # to the end

    def describe(self) -> None:
        m = self.state.motion
        if m is None:
            self.info.content = ""
            return
        seg = m.meta.get("segment", {}) or {}
        mapping = m.meta.get("mapping", {}) if isinstance(m.meta.get("mapping"), dict) else {}
        clamp = mapping.get("clamp", {}) if isinstance(mapping.get("clamp"), dict) else {}
        clamped = (
            ", ".join(
                sorted(j for j, r in clamp.items() if isinstance(r, dict) and r.get("max_excursion_rad", 0) > 1e-6)
            )
            or "none"
        )
        span = ""
        if "first_frame_s" in seg:
            span = f"; capture time {seg['first_frame_s']:.2f}–{seg['last_frame_s']:.2f} s"
        self.info.content = (
            f"**{m.name}** — {m.num_frames} frames, {m.duration:.2f} s at {m.fps:g} Hz{span}"
            f"  \nclamped joints: {clamped}" + (f"; mapped to robot {mapping['robot']}" if mapping.get("robot") else "")
        )
        cannot = feasibility_text(m)  # what the robot cannot do, said before any run (as optimize says it)
        if cannot:
            self.info.content += "  \n" + cannot

    def _on_upload(self, ev: viser.GuiEvent) -> None:
        f = ev.target.value
        path = store_upload(self.uploads_dir, f.name, f.content, self.upload_limit)  # temporary name, then renamed
        label = f"upload: {path.name}"
        with self._lock:
            self._paths[label] = str(path)
            self.source.options = tuple(self._paths)
        self.start.value = "0"
        self.end.value = ""
        self.source.value = label
        self._probe_clip()
        self.load_selected()
