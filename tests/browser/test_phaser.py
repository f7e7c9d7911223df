"""A real consumer: Phaser 3 (npm, tests/js) loads sprites.png + sprites.json as Aseprite.

The page is served from 127.0.0.1; it calls ``this.load.aseprite`` and
``this.anims.createFromAseprite``, then plays each animation and records the frames shown.
"""

from __future__ import annotations

import json
import shutil

import pytest

pytestmark = pytest.mark.browser

PAGE = """<!DOCTYPE html>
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
      this.time.delayedCall(600, () => playNext(i + 1));
    };
    playNext(0);
  }
}
new Phaser.Game({ type: Phaser.CANVAS, width: 200, height: 200, scene: Test,
                  audio: { noAudio: true }, banner: false });
</script></body></html>
"""


def test_phaser_builds_one_animation_per_tag(browser, phaser_js, synthetic_export, serve, tmp_path):
    for name in ("sprites.png", "sprites.json"):
        shutil.copy(synthetic_export / name, tmp_path / name)
    shutil.copy(phaser_js, tmp_path / "phaser.min.js")
    (tmp_path / "index.html").write_text(PAGE)
    session = browser.open(serve(tmp_path) + "index.html")
    result = browser.wait_for(session, "window.result", timeout=15)
    data = json.loads((tmp_path / "sprites.json").read_text())
    tags = data["meta"]["frameTags"]
    info = {a["key"]: a for a in result["info"]}
    assert sorted(info) == sorted(t["name"] for t in tags)
    for tag in tags:
        expected = [str(i) for i in range(tag["from"], tag["to"] + 1)]
        assert info[tag["name"]]["frames"] == expected  # all frames, 'to' inclusive
        assert info[tag["name"]]["yoyo"] == (tag["direction"] == "pingpong")
        shown = result["seen"].get(tag["name"], [])
        # played, the animation shows its frames in turn
        assert len(set(shown)) >= min(3, len(expected)), shown
        steps = [expected.index(f) for f in shown]
        assert all(
            b - a in (1, -1, 1 - len(expected)) for a, b in zip(steps, steps[1:], strict=False)
        )
    assert browser.problems(session) == []
