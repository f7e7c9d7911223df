"""player.html in headless Chromium: no console errors, frames advance, controls work."""

from __future__ import annotations

import pytest
from browser.checks import check_player, open_player, sample

pytestmark = pytest.mark.browser


def test_player_plays_in_sync_without_errors(browser, synthetic_export):
    session = check_player(browser, synthetic_export, views=2)
    status = browser.evaluate(session, "document.getElementById('status').textContent")
    assert "side" in status and "top" in status


def test_player_controls_pause_step_and_cross_fade(browser, synthetic_export):
    session = open_player(browser, synthetic_export)
    browser.evaluate(session, "document.getElementById('play').click()")
    paused = sample(browser, session, count=5)
    assert len(set(paused)) == 1, f"paused but still moving: {paused}"
    phase = float(browser.evaluate(session, "document.body.dataset.phase"))
    browser.evaluate(session, "document.getElementById('next').click()")
    stepped = float(browser.evaluate(session, "document.body.dataset.phase"))
    assert stepped != phase
    # the view angle slider moves the stage from the first view's sprite to the second's
    stage = """(() => { const c = document.getElementById('stage');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let s = 0; for (let i = 3; i < d.length; i += 4) s += d[i]; return s; })()"""
    angle = """((a) => { const el = document.getElementById('angle'); el.value = a;
        el.dispatchEvent(new Event('input')); return el.value; })"""
    alphas = []
    for value in (0, 45, 90):
        browser.evaluate(session, f"{angle}({value})")
        browser.pump(0.05)
        alphas.append(browser.evaluate(session, stage))
    assert alphas[0] > 0 and alphas[2] > 0
    assert len(set(alphas)) == 3  # side alone, a cross-fade, top alone
    assert browser.problems(session) == []


def test_player_steps_along_the_timeline_of_held_frames(browser, tmp_path):
    """A frame held 2 steps takes 2/5 of a 4-frame loop: stepping lands on each step's start."""
    from factories.export_synth import synthetic_project

    from herdstudio.core.export.folder import export_project

    project = synthetic_project(tmp_path / "p", views=(("side", 4, "full"),))
    project.holds[project.cycles["side"].order[1]] = 2.0
    export_project(project, tmp_path / "out", formats="player", fps=30)
    session = open_player(browser, tmp_path / "out")
    browser.evaluate(session, "document.getElementById('play').click()")
    phases = set()
    for _ in range(4):
        browser.evaluate(session, "document.getElementById('next').click()")
        phases.add(browser.evaluate(session, "document.body.dataset.phase"))
    assert phases == {"0.0000", "0.2000", "0.6000", "0.8000"}
    frames = browser.evaluate(session, "document.body.dataset.frames")
    assert frames in {"0", "1", "2", "3"}
    assert browser.problems(session) == []
