"""Browser checks of an export folder, shared by tests/browser and tests/test_cli_run.py.

``check_player`` opens ``player.html`` from disk and ``check_phaser`` serves the sheet
with Phaser 3 from 127.0.0.1; both fail on any console error, uncaught exception or
failed request.
"""

from __future__ import annotations

import contextlib
import functools
import http.server
import json
import shutil
import threading
from collections.abc import Iterator
from pathlib import Path

from browser.cdp import Browser, file_url

PHASER = Path(__file__).resolve().parent.parent / "js/node_modules/phaser/dist/phaser.min.js"
"""Phaser 3 as ``npm ci`` in tests/js installs it (.ci/setup-browser)."""
FRAMES = "document.body.dataset.frames"
PHASER_PAGE = """<!DOCTYPE html>
<html><head><meta charset="utf-8"><link rel="icon" href="data:,">
<script src="phaser.min.js"></script></head>
<body><script>
window.result = null;
const seen = {};
class Test extends Phaser.Scene {
  preload() { this.load.aseprite("herd", "sprites.png", "sprites.json"); }
  create() {
    const anims = this.anims.createFromAseprite("herd");
    const info = anims.map((a) => ({ key: a.key, frames: a.frames.map((f) => f.textureFrame),
                                      yoyo: a.yoyo }));
    const sprite = this.add.sprite(100, 100, "herd");
    sprite.on("animationupdate", (anim, frame) => {
      (seen[anim.key] = seen[anim.key] || []).push(frame.textureFrame);
    });
    const keys = anims.map((a) => a.key);
    const playNext = (i) => {
      if (i >= keys.length) { window.result = { info, seen }; return; }
      sprite.play(keys[i]);
      this.time.delayedCall(PLAY_MS, () => playNext(i + 1));
    };
    playNext(0);
  }
}
new Phaser.Game({ type: Phaser.CANVAS, width: 200, height: 200, scene: Test,
                  audio: { noAudio: true }, banner: false });
</script></body></html>
"""


def open_player(browser: Browser, folder: Path) -> str:
    session = browser.open(file_url(folder / "player.html"))
    browser.wait_for(session, f"document.readyState === 'complete' && {FRAMES}")
    return session


def sample(browser: Browser, session: str, count: int = 12, every: float = 0.06) -> list[str]:
    """``count`` readings of the frames shown, ``every`` seconds apart."""
    values = []
    for _ in range(count):
        values.append(browser.evaluate(session, FRAMES))
        browser.pump(every)
    return values


def check_player(browser: Browser, folder: Path, views: int) -> str:
    """player.html advances, shows every view, loads nothing from the network, logs no error."""
    session = open_player(browser, folder)
    values = sample(browser, session)
    assert len(set(values)) >= 3, f"the frame did not advance: {values}"
    assert all(len(v.split(",")) == views for v in values)
    requests = browser.evaluate(
        session, "performance.getEntriesByType('resource').map(e => e.name)"
    )
    assert all(name.startswith("data:") for name in requests), requests
    assert browser.problems(session) == []
    return session


@contextlib.contextmanager
def serving(folder: Path) -> Iterator[str]:
    """A static HTTP server for ``folder`` on 127.0.0.1; yields its base URL."""

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, format: str, *args: object) -> None:  # noqa: A002
            pass

    server = http.server.ThreadingHTTPServer(
        ("127.0.0.1", 0), functools.partial(Quiet, directory=str(folder))
    )
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/"
    finally:
        server.shutdown()
        server.server_close()


def check_phaser(browser: Browser, export: Path, phaser_js: Path, work: Path) -> None:
    """Phaser 3 builds one animation per tag with all its frames and plays them in turn."""
    data = json.loads((export / "sprites.json").read_text(encoding="utf-8"))
    tags = data["meta"]["frameTags"]
    longest = max(
        sum(data["frames"][str(i)]["duration"] for i in range(t["from"], t["to"] + 1)) for t in tags
    )
    for name in ("sprites.png", "sprites.json"):
        shutil.copy(export / name, work / name)
    shutil.copy(phaser_js, work / "phaser.min.js")
    play_ms = min(max(600, longest), 3000)  # long enough to see several frames of each tag
    (work / "index.html").write_text(PHASER_PAGE.replace("PLAY_MS", str(play_ms)))
    with serving(work) as url:
        session = browser.open(url + "index.html")
        result = browser.wait_for(session, "window.result", timeout=10 + len(tags) * play_ms / 1000)
    info = {a["key"]: a for a in result["info"]}
    assert sorted(info) == sorted(t["name"] for t in tags)
    for tag in tags:
        expected = [str(i) for i in range(tag["from"], tag["to"] + 1)]
        assert info[tag["name"]]["frames"] == expected  # all frames, 'to' inclusive
        assert info[tag["name"]]["yoyo"] == (tag["direction"] == "pingpong")
        shown = result["seen"].get(tag["name"], [])
        assert len(set(shown)) >= min(3, len(expected)), shown  # played: frames in turn
        steps = [expected.index(f) for f in shown]
        moves = {b - a for a, b in zip(steps, steps[1:], strict=False)}
        assert moves <= {1, -1, 1 - len(expected)}, shown
    assert browser.problems(session) == []
