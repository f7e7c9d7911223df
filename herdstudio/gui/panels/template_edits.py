"""Edits of a skeleton template: each builds a new, validated ``Template``.

Templates are immutable, so an edit is a function from the old template to a new one;
the editor keeps both for undo. Every result goes through the core's own validation
(``template_from_json``), so an edit that would break the template (a zero-length
bone, a mirror pair that no longer mirrors) raises ``TemplateError`` and changes nothing.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping

import numpy as np

from herdstudio.core.errors import TemplateError
from herdstudio.core.pose.skeleton import Joint, Template
from herdstudio.core.pose.template_json import template_from_json, template_to_json

Vector = tuple[float, float, float]


def rebuilt(template: Template, joints: list[Joint], **fields: object) -> Template:
    """A validated template with these joints (and changed template fields)."""
    draft = dataclasses.replace(template, joints=tuple(joints), **fields)
    return template_from_json(
        template_to_json(draft), default_name=draft.name, source=template.source
    )


def _mapped(template: Template, change: Callable[[Joint], Joint | None]) -> list[Joint]:
    out = []
    for joint in template.joints:
        new = change(joint)
        if new is not None:
            out.append(new)
    return out


def add_joint(template: Template, parent: str, name: str | None = None) -> tuple[Template, str]:
    """A new child of ``parent``, continuing the parent's bone at half its length."""
    template.index(parent)
    by_name = {j.name: j for j in template.joints}
    base = np.asarray(by_name[parent].offset, float)
    if np.linalg.norm(base) < 1e-9:
        lengths = [j.length for j in template.joints if j.parent is not None]
        base = np.array([2 * (np.median(lengths) if lengths else 0.5), 0.0, 0.0])
    return add_child(template, parent, tuple(float(c) for c in 0.5 * base), name)


def add_child(
    template: Template, parent: str, offset: Vector, name: str | None = None
) -> tuple[Template, str]:
    """A new child of ``parent`` at rest ``offset``, named after it (``neck_1``, ``neck_2``)."""
    template.index(parent)
    new_name = name or child_name(template, parent)
    if new_name in template.names:
        raise TemplateError(f"there is already a joint called {new_name!r}")
    joints = [*template.joints, Joint(new_name, parent, tuple(float(c) for c in offset))]
    return rebuilt(template, joints), new_name


def child_name(template: Template, parent: str) -> str:
    """``parent_1``, or the next free number."""
    k = 1
    while f"{parent}_{k}" in template.names:
        k += 1
    return f"{parent}_{k}"


def remove_joint(template: Template, name: str) -> Template:
    """Remove a joint, and its mirror partner with it, so that the pair stays symmetric.

    Their children hang from the removed joints' parents and keep their rest positions.
    """
    joint = template.joints[template.index(name)]
    if joint.parent is None:
        raise TemplateError("the root joint cannot be removed")
    for removed in (joint.name, joint.mirror):
        if removed is not None and removed in template.names:
            template = _without(template, removed)
    return rebuilt(template, list(template.joints))


def _without(template: Template, name: str) -> Template:
    removed = template.joints[template.index(name)]

    def change(joint: Joint) -> Joint | None:
        if joint.name == name:
            return None
        if joint.parent == name:
            offset = tuple(a + b for a, b in zip(joint.offset, removed.offset, strict=True))
            joint = dataclasses.replace(joint, parent=removed.parent, offset=offset)
        if joint.mirror == name:
            joint = dataclasses.replace(joint, mirror=None)
        return joint

    return dataclasses.replace(template, joints=tuple(_mapped(template, change)))


def rename_joint(template: Template, old: str, new: str) -> Template:
    """Rename a joint and every reference to it (children's parent, mirror partner)."""
    new = new.strip()
    template.index(old)
    if not new:
        raise TemplateError("a joint needs a name")
    if new != old and new in template.names:
        raise TemplateError(f"there is already a joint called {new!r}")

    def change(joint: Joint) -> Joint:
        return dataclasses.replace(
            joint,
            name=new if joint.name == old else joint.name,
            parent=new if joint.parent == old else joint.parent,
            mirror=new if joint.mirror == old else joint.mirror,
        )

    return rebuilt(template, _mapped(template, change))


def set_offset(
    template: Template,
    name: str,
    offset: Vector,
    *,
    keep_children: bool = False,
    linked: bool = True,
) -> Template:
    """Move a joint at rest; its mirror partner moves mirrored (unless not ``linked``).

    The subtree follows, unless ``keep_children``: then the children's offsets take the
    move back, so they stay where they are (Blender's and Spine's Ctrl-drag). Not
    ``linked`` unpairs the joint from its partner, which stays put.
    """
    joint = template.joints[template.index(name)]
    if joint.parent is None:
        raise TemplateError("the root joint sits at the origin; move its children instead")
    offset = tuple(float(c) for c in offset)
    delta = tuple(a - b for a, b in zip(offset, joint.offset, strict=True))
    partner = joint.mirror if linked else None
    moves = {name: delta}
    if partner is not None:
        moves[partner] = (delta[0], delta[1], -delta[2])

    def change(j: Joint) -> Joint:
        if j.name in moves:
            step = moves[j.name]
            j = dataclasses.replace(
                j, offset=tuple(a + b for a, b in zip(j.offset, step, strict=True))
            )
        elif keep_children and j.parent in moves:
            step = moves[j.parent]
            j = dataclasses.replace(
                j, offset=tuple(a - b for a, b in zip(j.offset, step, strict=True))
            )
        if not linked and j.name in (name, joint.mirror):
            j = dataclasses.replace(j, mirror=None)
        return j

    return rebuilt(template, _mapped(template, change))


def set_template_fields(template: Template, **fields: str) -> Template:
    """Change the template's own ``name`` or ``description``."""
    name = fields.get("name", template.name).strip()
    if not name:
        raise TemplateError("a template needs a name")
    fields = {**fields, "name": name}
    return rebuilt(template, list(template.joints), **fields)


def set_joint_fields(template: Template, name: str, **fields: object) -> Template:
    """Change a joint's ``width``, ``limits`` or ``parent`` (the partner's width/limits too)."""
    joint = template.joints[template.index(name)]
    shared = {k: v for k, v in fields.items() if k in ("width", "limits")}

    def change(j: Joint) -> Joint:
        if j.name == name:
            return dataclasses.replace(j, **fields)
        if j.name == joint.mirror and shared:
            return dataclasses.replace(j, **shared)
        return j

    return rebuilt(template, _mapped(template, change))


def set_mirror(template: Template, name: str, partner: str | None) -> Template:
    """Pair two joints as left/right mirrors (the partner's offset is made the mirror)."""
    joint = template.joints[template.index(name)]
    old = joint.mirror
    if partner is not None:
        template.index(partner)
    x, y, z = joint.offset

    def change(j: Joint) -> Joint:
        if j.name == name:
            return dataclasses.replace(j, mirror=partner)
        if partner is not None and j.name == partner:
            return dataclasses.replace(j, mirror=name, offset=(x, y, -z))
        if j.name == old or j.mirror == name:
            return dataclasses.replace(j, mirror=None)
        return j

    return rebuilt(template, _mapped(template, change))


def set_limits(
    template: Template, name: str, limits: Mapping[str, tuple[float, float]]
) -> Template:
    """Set a joint's rotation limits per view (a view left out is unlimited)."""
    return set_joint_fields(template, name, limits=dict(limits))
