"""One freshness rule: no module outside ``core/pipeline`` compares a fingerprint.

A result is fresh when its ``inputs`` equal what its step's fingerprint function gives for
the project now; ``docs/architecture.md`` says only the pipeline asks. This test reads
every module's syntax tree and fails on an ``==`` / ``!=`` between an ``.inputs``
attribute or a ``*_inputs(...)`` call and anything else, outside ``core/pipeline``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import herdstudio

PACKAGE = Path(herdstudio.__file__).parent
PIPELINE = PACKAGE / "core" / "pipeline"


def _is_fingerprint(node: ast.expr) -> bool:
    """``x.inputs`` or a call of a function named ``*_inputs``."""
    if isinstance(node, ast.Attribute):
        return node.attr == "inputs"
    if isinstance(node, ast.Call):
        func = node.func
        name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
        return name.endswith("_inputs")
    return False


def fingerprint_comparisons(source: str) -> list[int]:
    """The line numbers where ``source`` compares a fingerprint with ``==`` or ``!=``."""
    lines = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.Compare):
            continue
        if not any(isinstance(op, ast.Eq | ast.NotEq) for op in node.ops):
            continue
        if any(_is_fingerprint(side) for side in (node.left, *node.comparators)):
            lines.append(node.lineno)
    return lines


def test_the_check_finds_the_comparisons_it_forbids():
    planted = (
        "def project_motion(project, link):\n"
        "    if link.inputs == link_inputs(project):\n"
        "        return 1\n"
        "    return distances_inputs(project, 'v') != stored\n"
    )
    assert fingerprint_comparisons(planted) == [2, 4]
    assert fingerprint_comparisons("ok = same_inputs(result, fingerprint)\n") == []
    assert fingerprint_comparisons("assert cycle.view == 'side'\n") == []


def test_no_module_outside_the_pipeline_compares_fingerprints():
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if PIPELINE in path.parents:
            continue
        for line in fingerprint_comparisons(path.read_text(encoding="utf-8")):
            found.append(f"{path.relative_to(PACKAGE.parent)}:{line}")
    assert found == [], "ask pipeline.status / is_current / is_fresh instead: " + ", ".join(found)
