"""The headless core: plain functions and small data types over numpy; never imports Qt.

Stages, each importing only those before it: ``project`` (data, files, edits), ``cut``,
``order``, ``pose``, ``animate``, ``export``; then ``pipeline`` (``status`` and ``ensure``:
the one freshness rule). ``errors``, ``progress`` and ``catalog`` (each stage's ``__all__``,
read from the catalog its docstring keeps) sit below them all.
"""
