"""Each stage's public names, read from the catalog its docstring already keeps.

A stage's ``__init__`` docstring lists its public functions as ````module.name````; that
list is the one place they are named. ``exports`` turns it into the stage's ``__all__``
and a module ``__getattr__`` that imports a function's module only when it is first used
(PEP 562, as scikit-image does with lazy_loader), so ``import herdstudio.core.order``
stays cheap and ``from herdstudio.core.order import compute_cycle`` works.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable
from typing import Any

_ENTRY = re.compile(r"^- ``(?P<module>[a-z_][a-z0-9_.]*)\.(?P<name>[A-Za-z_][A-Za-z0-9_]*)``", re.M)


def catalog_entries(doc: str) -> dict[str, str]:
    """The ``name -> module`` pairs a stage docstring's catalog lists.

    Parameters
    ----------
    doc : str
        The stage ``__init__``'s docstring; entries are lines starting
        ``- ``module.name``:``.

    Returns
    -------
    dict of str to str
        Function name to module path relative to the stage (``"path.cost"``).

    Examples
    --------
    >>> catalog_entries("- ``tone.coat_of``: A coat.\\n- ``path.cost.min_length``: x")
    {'coat_of': 'tone', 'min_length': 'path.cost'}
    """
    return {m["name"]: m["module"] for m in _ENTRY.finditer(doc)}


def exports(
    package: str, doc: str | None
) -> tuple[Callable[[str], Any], Callable[[], list[str]], list[str]]:
    """``__getattr__``, ``__dir__`` and ``__all__`` for a stage from its catalog.

    Parameters
    ----------
    package : str
        The stage's ``__name__``.
    doc : str or None
        Its ``__doc__``.

    Returns
    -------
    getattr : callable
        Imports the named function's module on first use and returns the function.
    dir : callable
        The public names, for ``dir()`` and tab completion.
    names : list of str
        ``__all__``, sorted.
    """
    where = catalog_entries(doc or "")
    names = sorted(where)

    def __getattr__(name: str) -> Any:
        module = where.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(f"{package}.{module}"), name)

    def __dir__() -> list[str]:
        return list(names)

    return __getattr__, __dir__, names
