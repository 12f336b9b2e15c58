"""The base of every tree leaf: its context, its parameters and its own blackboard client."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar, Self

import numpy as np
import py_trees

from fcbt.behaviours.context import TaskContext
from fcbt.perception import se3
from fcbt.tree.registry import NodeType


class Leaf(py_trees.behaviour.Behaviour):
    """A leaf of an fcbt tree: a py_trees behaviour with the run's ``context`` and its ``params``.

    A leaf declares the blackboard keys it reads and writes in ``READS`` and ``WRITES`` (absolute keys
    under ``/fcbt``, see ``fcbt.behaviours.context``); its client ``self.blackboard`` is registered for
    exactly those, so py_trees refuses any other access and its views say who wrote what. Its node
    type (made by ``node_type``) declares the same tuples. The hooks are py_trees': ``initialise``
    when the leaf starts (from any status but RUNNING), ``update`` every tick (returns the status),
    ``terminate`` when it stops. A leaf sends at most one motion per tick and records what it did
    with ``context.record``.
    """

    READS: ClassVar[tuple[str, ...]] = ()
    WRITES: ClassVar[tuple[str, ...]] = ()

    def __init__(self, name: str, context: TaskContext, params: Any) -> None:
        super().__init__(name)
        self.context = context
        self.params = params
        self.blackboard = self.attach_blackboard_client(name=name)
        for key in self.READS:
            self.blackboard.register_key(key=key, access=py_trees.common.Access.READ)
        for key in self.WRITES:
            self.blackboard.register_key(key=key, access=py_trees.common.Access.WRITE)

    @classmethod
    def node_type(cls, name: str, params: type, **presentation: Any) -> NodeType:
        """The leaf's node type: ``params`` and this class's builder and blackboard keys, with
        ``presentation`` (label, colour, detail, provides, requires: see ``NodeType``)."""
        return NodeType(
            name=name,
            category="leaf",
            params=params,
            build=cls.build,
            reads=cls.READS,
            writes=cls.WRITES,
            **presentation,
        )

    @classmethod
    def build(
        cls, name: str, params: Any, children: Sequence[py_trees.behaviour.Behaviour], context: TaskContext
    ) -> Self:
        """The leaf of a validated node (the registry's builder signature; a leaf has no children)."""
        return cls(name, context, params)


def motion_summary(T_tcp_motion: np.ndarray) -> dict:
    """A TCP motion for the run log: translation (mm) and rotation vector (deg)."""
    return {
        "translation_mm": (T_tcp_motion[:3, 3] * 1e3).round(3).tolist(),
        "rotation_deg": np.rad2deg(se3.rotvec_of(T_tcp_motion)).round(4).tolist(),
    }
