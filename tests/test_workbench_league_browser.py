"""League runs in the web app, in headless Chromium (one server + one page): a real K1 run in the store is listed under
Results, League runs, with its verdict; Replay league run draws the K1 with its own meshes replaying the result; Show
captured brings the Nao back. No test asserts a time (see :mod:`browser_support`)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

pytestmark = pytest.mark.browser

playwright_sync = pytest.importorskip("playwright.sync_api")

from browser_support import CHROMIUM, browser_session, choose, screenshot, tab, wait_until  # noqa: E402
from league_support import slow_squat  # noqa: E402

from nao_workbench.optim.league.listing import league_dir  # noqa: E402
from nao_workbench.optim.league.problem import LeagueProblemCfg  # noqa: E402
from nao_workbench.optim.league.run import LeagueRunCfg, run_league  # noqa: E402
from nao_workbench.optim.league.verdict import DEFAULT_CRITERIA  # noqa: E402
from nao_workbench.sim.errors import WorkbenchError  # noqa: E402
from nao_workbench.sim.pd_replay import PDReplayEngine  # noqa: E402
from nao_workbench.workbench.track import drawn_geoms  # noqa: E402

if CHROMIUM is None:
    pytest.skip("Debian chromium not installed (apt-get install -y chromium)", allow_module_level=True)

RUN = "squat-booster-k1-s1"


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    store = tmp_path_factory.mktemp("store")
    engine = PDReplayEngine("booster-k1", nthread=2)
    cfg = LeagueRunCfg(problem=LeagueProblemCfg(worlds=2), evals=8, popsize=4, seed=1)
    criteria = replace(DEFAULT_CRITERIA, margin_replays=10)  # the panel, not the margin's size, is tested here
    run_league(
        slow_squat("booster-k1"), cfg, out=league_dir(store) / RUN, engine=engine, name="squat", criteria=criteria
    )
    engine.close()
    with browser_session(store) as env:
        env["k1"] = PDReplayEngine("booster-k1", nthread=1).model
        yield env


def _view(path):
    from PIL import Image

    img = np.asarray(Image.open(path).convert("RGB")).astype(int)
    return img[:, : int(img.shape[1] * 0.6)]  # the 3-D view, left of the control panel


def test_a_league_run_is_shown_on_its_robot_and_the_nao_comes_back(env):
    page, app, k1 = env["page"], env["app"], env["k1"]
    page.get_by_role("button", name="Play").wait_for()
    wait_until(lambda: app.player.track is not None, what="the demo motion on the Nao")
    nao = app.scene.model
    before = _view(screenshot(page, "league-before"))
    tab(page, "Results")
    page.get_by_text("League runs", exact=True).click()  # the folder, closed at first, opens
    page.get_by_text("squat, seed 1", exact=False).first.wait_for()  # the picked run's verdict, in words
    page.get_by_text("not played on the real server yet", exact=False).first.wait_for()
    page.get_by_role("button", name="Replay league run").click()
    wait_until(lambda: app.state.shown == "league run", what="the league run shown")
    track = app.player.track
    assert track.label == f"league {RUN}" and app.scene.model is not nao
    assert (app.scene.model.ngeom, app.scene.model.nmesh) == (k1.ngeom, k1.nmesh) != (nao.ngeom, nao.nmesh)
    geoms = drawn_geoms(app.scene.model)
    assert track.robot_geom_pos.shape[1] == len(geoms) and any(app.scene.model.geom_type[g] == 7 for g in geoms)
    assert not track.fallen and track.motion_frames == 60  # the K1 keeps the squat; the timeline knows its motion
    app.player.seek(30)  # the knees at their deepest
    page.get_by_text(f"league {RUN}", exact=False).first.wait_for()  # the timeline names what is shown
    after = _view(screenshot(page, "league-k1"))
    changed = np.abs(after - before).sum(axis=2) > 60
    assert changed.mean() > 0.01, f"the view hardly changed ({changed.mean():.3%} of its pixels)"
    with pytest.raises(WorkbenchError, match="a league run is shown"):
        app.display.compare_with("captured")  # a Nao beside a Booster is refused, in words
    choose(page, "Show", "captured")
    wait_until(lambda: app.state.shown == "captured" and app.scene.model.ngeom == nao.ngeom, what="the Nao back")
    assert app.player.track.motion_frames is None and not app.last_error
