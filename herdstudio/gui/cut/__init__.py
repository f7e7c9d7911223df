"""The cut panel and its parts: the controller (GrabCut jobs, accept), the tools, the
overlays, the draft (stroke undo) and the proposals picker."""
