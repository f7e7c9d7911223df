"""``player.html``: one self-contained page that plays the views in sync.

The sheet is inlined as a data URI and the frame table as JSON in a
``<script type="application/json">`` block (``<``, ``>`` and ``&`` escaped, so no project
name can close it); a Content-Security-Policy forbids every network request. The page
runs the same timing as ``playback.Playback``: one shared phase, each view stepping
through its synced sequence on a timeline of its frames' holds (``steps``: the length of
each played step in frame steps), and the view-angle slider cross-fading the two views with
``viewmix.mix_weight``'s smoothstep. It shows its state in ``#status`` (and in
``data-*`` attributes of ``<body>``), which the browser tests read.
"""

from __future__ import annotations

import base64
import html
import json
import re
from collections.abc import Mapping, Sequence

from herdstudio import __version__
from herdstudio.core.animate.playback import Playback
from herdstudio.core.animate.sprite_set import SpriteSet
from herdstudio.core.export.sheet import Sheet


def player_data(sheet: Sheet, sprite_sets: Mapping[str, SpriteSet], playback: Playback) -> dict:
    """What the page needs: per view its canvas, anchor, frame rects and synced sequence.

    Parameters
    ----------
    sheet : Sheet
        The packed sheet the page draws from.
    sprite_sets : mapping of str to SpriteSet
        Each view's sprites (their canvas size and anchor).
    playback : Playback
        The timing: each view's played sequence and its steps' holds.

    Returns
    -------
    dict
        JSON-able: ``period`` (seconds at speed 1), ``fps``, the 2.5D settings and per
        view ``frames`` ([x, y, w, h, dx, dy] or None), ``sequence`` and ``steps``.
    """
    rects = {(f.view, f.index): f for f in sheet.frames}
    views = []
    for track in playback.tracks:
        view, sprites = track.view, sprite_sets[track.view]
        frames = []
        for index in range(len(sprites.sprites)):
            f = rects.get((view, index))
            frames.append(None if f is None else [*f.rect, *f.offset])
        views.append(
            {
                "id": view,
                "size": list(sprites.size),
                "anchor": list(sprites.anchor_xy),
                "frames": frames,
                "sequence": list(playback.sequence(view)),
                "steps": [track.hold(i) for i in playback.sequence(view)],
                "snapshots": list(sprites.snapshot_ids),
            }
        )
    return {
        "version": __version__,
        "period": playback.period * playback.speed,  # seconds at speed 1
        "fps": playback.fps,
        "axisAngle": playback.axis_angle,
        "crossfade": playback.crossfade,
        "views": views,
    }


def _script_json(data: object) -> str:
    """JSON safe inside a <script> element (no '</script>', no HTML comment openers)."""
    text = json.dumps(data, ensure_ascii=False, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def player_html(
    sheet_png: bytes,
    sheet: Sheet,
    sprite_sets: Mapping[str, SpriteSet],
    playback: Playback,
    *,
    title: str = "herdstudio sprite",
    notes: Sequence[str] = (),
) -> str:
    """The complete page (UTF-8 text).

    Parameters
    ----------
    sheet_png : bytes
        The sheet's PNG, inlined as a data URI.
    sheet : Sheet
        Its frame rectangles.
    sprite_sets : mapping of str to SpriteSet
        Each view's canvas and anchor.
    playback : Playback
        The timing the page runs (``player_data``).
    title : str
        The page's title and heading.
    notes : sequence of str
        Shown under the title (the cycles' verdicts).

    Returns
    -------
    str
    """
    data = player_data(sheet, sprite_sets, playback)
    uri = "data:image/png;base64," + base64.b64encode(sheet_png).decode("ascii")
    values = {
        "TITLE": html.escape(title),
        "NOTES": "".join(f'<p class="note">{html.escape(n)}</p>\n' for n in notes),
        "SHEET": html.escape(uri, quote=True),
        "DATA": _script_json(data),
        "ANGLE_MAX": f"{max(playback.axis_angle, 0.0):.3f}",
        "ANGLE_DISABLED": "" if len(playback.views) > 1 else " disabled",
    }
    # one pass, so a title that spells a placeholder is never expanded
    return re.sub(r"@([A-Z_]+)@", lambda m: values[m.group(1)], _TEMPLATE)


_TEMPLATE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta http-equiv="Content-Security-Policy"
  content="default-src 'none'; img-src data:;
           style-src 'unsafe-inline'; script-src 'unsafe-inline'">
<meta name="viewport" content="width=device-width, initial-scale=1">
<link rel="icon" href="data:,">
<title>@TITLE@</title>
<style>
  body { font: 14px system-ui, sans-serif; margin: 1.5em; background: #f4f2ee; color: #222; }
  h1 { font-size: 1.2em; margin: 0 0 .6em; }
  #stage { background: repeating-conic-gradient(#e6e3dc 0 25%, #fbfaf7 0 50%) 0 0 / 16px 16px;
           border: 1px solid #ccc; image-rendering: auto; max-width: 100%; }
  .controls { display: flex; flex-wrap: wrap; gap: 1em; align-items: center; margin: .8em 0; }
  .controls label { display: flex; gap: .4em; align-items: center; }
  #views { display: flex; gap: 1em; flex-wrap: wrap; }
  #views figure { margin: 0; text-align: center; }
  #views canvas { background: #fff; border: 1px solid #ddd; }
  .note { margin: 0 0 .4em; color: #555; }
  #status { font-family: ui-monospace, monospace; }
  button { min-width: 5em; }
</style>
</head>
<body data-phase="0" data-frames="">
<h1>@TITLE@</h1>
@NOTES@<canvas id="stage" width="10" height="10"></canvas>
<div class="controls">
  <button id="play" type="button" title="Play / pause (space)">Pause</button>
  <button id="prev" type="button" title="Previous frame (left arrow)">&#9664;</button>
  <button id="next" type="button" title="Next frame (right arrow)">&#9654;</button>
  <label>Speed <input id="speed" type="range" min="0.1" max="3" step="0.05" value="1">
    <span id="speed-value">1.00&times;</span></label>
  <label>View angle <input id="angle" type="range" min="0" max="@ANGLE_MAX@" step="0.5"
    value="0"@ANGLE_DISABLED@> <span id="angle-value">0&deg;</span></label>
  <label><input id="blend" type="checkbox"> Blend in-betweens</label>
</div>
<output id="status"></output>
<div id="views"></div>
<img id="sheet" alt="" hidden src="@SHEET@">
<script type="application/json" id="herd-data">@DATA@</script>
<script>
"use strict";
(function () {
  const data = JSON.parse(document.getElementById("herd-data").textContent);
  const sheet = document.getElementById("sheet");
  const stage = document.getElementById("stage");
  const ctx = stage.getContext("2d");
  const $ = (id) => document.getElementById(id);
  const state = { playing: true, speed: 1, angle: 0, blend: false, phase: 0, last: null };

  // stage: every view's canvas placed so that the anchors coincide
  let left = 0, right = 0, top = 0, bottom = 0;
  for (const v of data.views) {
    left = Math.max(left, v.anchor[0]); right = Math.max(right, v.size[0] - v.anchor[0]);
    top = Math.max(top, v.anchor[1]); bottom = Math.max(bottom, v.size[1] - v.anchor[1]);
  }
  stage.width = Math.ceil(left + right); stage.height = Math.ceil(top + bottom);
  const zoom = Math.max(1, Math.floor(360 / Math.max(stage.width, stage.height)));
  stage.style.width = stage.width * zoom + "px"; stage.style.height = stage.height * zoom + "px";
  const small = data.views.map((v) => {
    const fig = document.createElement("figure");
    const canvas = document.createElement("canvas");
    canvas.width = v.size[0]; canvas.height = v.size[1];
    const caption = document.createElement("figcaption");
    caption.textContent = v.id;
    fig.append(canvas, caption);
    $("views").append(fig);
    return canvas.getContext("2d");
  });

  function mixWeight(angle, span, crossfade) {  // viewmix.mix_weight
    const width = Math.min(Math.max(crossfade, 0), span), mid = span / 2;
    if (width <= 0) return angle < mid ? 0 : 1;
    const x = Math.min(Math.max((angle - (mid - width / 2)) / width, 0), 1);
    return x * x * (3 - 2 * x);
  }

  for (const v of data.views) {  // each step's start on the view's timeline of holds
    v.starts = [0];
    for (const hold of v.steps) v.starts.push(v.starts[v.starts.length - 1] + hold);
  }

  function viewFrame(v) {  // playback.Playback.frame_at for one view
    const p = v.sequence.length, u = state.phase * v.starts[p];
    let step = 0;
    while (step < p - 1 && v.starts[step + 1] <= u + 1e-9) step++;
    const hold = v.steps[step], moving = Math.min(hold, 1);
    const into = (u - v.starts[step] - (hold - moving)) / moving;
    const blend = state.blend && p > 1 ? Math.min(Math.max(into, 0), 1) : 0;
    return { step, index: v.sequence[step], next: v.sequence[(step + 1) % p], blend };
  }

  function drawFrame(c, v, index, x, y, alpha) {
    const f = v.frames[index];
    if (!f || alpha <= 0) return;
    c.globalAlpha = alpha;
    c.drawImage(sheet, f[0], f[1], f[2], f[3], x + f[4], y + f[5], f[2], f[3]);
  }

  function drawView(c, v, fr, x, y, weight) {
    drawFrame(c, v, fr.index, x, y, weight * (1 - fr.blend));
    if (fr.blend > 0) drawFrame(c, v, fr.next, x, y, weight * fr.blend);
  }

  function render() {
    const frames = data.views.map(viewFrame);
    ctx.clearRect(0, 0, stage.width, stage.height);
    const w = data.views.length > 1 ? mixWeight(state.angle, data.axisAngle, data.crossfade) : 0;
    const weights = data.views.map((v, i) => (i === 0 ? 1 - w : i === 1 ? w : 0));
    data.views.forEach((v, i) => {
      drawView(ctx, v, frames[i], left - v.anchor[0], top - v.anchor[1], weights[i]);
      small[i].clearRect(0, 0, v.size[0], v.size[1]);
      drawView(small[i], v, frames[i], 0, 0, 1);
    });
    ctx.globalAlpha = 1;
    const text = data.views.map((v, i) =>
      v.id + " " + (frames[i].index + 1) + "/" + v.frames.length).join("  \\u00b7  ");
    $("status").textContent = text + "  \\u00b7  phase " + state.phase.toFixed(3);
    document.body.dataset.phase = state.phase.toFixed(4);
    document.body.dataset.frames = frames.map((f) => f.index).join(",");
  }

  function tick(now) {
    if (state.last !== null && state.playing) {
      state.phase = (state.phase + (now - state.last) / 1000 * state.speed / data.period) % 1;
    }
    state.last = now;
    render();
    requestAnimationFrame(tick);
  }

  function stepBy(delta) {
    state.playing = false; $("play").textContent = "Play";
    const v = data.views[0], p = v.sequence.length;
    const step = viewFrame(v).step + delta;
    state.phase = v.starts[((step % p) + p) % p] / v.starts[p];
    render();
  }

  $("play").addEventListener("click", () => {
    state.playing = !state.playing;
    $("play").textContent = state.playing ? "Pause" : "Play";
  });
  $("prev").addEventListener("click", () => stepBy(-1));
  $("next").addEventListener("click", () => stepBy(1));
  $("speed").addEventListener("input", (e) => {
    state.speed = Number(e.target.value);
    $("speed-value").textContent = state.speed.toFixed(2) + "\\u00d7";
  });
  $("angle").addEventListener("input", (e) => {
    state.angle = Number(e.target.value);
    $("angle-value").textContent = Math.round(state.angle) + "\\u00b0";
  });
  $("blend").addEventListener("change", (e) => { state.blend = e.target.checked; render(); });
  document.addEventListener("keydown", (e) => {
    if (e.target instanceof HTMLInputElement && e.target.type !== "checkbox") return;
    if (e.key === " ") { e.preventDefault(); $("play").click(); }
    else if (e.key === "ArrowLeft") stepBy(-1);
    else if (e.key === "ArrowRight") stepBy(1);
  });
  function start() { render(); requestAnimationFrame(tick); }
  if (sheet.complete && sheet.naturalWidth) start();
  else { sheet.addEventListener("load", start); sheet.addEventListener("error",
    () => console.error("herdstudio player: the sprite sheet could not be decoded")); }
})();
</script>
</body>
</html>
"""
