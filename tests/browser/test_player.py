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
