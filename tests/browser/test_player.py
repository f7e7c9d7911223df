"""player.html in headless Chromium: no console errors, frames advance, controls work."""

from __future__ import annotations

import pytest
from cdp import file_url

pytestmark = pytest.mark.browser

FRAMES = "document.body.dataset.frames"


def open_player(browser, folder):
    session = browser.open(file_url(folder / "player.html"))
    browser.wait_for(session, f"document.readyState === 'complete' && {FRAMES}")
    return session


def sample(browser, session, count=12, every=0.06):
    values = []
    for _ in range(count):
        values.append(browser.evaluate(session, FRAMES))
        browser.pump(every)
    return values


def test_player_plays_in_sync_without_errors(browser, synthetic_export):
    session = open_player(browser, synthetic_export)
    values = sample(browser, session)
    assert len(set(values)) >= 3, f"the frame did not advance: {values}"
    assert all(len(v.split(",")) == 2 for v in values)  # both views, every time
    status = browser.evaluate(session, "document.getElementById('status').textContent")
    assert "side" in status and "top" in status
    requests = browser.evaluate(
        session, "performance.getEntriesByType('resource').map(e => e.name)"
    )
    assert all(name.startswith("data:") for name in requests)  # nothing from the network
    assert browser.problems(session) == []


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
