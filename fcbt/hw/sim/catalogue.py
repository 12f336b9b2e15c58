"""The catalogue of simulated task worlds: each world's robosuite environment, scripted expert and task string.

Light on purpose (no robosuite import), so that validating a tree's ``world`` costs nothing.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RecordTask:
    """A recordable task: its robosuite world, its expert and the task string stored with every frame."""

    env_name: str
    description: str
    expert: str
    displace_camera_first: bool = False


TASKS = {
    "grasp": RecordTask("FcbtGrasp", "grasp the block and lift it", "grasp_expert"),
    "pick_and_stow": RecordTask("FcbtPickAndStow", "put the block into the box", "pick_and_stow_expert"),
    "shape_sorter": RecordTask("FcbtShapeSorter", "insert the block into the shape sorter", "shape_sorter_expert"),
    "wheel_insertion": RecordTask("FcbtWheelInsertion", "put the wheel onto the peg", "wheel_insertion_expert"),
    "localise": RecordTask("FcbtLocalise", "look at the plate from the reference view", "localise_expert", True),
}
