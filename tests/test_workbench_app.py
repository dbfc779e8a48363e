"""The web app without a browser: build_app on a viser server (port 0), callbacks fired by setting `.value`."""

from __future__ import annotations

import io
import shlex
import time
import zipfile
from types import SimpleNamespace

import numpy as np
import pytest
import viser

from nao_workbench.export import read_dense_csv
from nao_workbench.mapping.demo import DEMO_MOTIONS, demo_skeleton
from nao_workbench.optim.methods import method_of
from nao_workbench.optim.request import request_from_args
from nao_workbench.workbench.app import DEFAULT_HOST, build_app
from nao_workbench.workbench.cli import COMMANDS, build_parser
from nao_workbench.workbench.panels.results import label_doubts
from nao_workbench.workbench.workspace import sanitise_filename


@pytest.fixture(scope="module")
def server():
    s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield s
    s.stop()


@pytest.fixture(scope="module")
def app(server, tmp_path_factory):
    store = tmp_path_factory.mktemp("store")
    a = build_app(server, store=store, captures_dir=None, upload_limit=200_000)
    yield a
    a.close()


def _load_short_kick(app, end=1.0):
    app.motion.source.value = "demo:kick"
    app.motion.start.value = 0.0
    app.motion.end.value = end
    app.motion.load.value = True


class _Upload:
    def __init__(self, name, content):
        self.name, self.content = name, content


def _fake_upload(app, name, content):
    ev = SimpleNamespace(client=None, client_id=None, target=SimpleNamespace(value=_Upload(name, content)))
    app.run_guarded(ev, "Upload", lambda: app.motion._on_upload(ev))


def test_serve_is_a_command_listening_locally_by_default():
    assert "serve" in COMMANDS and {"demo", "export", "optimize", "runs"} <= set(COMMANDS)
    args = build_parser().parse_args(["serve"])
    assert args.host == DEFAULT_HOST == "127.0.0.1"
    assert args.port == 8080 and args.captures == []


def test_demo_skeletons_are_deterministic_adult_kinect_like():
    for name in DEMO_MOTIONS:
        a, b = demo_skeleton(name, seed=3), demo_skeleton(name, seed=3)
        assert a.fps == 30.0 and a.positions.shape[1:] == (15, 3)
        assert np.array_equal(a.positions, b.positions)
        clean = demo_skeleton(name, noise=0.0)
        jitter = np.abs(a.positions - clean.positions)
        assert 0.003 < jitter.mean() < 0.03  # a few cm of noise at most
        assert 1.5 < clean.positions[0, 0, 2] < 1.7  # head joint of a ~1.75 m adult
    assert not np.array_equal(demo_skeleton("kick", seed=1).positions, demo_skeleton("kick", seed=2).positions)


def test_starts_with_a_demo_and_plays(app):
    assert app.state.motion is not None and app.player.num_frames > 100
    app.timeline.time.value = 0.0
    p0 = app.scene.torso_position()
    button = app.timeline.play_pause
    assert button.label == "Play" and not app.player.playing
    button.value = True  # one button: a click plays, and it then says Pause
    assert app.player.playing and button.label == "Pause"
    time.sleep(0.6)
    button.value = True
    assert not app.player.playing and button.label == "Play"
    assert app.player.frame_index > 5
    assert not np.allclose(p0, app.scene.torso_position())


def test_scrub_speed_and_toggles(app):
    app.timeline.time.value = 0.8  # s: frame 40 at 50 Hz
    assert app.player.frame_index == 40
    app.view.speed.value = "0.25x"  # speed, loop and the drawing toggles are the View tab's
    assert app.player.speed == 0.25
    app.view.speed.value = "1x"
    app.view.loop.value = False
    assert not app.player.loop
    app.view.loop.value = True
    app.view.beside.value = True
    assert app.scene.skeleton_beside
    app.view.beside.value = False
    app.view.ghost.value = False
    assert not app.scene.ghost_root.visible
    app.view.ghost.value = True


def test_bad_input_shows_a_message_and_keeps_running(app):
    app.motion.start.value = 2.0
    app.motion.end.value = 1.0
    app.motion.load.value = True
    assert "empty segment" in app.last_error and "Error" in app.messages.content
    app.optimize.num_params.value = 99
    app.optimize.start.value = True
    assert "1..30" in app.last_error
    app.optimize.num_params.value = 8
    _fake_upload(app, "../../etc/notes.bvh", b"this is not a capture at all\n")
    assert "not a capture" in app.last_error
    _fake_upload(app, "big.csv", b"x" * 300_000)
    assert "limited" in app.last_error
    assert not (app.store.root / "uploads" / "notes.bvh").exists()
    assert app.player.num_frames > 0  # still serving the previous motion


def test_sanitise_filename():
    assert sanitise_filename("../../etc/pass wd.bvh") == "pass_wd.bvh"
    assert sanitise_filename("..") == "upload"
    assert "/" not in sanitise_filename("a/b\\c.txt")


def test_the_ankles_follow_the_method_as_on_the_command_line(app):
    """Choosing paper maps the loaded capture again with ankles 0 (issue 22: one mapping per method
    everywhere); back to ours, sole-parallel again; a Start would run on what is shown."""
    _load_short_kick(app)
    assert app.state.spec.mapping.sole_parallel is True, app.last_error  # ours, the default
    app.optimize.method.value = "paper"
    assert app.state.spec.mapping.sole_parallel is False and app.motion.sole.value is False, app.last_error
    assert app.state.motion.meta["mapping"]["options"]["sole_parallel"] is False
    assert method_of(app.state.settings.config()) == "paper"
    app.optimize.method.value = "ours"
    assert app.state.spec.mapping.sole_parallel is True and app.motion.sole.value is True, app.last_error


def test_segment_end_says_where_the_whole_clip_ends(app):
    """Issue 23, 12: "Segment end (s)" shows the clip's end for the whole clip (it was empty), follows the next
    clip while it means the whole clip, keeps a typed end, and the clip's end typed is the whole clip."""
    m = app.motion
    m.end.value = ""
    for demo, end in (("demo:leg_lift", "5.00"), ("demo:kick", "4.00")):
        m.source.value = demo
        assert m.end.value == end, (demo, m.end.value)
        assert m.spec().end is None  # the whole clip: loaded without an end
    m.end.value = "2"
    assert m.spec().end == 2.0 and tuple(m.segment.value) == (0.0, 2.0)
    m.source.value = "demo:leg_lift"
    assert m.end.value == "2"  # a typed end stays
    m.end.value = "5.00"
    assert m.spec().end is None and m.segment.value[1] == m.clip
    m.source.value = "demo:kick"  # the clip's end typed is the whole clip: the next clip's end follows
    assert m.end.value == "4.00" and m.spec().end is None


@pytest.mark.slow
def test_run_streams_stops_labels_and_exports(app, server, tmp_path_factory):
    _load_short_kick(app)
    assert app.state.motion.num_frames == 51, app.last_error
    o = app.optimize
    o.algorithm.value = "CMA-ES"
    o.popsize.value = 8
    o.budget.value = 1_000_000  # only Stop can end it
    o.num_params.value = 4
    o.start.value = True
    assert o.running, app.last_error
    o.start.value = True  # a second Start is refused
    assert "already optimizing" in app.last_error
    deadline = time.time() + 60
    while o.curve_updates < 3 and time.time() < deadline:
        time.sleep(0.05)
    assert o.curve_updates >= 3
    assert len(o.curve.data[0]) >= 3
    o.replay_best.value = True
    assert app.player.track.label.startswith("best so far"), app.last_error
    t0 = time.time()
    o.stop.value = True
    assert o.wait(120.0), "Stop did not end the run"  # a limit for a broken Stop, not a speed test
    print(f"Stop ended the run in {time.time() - t0:.2f} s")
    runs = app.store.list_runs()
    assert runs and runs[0].status == "stopped" and runs[0].evaluations < 1_000_000
    rid = runs[0].id
    assert app.results.run.value == rid
    app.results.replay.value = True
    assert app.player.track.label == f"run {rid}", app.last_error
    assert rid in app.results.table.content and "CMA-ES" in app.results.summary.content
    # export (unlabelled -> warning in the page)
    name, data, notes = app.results.export_bytes(rid, "csv")
    assert name == f"{rid}.csv.zip"  # the CSV and its JSON sidecar in one download
    out = tmp_path_factory.mktemp("exp")
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        assert sorted(z.namelist()) == [f"{rid}.csv", f"{rid}.csv.json"]
        z.extractall(out)
    m = read_dense_csv(out / f"{rid}.csv")
    assert m.num_frames == 51
    app.results.export.value = True
    assert "unlabelled" in app.results.export_status.content
    assert "Warning" in app.messages.content and "Error" not in app.messages.content  # a warning, not an error
    # the command line of the run parses to the run's settings (the browser test runs one and compares)
    args = build_parser().parse_args(shlex.split(app.results.command.value)[1:])
    assert args.command == "optimize" and args.source == "demo:kick" and (args.start, args.end) == (None, 1.0)
    assert request_from_args(args).config() == runs[0].config  # every setting, through the one request type
    assert args.method == runs[0].config.method() == "ours"
    # label, then a second app on the same store sees it
    app.results.label.value = "success"
    app.results.note.value = "clean kick"
    app.results.save_label.value = True
    if label_doubts(app.store.get_run(rid)):  # a short run that falls or fails the success test: asked first
        assert app.results.pending == (rid, "success", "clean kick") and app.store.get_run(rid).label is None
        app.results.confirm(True)
    assert app.store.get_run(rid).label == "success"
    s2 = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        app2 = build_app(s2, store=app.store.root, load_initial=False)
        assert app2.results.run.value == rid
        assert app2.results.label.value == "success" and app2.results.note.value == "clean kick"
        assert "100% of 1" in app2.results.summary.content
        app2.close()
    finally:
        s2.stop()


def test_the_motion_tab_says_what_the_robot_cannot_do(app, mocap_dir):
    """A loaded capture that spins on its feet (the catalogue kick, 364 deg) is said in the Motion tab before any run,
    as `optimize` says it; loading a demo that the robot can do takes the note away."""
    from nao_workbench.mapping.retarget import MappingOptions
    from nao_workbench.mapping.source import SourceSpec, load_source

    spec = SourceSpec(
        str(mocap_dir / "bandai-namco" / "dataset-1_kick_normal_001.bvh"),
        start=1.2,
        end=3.4,
        mapping=MappingOptions(sole_parallel=True),
    )
    app.state.set_motion(load_source(spec), spec)
    app.motion.describe()
    assert "the robot cannot reproduce this:** turns 36" in app.motion.info.content
    assert "Segment start 2.52 s" in app.motion.info.content
    _load_short_kick(app)
    assert app.state.motion.name == "demo:kick"
    app.motion.describe()
    assert "cannot reproduce" not in app.motion.info.content
