"""herdstudio: turn one still photo of a herd or flock into an animated sprite.

Importing this package is cheap and never loads Qt; see ``herdstudio.core`` for the
scripting surface and ``herdstudio.gui`` for the desktop application.
"""

from importlib import resources as _resources
from pathlib import Path as _Path

__version__ = "0.1.0"


def resources_dir() -> _Path:
    """The folder of bundled resources (skeleton templates, icons, example data).

    In an installed wheel it is ``herdstudio/resources`` (mapped in by the build); in a
    source checkout or an editable install it is the repository's top-level ``resources/``.
    """
    packaged = _Path(str(_resources.files("herdstudio"))) / "resources"
    if packaged.is_dir():
        return packaged
    return _Path(__file__).resolve().parent.parent / "resources"
