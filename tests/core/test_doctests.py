"""The examples in the core's docstrings run as tests (each docstring with examples is one).

pytest's ``--doctest-modules`` would also collect ``tests/`` (its conftest files clash by
name there), so the core's modules are searched here with the standard ``doctest`` finder.
"""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import herdstudio.core

FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _examples() -> list[doctest.DocTest]:
    finder = doctest.DocTestFinder(exclude_empty=True)
    found = []
    prefix = "herdstudio.core."
    for info in pkgutil.walk_packages(herdstudio.core.__path__, prefix):
        module = importlib.import_module(info.name)
        found += [t for t in finder.find(module, info.name) if t.examples]
    return sorted(found, key=lambda t: t.name)


EXAMPLES = _examples()


def test_the_core_has_examples():
    assert len(EXAMPLES) >= 5


@pytest.mark.parametrize("example", EXAMPLES, ids=[t.name for t in EXAMPLES])
def test_docstring_examples(example: doctest.DocTest) -> None:
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    report: list[str] = []
    result = runner.run(example, out=report.append)
    assert result.failed == 0, "".join(report)
