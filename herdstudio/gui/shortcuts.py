"""The keyboard shortcuts, in one table: the help dialog (F1) and the README show it."""

from __future__ import annotations

SHORTCUTS: tuple[tuple[str, tuple[tuple[str, str], ...]], ...] = (
    (
        "Project",
        (
            ("Ctrl+N", "New project from one or two photos (or a folder of photos)"),
            ("Ctrl+O", "Open a project folder"),
            ("Ctrl+S", "Save"),
            ("Ctrl+Shift+S", "Save as a new project folder"),
            ("Ctrl+E", "Export the animation"),
            ("Ctrl+Z", "Undo"),
            ("Ctrl+Shift+Z", "Redo (also Ctrl+Y)"),
            ("Ctrl+1 … Ctrl+4", "Cut, graph, skeleton, playback panel"),
            ("F1", "This help"),
            ("Ctrl+Q", "Quit"),
        ),
    ),
    (
        "Cut panel",
        (
            ("R", "Rectangle: drag around an animal, GrabCut proposes a cut"),
            ("0 / 1", "Stroke: sure background / sure foreground"),
            ("2 / 3", "Stroke: probable background / probable foreground"),
            ("B / E", "Brush / eraser: paint the mask directly"),
            ("P", "Polygon or lasso (Ctrl or right button cuts away)"),
            ("L", "Lasso: click along the outline, the path snaps to the photo's edges"),
            ("V", "Hide or show the selected snapshots' masks"),
            ("[ / ]", "Smaller / larger brush"),
            ("N", "Re-run GrabCut"),
            ("Enter", "Accept the cut as a snapshot"),
            ("Esc", "Discard the cut (or the polygon being drawn)"),
            ("Backspace", "Remove the last polygon vertex"),
            ("S", "Find similar: dashed boxes around the rest of the herd"),
            ("Click, Tab + Enter", "Cut a proposed box (Tab moves between them)"),
            ("Up / Down, Enter (proposal list)", "Pick a proposed box, cut it"),
            ("Delete (on a proposal)", "Dismiss the proposed box"),
            ("F", "Fit the photo to the window"),
            ("Wheel", "Zoom at the cursor"),
            ("Space+drag, middle drag", "Pan"),
        ),
    ),
    (
        "Snapshot list",
        (
            ("Enter, double-click", "Edit the snapshot again"),
            ("F2", "Rename"),
            ("H", "The animal faces the other way: fix its facing (also in Review facing)"),
            ("X", "Exclude from (or include in) the ordering"),
            ("Delete", "Delete"),
        ),
    ),
    (
        "Graph panel",
        (
            ("F5", "Recompute the distances and the cycle"),
            ("Ctrl+← / Ctrl+→", "Move the selected frame in the cycle (scored at once)"),
            ("Delete", "Leave the selected frame out of the cycle"),
        ),
    ),
    (
        "Fit page",
        (
            ("Drag a bone", "Turn it about its joint (released where it started: no change)"),
            ("L", "Lock / unlock the picked joint"),
            ("R", "Refit the unlocked joints from this pose"),
        ),
    ),
    (
        "Template editor (side, top, front views)",
        (
            ("Drag a joint", "Move it in that view's plane, its children with it"),
            ("Ctrl+drag", "Move a joint without its children"),
            ("Shift+drag, drag on empty canvas", "Add a child bone ending at the release point"),
            ("Click again", "Pick the next joint under the cursor (left/right in the side view)"),
        ),
    ),
    (
        "Playback panel",
        (
            ("Space", "Play / pause"),
            ("← / →", "Step a frame"),
            ("O", "Onion skin: 1–3 frames either side, fainter with distance"),
        ),
    ),
)


def shortcuts_markdown() -> str:
    """The table as Markdown, for the README."""
    lines = ["| Keys | Action |", "|---|---|"]
    for section, rows in SHORTCUTS:
        lines.append(f"| **{section}** | |")
        lines += [f"| {keys} | {action} |" for keys, action in rows]
    return "\n".join(lines)


def shortcuts_html() -> str:
    """The table as HTML, for the help dialog."""
    parts = ["<table cellspacing='0' cellpadding='4'>"]
    for section, rows in SHORTCUTS:
        parts.append(f"<tr><td colspan='2'><h3>{section}</h3></td></tr>")
        parts += [f"<tr><td><b>{keys}</b></td><td>{action}</td></tr>" for keys, action in rows]
    parts.append("</table>")
    return "".join(parts)
