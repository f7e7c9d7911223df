"""Every public function and class of the core has the numpydoc sections it needs.

A function with parameters lists them (``Parameters``), one that returns something says
what (``Returns`` or ``Yields``), and a class with fields describes them (``Attributes`` or
``Parameters``). Array shapes go in the type lines: ``mask : (H, W) bool ndarray``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

CORE = Path(__file__).resolve().parents[1] / "herdstudio" / "core"


def _missing(node: ast.FunctionDef | ast.ClassDef) -> list[str]:
    doc = ast.get_docstring(node) or ""
    if isinstance(node, ast.FunctionDef):
        named = node.args.args + node.args.kwonlyargs
        args = [a.arg for a in named if a.arg not in ("self", "cls")]
        if node.args.vararg:
            args.append(node.args.vararg.arg)
        missing = ["Parameters"] if args and "Parameters\n" not in doc else []
        returns = node.returns
        none = returns is None or (isinstance(returns, ast.Constant) and returns.value is None)
        if not none and "Returns\n" not in doc and "Yields\n" not in doc:
            missing.append("Returns")
        return missing
    fields = [s for s in node.body if isinstance(s, ast.AnnAssign)]
    init = [s for s in node.body if isinstance(s, ast.FunctionDef) and s.name == "__init__"]
    described = "Attributes\n" in doc or "Parameters\n" in doc
    return ["Attributes"] if (fields or init) and not described else []


def _public(module: Path) -> list[ast.FunctionDef | ast.ClassDef]:
    body = ast.parse(module.read_text()).body
    kinds = (ast.FunctionDef, ast.ClassDef)
    return [n for n in body if isinstance(n, kinds) and not n.name.startswith("_")]


MODULES = sorted(p for p in CORE.rglob("*.py") if p.name != "__init__.py")


@pytest.mark.parametrize("module", MODULES, ids=lambda p: str(p.relative_to(CORE)))
def test_every_public_core_definition_has_its_numpydoc_sections(module: Path) -> None:
    gaps = {n.name: m for n in _public(module) if (m := _missing(n))}
    assert not gaps, f"{module.relative_to(CORE)}: missing numpydoc sections {gaps}"
