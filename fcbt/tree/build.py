"""Build a validated tree as py_trees behaviours, each by its node type's builder."""

from __future__ import annotations

from typing import TYPE_CHECKING

import py_trees

from fcbt.tree import registry
from fcbt.tree.spec import NodeSpec

if TYPE_CHECKING:
    from fcbt.behaviours.context import TaskContext


def build(spec: NodeSpec, context: TaskContext | None) -> py_trees.behaviour.Behaviour:
    """The py_trees behaviour of a validated node (and its children); each behaviour carries its node's
    unique id as ``node_id``."""
    children = [build(child, context) for child in spec.children]
    behaviour = registry.get(spec.kind).build(spec.name, spec.params, children, context)
    behaviour.node_id = spec.id
    return behaviour
