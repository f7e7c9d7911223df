"""The core's house rules: stage subpackages whose ``__init__`` names every public function."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

from herdstudio.core.catalog import catalog_entries

CORE = Path(__file__).resolve().parents[1] / "herdstudio" / "core"
STAGES = ("project", "cut", "order", "pose", "animate", "export")


@pytest.mark.parametrize("stage", STAGES)
def test_stage_init_names_every_public_function(stage: str) -> None:
    folder = CORE / stage
    listed = ast.get_docstring(ast.parse((folder / "__init__.py").read_text())) or ""
    missing = []
    for module in sorted(folder.rglob("*.py")):
        if module.name == "__init__.py":
            continue
        name = ".".join(module.relative_to(folder).with_suffix("").parts)  # e.g. path.cost
        for node in ast.parse(module.read_text()).body:
            public = isinstance(node, ast.FunctionDef) and not node.name.startswith("_")
            if public and f"``{name}.{node.name}``" not in listed:
                missing.append(f"{name}.{node.name}")
    assert not missing, f"herdstudio/core/{stage}/__init__.py does not name: {missing}"


def test_core_top_level_holds_only_errors_progress_catalog_and_pipeline() -> None:
    modules = sorted(p.name for p in CORE.glob("*.py"))
    assert modules == ["__init__.py", "catalog.py", "errors.py", "progress.py"]
    packages = sorted(p.parent.name for p in CORE.glob("*/__init__.py"))
    assert packages == sorted((*STAGES, "pipeline"))


@pytest.mark.parametrize("stage", STAGES)
def test_stage_all_is_its_catalog_and_every_name_resolves(stage: str) -> None:
    package = importlib.import_module(f"herdstudio.core.{stage}")
    listed = sorted(catalog_entries(package.__doc__ or ""))
    assert package.__all__ == listed
    for name in package.__all__:
        function = getattr(package, name)
        assert function.__name__ == name, f"{stage}.{name} resolves to {function!r}"
    with pytest.raises(AttributeError):
        package.no_such_function  # noqa: B018
