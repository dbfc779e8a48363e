"""The web app's view size parsing (pure, no browser): see also tests/test_workbench_compare_browser.py."""


def test_viewport_size_reports_parse_strictly():
    """A page's view size report (:mod:`workbench.viewport_size`): CSS width x height, optionally the tab's mark;
    anything else is no size (the presets then use the camera's canvas pixels)."""
    from nao_workbench.workbench.viewport_size import parse_size

    assert parse_size("1100x720") == (1100, 720)
    assert parse_size(" 1600x1000 k3x9q2mw ") == (1600, 1000)
    for bad in ("", "1100", "1100x", "0x720", "1100x0", "-5x3", "1100x720 <b>", "1e3x720", "1100x720x2"):
        assert parse_size(bad) is None, bad
