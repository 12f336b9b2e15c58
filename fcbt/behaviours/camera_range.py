"""Whether a camera can see what a tree's alignments need: every node that aligns the live view to a demo
frame (servo, measure, search, choose_demo: the node types whose parameters carry FrameAlign's appearance
checks) is checked against the camera's depth range, over the demo depth of the object it aligns on; a node
that aligns without the live depth (``live_depth: false``) needs none, but it needs the demo's depth there.

The live view a servo converges to is the demo's view, so the demo depth is the depth the camera must measure
there: where most of the object lies outside the camera's range the node cannot work (an error); where some
of it does, it aligns on what is left (a warning).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import numpy as np

from fcbt.behaviours.aligning import AppearanceChecks
from fcbt.tree import registry
from fcbt.tree.located import TreeError

if TYPE_CHECKING:
    from fcbt.demos.demo import Demo
    from fcbt.hw.sensor.presets import SensorPreset
    from fcbt.tree.spec import NodeSpec, TaskTree


@dataclass(frozen=True)
class RangeConfig:
    """When a view is a problem: an error where at least ``error_fraction`` of the object's demo depth lies
    outside the camera's range, a warning where at least ``warning_fraction`` does."""

    error_fraction: float = 0.5
    warning_fraction: float = 0.1


@dataclass(frozen=True)
class RangeFinding:
    """One view outside the camera's range, located at its node; ``severe``: an error (else a warning)."""

    problem: TreeError
    severe: bool

    def __str__(self) -> str:
        return str(self.problem)


def aligns_to_a_frame(kind: str) -> bool:
    """Whether nodes of that type align the live view to a demo frame."""
    node_type = registry.get(kind)
    if node_type is None or not issubclass(node_type.params, AppearanceChecks):
        return False
    return "frame" in {item.name for item in fields(node_type.params)}


def _views(root: NodeSpec, focus: str) -> Iterator[tuple[NodeSpec, str]]:
    """Every aligning node with the object it aligns on (its own, or the one in focus there, in tree order)."""
    for node in root.walk():
        if node.kind == "focus":
            focus = node.params.object
        elif aligns_to_a_frame(node.kind) and node.params.frame is not None:
            yield node, node.params.object or focus


def _message(demo: Demo, frame: int, object_name: str, sensor: SensorPreset, several: bool) -> tuple[float, str]:
    """The share of the object's valid demo depth outside the camera's range, and what to say about it."""
    depth_range = sensor.depth
    record = demo.frames[frame]
    depth = record.depth[record.mask == demo.object_id(object_name)]
    depth = depth[np.isfinite(depth) & (depth > 0)]
    if depth.size == 0:
        return 0.0, ""
    near = float(np.mean(depth < depth_range.min_range_m))
    far = float(np.mean(depth > depth_range.max_range_m))
    sides = []
    if near:
        sides.append(
            f"{100 * near:.0f} % of it nearer than {sensor.name}'s minimum range ({depth_range.min_range_m:g} m)"
        )
    if far:
        sides.append(
            f"{100 * far:.0f} % of it farther than {sensor.name}'s maximum range ({depth_range.max_range_m:g} m)"
        )
    where = f" of {demo.label}" if several else ""
    message = (
        f"demo frame {frame}{where} sees {object_name} at {depth.min():.3f}-{depth.max():.3f} m "
        f"(median {np.median(depth):.3f} m), {' and '.join(sides)}"
    )
    return near + far, message


def _demos_with_view(node: NodeSpec, object_name: str, tree: TaskTree) -> list[Demo]:
    """The tree's demos that have the node's frame and name its object."""
    return [demo for demo in tree.demos if node.params.frame < len(demo) and object_name in demo.info.object_names]


def _without_demo_depth(node: NodeSpec, object_name: str, tree: TaskTree, config: RangeConfig) -> list[RangeFinding]:
    """An error for each demo whose frame has too little depth on the object for a node that aligns without the
    live depth (it aligns the live image on the demo's depth: a demo recorded through a camera with a minimum
    range has none there)."""
    findings = []
    for demo in _demos_with_view(node, object_name, tree):
        record = demo.frames[node.params.frame]
        depth = record.depth[record.mask == demo.object_id(object_name)]
        with_depth = float(np.mean(np.isfinite(depth) & (depth > 0))) if depth.size else 0.0
        if with_depth < config.error_fraction:
            where = f" of {demo.label}" if len(tree.demos) > 1 else ""
            message = (
                f"demo frame {node.params.frame}{where} has depth on {100 * with_depth:.0f} % of {object_name}: "
                "aligning without the live depth needs the demo's"
            )
            findings.append(RangeFinding(TreeError(node.file, node.line, node.path, message), True))
    return findings


def range_findings(tree: TaskTree, sensor: SensorPreset, config: RangeConfig = RangeConfig()) -> list[RangeFinding]:
    """Every aligning node whose demo view lies (partly) outside the camera's depth range, and every one that
    aligns without the live depth on a demo frame without depth on its object, in tree order (none for a
    camera without depth effects, such as ``ideal``)."""
    if sensor.depth is None:
        return []
    first = tree.demo.info.object_names[0] if tree.demo.info.object_names else ""
    findings = []
    several = len(tree.demos) > 1
    for node, object_name in _views(tree.root, first):
        if not node.params.live_depth:
            findings.extend(_without_demo_depth(node, object_name, tree, config))
            continue
        for demo in _demos_with_view(node, object_name, tree):
            out, message = _message(demo, node.params.frame, object_name, sensor, several)
            if out < config.warning_fraction:
                continue
            severe = out >= config.error_fraction
            if severe:
                message += ": the camera will see too little of it to align"
            else:
                message = f"warning: {message}: it aligns on the rest"
            findings.append(RangeFinding(TreeError(node.file, node.line, node.path, message), severe))
    return findings
