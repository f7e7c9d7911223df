"""Templates: the built-ins are complete and well formed; bad templates are refused clearly."""

from __future__ import annotations

import json

import numpy as np
import pytest

from herdstudio.core.errors import TemplateError
from herdstudio.core.pose.template_json import (
    builtin_templates,
    load_template,
    template_from_json,
    template_to_json,
)


def _chain_lengths(template, start: str) -> int:
    """Number of drawn bones on the longest path below ``start``."""
    best = 0
    for child in template.children(start):
        drawn = 1 if template.widths[template.index(child)] > 0 else 0
        best = max(best, drawn + _chain_lengths(template, child))
    return best


def test_builtins_are_the_five_templates():
    assert builtin_templates() == ("dog", "elephant", "goose", "horse", "quadruped")


@pytest.mark.parametrize("name", ["dog", "elephant", "goose", "horse", "quadruped"])
def test_builtin_is_valid_and_round_trips(name):
    template = load_template(name)
    assert template.root == "pelvis"
    assert template.parents[0] == -1
    assert all(p < i for i, p in enumerate(template.parents))  # parents come first
    again = template_from_json(json.loads(json.dumps(template_to_json(template))))
    assert again.names == template.names
    np.testing.assert_allclose(again.offsets, template.offsets, atol=1e-6)
    np.testing.assert_allclose(again.widths, template.widths, atol=1e-9)
    assert [j.limits for j in again.joints] == [j.limits for j in template.joints]
    for joint in template.joints:
        if joint.mirror:
            partner = template.joints[template.index(joint.mirror)]
            assert partner.mirror == joint.name


@pytest.mark.parametrize(
    ("name", "limbs", "segments"),
    [
        ("horse", ["hip_r", "hip_l", "shoulder_r", "shoulder_l"], 3),
        ("quadruped", ["hip_r", "hip_l", "shoulder_r", "shoulder_l"], 3),
        ("dog", ["hip_r", "hip_l", "shoulder_r", "shoulder_l"], 3),
        ("elephant", ["hip_r", "hip_l", "shoulder_r", "shoulder_l"], 3),
        ("goose", ["shoulder_r", "shoulder_l"], 2),
        ("goose", ["hip_r", "hip_l"], 2),
    ],
)
def test_limbs_have_enough_segments(name, limbs, segments):
    template = load_template(name)
    for limb in limbs:
        assert _chain_lengths(template, limb) >= segments, limb


def test_horse_and_goose_have_the_named_parts():
    horse = set(load_template("horse").names)
    assert {"poll", "muzzle", "tailhead", "tail_tip", "withers"} <= horse
    goose = set(load_template("goose").names)
    assert {"neck_1", "head", "bill_tip", "wing_tip_r", "wing_tip_l", "toe_r"} <= goose


def _doc(*joints, **extra):
    return {"name": "t", "width_factor": 0.5, "joints": list(joints), **extra}


ROOT = {"name": "root"}


def test_default_width_is_factor_times_length_to_the_three_halves():
    template = template_from_json(
        _doc(
            ROOT,
            {"name": "a", "parent": "root", "offset": [4, 0, 0]},
            {"name": "b", "parent": "a", "direction": [0, 2, 0], "length": 1, "width": 0.3},
            {"name": "c", "parent": "a", "offset": [0, 0, 1], "width": 0},
        )
    )
    np.testing.assert_allclose(template.widths, [0.0, 0.5 * 4**1.5, 0.3, 0.0])
    np.testing.assert_allclose(template.offsets[2], [0, 1, 0])


def test_limits_as_a_pair_apply_to_every_view():
    template = template_from_json(
        _doc(ROOT, {"name": "a", "parent": "root", "offset": [1, 0, 0], "limits": [-10, 20]})
    )
    assert template.joints[1].limits == dict.fromkeys(("side", "top", "front"), (-10, 20))
    assert template_to_json(template)["joints"][1]["limits"] == [-10, 20]


@pytest.mark.parametrize(
    ("joints", "message"),
    [
        (
            [
                {"name": "a", "parent": "b", "offset": [1, 0, 0]},
                {"name": "b", "parent": "a", "offset": [1, 0, 0]},
            ],
            "no root",
        ),
        ([ROOT, {"name": "other"}], "several root joints (root, other)"),
        (
            [
                ROOT,
                {"name": "a", "parent": "b", "offset": [1, 0, 0]},
                {"name": "b", "parent": "a", "offset": [1, 0, 0]},
            ],
            "cycle (a -> b -> a)",
        ),
        ([ROOT, {"name": "a", "parent": "nowhere", "offset": [1, 0, 0]}], "unknown parent"),
        ([ROOT, {"name": "a", "parent": "root", "offset": [0, 0, 0]}], "bone length must be > 0"),
        (
            [ROOT, {"name": "a", "parent": "root", "direction": [1, 0, 0], "length": -2}],
            "bone length must be > 0 (got -2)",
        ),
        (
            [
                ROOT,
                {"name": "a", "parent": "root", "offset": [1, 0, 0]},
                {"name": "a", "parent": "root", "offset": [0, 1, 0]},
            ],
            "duplicate joint name 'a'",
        ),
        (
            [ROOT, {"name": "a", "parent": "root", "offset": [1, 0, 0], "limits": [10, 20]}],
            "the rest pose, 0, must be allowed",
        ),
        (
            [ROOT, {"name": "a", "parent": "root", "offset": [1, 0, 0], "limits": [-200, 20]}],
            "-180 <= min",
        ),
        (
            [ROOT, {"name": "a", "parent": "root", "offset": [1, 0, 0], "limits": [1]}],
            "limits must be [min, max]",
        ),
        (
            [
                ROOT,
                {
                    "name": "a",
                    "parent": "root",
                    "offset": [1, 0, 0],
                    "limits": {"diagonal": [-1, 1]},
                },
            ],
            "unknown view(s) diagonal",
        ),
        (
            [ROOT, {"name": "a", "parent": "root", "offset": [1, 0, 0], "widht": 2}],
            "unknown key(s) 'widht'",
        ),
        (
            [ROOT, {"name": "a", "parent": "root", "offset": [1, 0, 0], "width": -1}],
            "width must be >= 0",
        ),
        ([ROOT, {"name": "a", "parent": "root", "offset": [1, 0, "x"]}], "finite number"),
        (
            [
                ROOT,
                {"name": "a", "parent": "root", "offset": [0, 0, 1], "mirror": "b"},
                {"name": "b", "parent": "root", "offset": [0, 0, 1], "mirror": "a"},
            ],
            "not the mirror (z negated)",
        ),
        (
            [ROOT, {"name": "a", "parent": "root", "offset": [0, 0, 1], "mirror": "zz"}],
            "mirror partner 'zz' does not exist",
        ),
        ([{"name": "root", "offset": [1, 0, 0]}], "the root joint has no bone"),
    ],
)
def test_bad_templates_are_refused_with_a_clear_message(joints, message):
    with pytest.raises(TemplateError) as error:
        template_from_json(_doc(*joints))
    assert message in str(error.value)


def test_bad_documents_are_refused():
    with pytest.raises(TemplateError, match="non-empty list"):
        template_from_json(_doc())
    with pytest.raises(TemplateError, match="width_factor must be > 0"):
        template_from_json(_doc(ROOT, width_factor=0))
    with pytest.raises(TemplateError, match="JSON object"):
        template_from_json([1, 2])


def test_load_template_from_a_file_and_bad_files(tmp_path):
    path = tmp_path / "bird.json"
    path.write_text(json.dumps(_doc(ROOT, {"name": "a", "parent": "root", "offset": [1, 0, 0]})))
    assert load_template(path).names == ("root", "a")
    assert load_template(str(path)).source == str(path)
    (tmp_path / "broken.json").write_text("{nope")
    with pytest.raises(TemplateError, match="not valid JSON"):
        load_template(tmp_path / "broken.json")
    with pytest.raises(TemplateError, match="does not exist"):
        load_template(tmp_path / "missing.json")
    with pytest.raises(TemplateError, match="unknown template 'zebra'.*horse"):
        load_template("zebra")


def test_unknown_joint_lookup_names_the_template():
    with pytest.raises(TemplateError, match="template 'horse' has no joint 'wing'"):
        load_template("horse").index("wing")
