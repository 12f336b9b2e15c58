"""``focus``: switch the object in focus, whose mask later ``servo`` leaves align with."""

from __future__ import annotations

from dataclasses import dataclass

import py_trees
from py_trees.common import Status

from fcbt.behaviours.context import TaskContext


@dataclass(frozen=True)
class FocusParams:
    """Parameters of a ``focus`` leaf: ``object``, an object name of the demo's masks."""

    object: str


class Focus(py_trees.behaviour.Behaviour):
    """Set ``/fcbt/focus`` to an object of the demo and succeed."""

    def __init__(self, name: str, context: TaskContext, params: FocusParams) -> None:
        super().__init__(name)
        self.context = context
        self.params = params

    def update(self) -> Status:
        self.context.focus = self.params.object
        self.context.record(self.name, focus=self.params.object)
        self.feedback_message = f"focus on {self.params.object}"
        return Status.SUCCESS
