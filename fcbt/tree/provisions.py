"""The one rule over what nodes provide and require: every requirement is met by some node of the tree."""

from __future__ import annotations

from fcbt.tree import registry
from fcbt.tree.located import TreeError
from fcbt.tree.spec import NodeSpec


def provided(root: NodeSpec) -> dict[str, set[str]]:
    """The keys the nodes of a tree provide, by resource."""
    keys: dict[str, set[str]] = {}
    for node in root.walk():
        for provision in registry.get(node.kind).provides(node.params):
            keys.setdefault(provision.resource, set()).add(provision.key)
    return keys


def unmet_requirements(root: NodeSpec) -> list[TreeError]:
    """A problem at each node that requires what no node of the tree provides."""
    keys = provided(root)
    return [
        TreeError(node.file, node.line, node.path, requirement.problem(keys.get(requirement.resource, set())))
        for node in root.walk()
        for requirement in registry.get(node.kind).requires(node.params)
        if requirement.key not in keys.get(requirement.resource, set())
    ]
