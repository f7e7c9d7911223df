"""The results' document entries come from the dataclass fields alone (``model.saved``)."""

from __future__ import annotations

import json
import math
from dataclasses import MISSING, fields
from pathlib import Path

import pytest

from herdstudio.core.errors import ProjectFormatError
from herdstudio.core.project.check import Checker
from herdstudio.core.project.disk.io import load_project
from herdstudio.core.project.model import RESULT_FIELDS, RESULT_TYPES, Cycle, Link, Project
from herdstudio.core.project.result_codec import CODECS, Entry, decode_result, encode_result

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_every_result_field_says_how_it_is_saved():
    assert set(RESULT_TYPES) == set(RESULT_FIELDS)
    for cls in RESULT_TYPES.values():
        for f in fields(cls):
            kind = f.metadata.get("saved")
            assert kind == "key" or kind in CODECS, f"{cls.__name__}.{f.name}"


def test_a_field_with_a_default_is_optional_and_the_key_is_not_written():
    project = Project()
    link = Link(("a", "b"), 0, False, (1.0, math.inf), ((0, 0),), "in")
    written = encode_result(link, Entry(project, ""))
    assert written["costs"] == [1.0, "inf"] and written["confidence"] is None
    required = {f.name: written[f.name] for f in fields(Link) if f.default is MISSING}
    project.views = dict.fromkeys(("a", "b"))
    entry = Entry(project, "", check=Checker("project.json"))
    assert decode_result(Link, required, "results.link", entry).method == "report"
    cycle = Cycle("side", (), "half", 0.0, {}, (), (), "in")
    assert "view" not in encode_result(cycle, Entry(project, "side"))
    with pytest.raises(ProjectFormatError, match=r"results\.link\.shift: 3 is out of range"):
        decode_result(Link, {**required, "shift": 3}, "results.link", entry)


@pytest.mark.parametrize("example", ["muybridge-gallop", "mastiff-two-views", "bird-flock"])
def test_the_examples_results_are_written_back_as_they_are_read(example):
    folder = EXAMPLES / example
    document = json.loads((folder / "project.json").read_text())
    project = load_project(folder)
    for name in RESULT_FIELDS:
        stored = document["results"].get(name)
        value = getattr(project, name)
        if name == "link":
            written = value and encode_result(value, Entry(project, ""))
            assert (written and {k: written[k] for k in stored}) == stored
            continue
        for key, result in value.items():
            entry = Entry(project, key, view=key, matrix=lambda _k, _d, s=stored[key]: s["matrix"])
            written = encode_result(result, entry)  # and fields added since, at their defaults
            assert {k: written[k] for k in stored[key]} == stored[key], f"{name}.{key}"
