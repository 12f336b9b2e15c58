"""The run as a Rerun recording (``run.rrd``), streamed to the file tick by tick, on one ``tick`` timeline
(and ``run_time``, seconds since the start).

Entities (robot base frame ``world``, z up; poses ``T_base_*``):

- ``world/demo_tcp_path``: the demo's TCP trajectory (static); ``world/tcp_path``: the live one so far;
  ``world/tcp``: the TCP pose now, with axes;
- ``world/wrist_camera``: the wrist camera's pose, ``world/wrist_camera/image``: its pinhole, and under it
  ``rgb``, ``depth`` (metres) and ``mask`` (the backend's segmentation, where it has one);
- ``world/wrist_camera/points/live``, ``.../demo_before`` and ``.../demo_after``: on an aligning tick, the
  live point cloud and the demo's object points as the demo camera saw them and as the alignment maps
  them into the live camera (cleared on ticks without an alignment);
- ``demo/rgb`` and ``demo/mask``: the demo frame and object mask being aligned to; ``demo/flow``: the
  demo -> live flow in colour (``fcbt.run.panels.flow_colours``);
- ``scene/rgb``: the third-person camera (where the run has one);
- ``tree/graph``: the tree as a graph, each node coloured by its status (``fcbt.run.tree_graph``);
  ``tree/nodes/<node id>``: each node's status as a number (failure -1, not ticked 0, running 1, success 2),
  one series per node; ``tree/status``: the tree as text, without terminal colours; ``tree/changes``: the
  status changes, as a log;
- ``alignment/translation_mm/<leaf>``, ``alignment/rotation_deg/<leaf>``, ``alignment/inliers/<leaf>``:
  every alignment a leaf recorded, as time series; ``run/summary``: the outcome, at the end.

The JSON-lines run log stays the machine-readable record; this is for looking (``fcbt view``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import py_trees

from fcbt.perception import se3
from fcbt.run.observer import RunStart, RunSummary, Tick, TickObserver
from fcbt.run.panels import flow_colours
from fcbt.run.tick_frames import TickFrames
from fcbt.run.tree_graph import STATUS_VALUE, TreeGraph, plain_text, status_colours, tree_graph

APPLICATION_ID = "fcbt"
JPEG_QUALITY = 85
DEPTH_UNITS_PER_M = 1000.0  # the recorded depth is in millimetres
LIVE_CLOUD_STRIDE = 4  # every 4th pixel in each direction of the live depth
DEMO_RGB = (255, 150, 40)
LIVE_RGB = (40, 160, 255)
ALIGNED_RGB = (60, 220, 90)


def _blueprint():
    """The viewer's layout: the 3D world beside the wrist, demo, flow and third-person images, over the
    alignment errors and the tree."""
    import rerun.blueprint as rrb

    images = rrb.Grid(
        rrb.Spatial2DView(origin="world/wrist_camera/image", contents=["$origin/rgb", "$origin/mask"], name="wrist"),
        rrb.Spatial2DView(origin="world/wrist_camera/image/depth", name="wrist depth"),
        rrb.Spatial2DView(origin="demo", contents=["$origin/rgb", "$origin/mask"], name="demo frame"),
        rrb.Spatial2DView(origin="demo/flow", name="flow demo -> live"),
        rrb.Spatial2DView(origin="scene", name="third person"),
    )
    errors = rrb.Vertical(
        rrb.TimeSeriesView(origin="alignment/translation_mm", name="translation error (mm)"),
        rrb.TimeSeriesView(origin="alignment/rotation_deg", name="rotation error (deg)"),
    )
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(rrb.Spatial3DView(origin="world", name="world (robot base)"), images),
            rrb.Horizontal(
                errors,
                rrb.Tabs(
                    rrb.GraphView(origin="tree/graph", name="tree"),
                    rrb.TimeSeriesView(origin="tree/nodes", name="node statuses"),
                    rrb.TextDocumentView(origin="tree/status", name="tree as text"),
                ),
                rrb.TextLogView(origin="tree/changes", name="status changes"),
            ),
            row_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def _pose(T_a_b: np.ndarray):
    import rerun as rr

    return rr.Transform3D(translation=T_a_b[:3, 3], mat3x3=T_a_b[:3, :3])


def _depth_png(depth_m: np.ndarray):
    """A depth image (metres) as a 16-bit PNG of millimetres (beyond 65 m: 0, invalid), for the file's size."""
    import cv2
    import rerun as rr

    depth_mm = np.round(depth_m * DEPTH_UNITS_PER_M)
    depth_mm[(depth_mm > np.iinfo(np.uint16).max) | ~np.isfinite(depth_mm)] = 0
    _, png = cv2.imencode(".png", depth_mm.astype(np.uint16))
    return rr.EncodedDepthImage(blob=png.tobytes(), media_type=rr.components.MediaType.PNG, meter=DEPTH_UNITS_PER_M)


def _node_entity(node_id: str) -> str:
    """The entity of a node's status series: its node id's path under ``tree/nodes``."""
    import rerun as rr

    return "tree/nodes/" + "/".join(rr.escape_entity_path_part(part) for part in node_id.split("/"))


def _live_cloud(depth: np.ndarray, rgb: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The live depth's points in the camera frame (every ``LIVE_CLOUD_STRIDE``-th pixel) and their colours."""
    v, u = np.mgrid[0 : depth.shape[0] : LIVE_CLOUD_STRIDE, 0 : depth.shape[1] : LIVE_CLOUD_STRIDE]
    z = depth[v, u]
    valid = z > 0
    u, v, z = u[valid], v[valid], z[valid]
    points = np.column_stack([(u - K[0, 2]) * z / K[0, 0], (v - K[1, 2]) * z / K[1, 1], z])
    return points.astype(np.float32), rgb[v, u]


class RunRecording(TickObserver):
    """Streams the run to the Rerun file at ``path`` (written as it goes, through rerun's file sink), from
    what ``frames`` took of each tick."""

    def __init__(self, path: Path, frames: TickFrames) -> None:
        import rerun  # noqa: F401  (fails before the run if rerun-sdk is missing)

        self._path = Path(path)
        self._frames = frames
        self._stream = None
        self._root = None
        self._tcp_path_base: list[np.ndarray] = []
        self._demo_shown: tuple[int, int] | None = None
        self._clouds_shown = False
        self._pinhole_logged = False
        self._graph: TreeGraph | None = None
        self._statuses_logged: list | None = None

    def on_start(self, run: RunStart) -> None:
        import rerun as rr

        self._path.parent.mkdir(parents=True, exist_ok=True)
        self._stream = rr.RecordingStream(APPLICATION_ID)
        self._stream.save(self._path, default_blueprint=_blueprint())
        self._root = run.root
        self._stream.send_recording_name(f"{run.tree.name} ({Path(run.tree.file).name})")
        self._stream.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._log_tree_layout(run.root)
        demo_path = np.array([frame.T_base_tcp[:3, 3] for frame in run.context.demo.frames], np.float32)
        self._stream.log("world/demo_tcp_path", rr.LineStrips3D([demo_path], colors=[DEMO_RGB]), static=True)

    def on_tick(self, tick: Tick) -> None:
        import rerun as rr

        stream = self._stream
        stream.set_time("tick", sequence=tick.number)
        stream.set_time("run_time", duration=tick.time_s)
        live = self._frames.live()
        self._log_robot(live)
        self._log_alignment(tick)
        scene = self._frames.scene()
        if scene is not None:
            stream.log("scene/rgb", rr.Image(scene).compress(jpeg_quality=JPEG_QUALITY))
        self._log_tree_statuses()
        for change in tick.changes:
            level = {"FAILURE": "ERROR", "SUCCESS": "INFO"}.get(change["to"], "DEBUG")
            stream.log("tree/changes", rr.TextLog(f"{change['node']}: {change['from']} -> {change['to']}", level=level))
        for record in tick.events.records:
            alignment = record.get("alignment", {})
            if "translation_mm" in alignment:
                leaf = rr.escape_entity_path_part(record["leaf"])
                stream.log(f"alignment/translation_mm/{leaf}", rr.Scalars(alignment["translation_mm"]))
                stream.log(f"alignment/rotation_deg/{leaf}", rr.Scalars(alignment["rotation_deg"]))
                stream.log(f"alignment/inliers/{leaf}", rr.Scalars(alignment["inliers"]))

    def _log_tree_layout(self, root: py_trees.behaviour.Behaviour) -> None:
        """The graph's edges and each node's series name, once."""
        import rerun as rr

        self._graph = graph = tree_graph(root)
        self._stream.log("tree/graph", rr.GraphEdges(graph.edges, graph_type="directed"), static=True)
        for node_id, label in zip(graph.node_ids, graph.labels, strict=True):
            series = rr.SeriesLines(names=[label], interpolation_mode="StepAfter")
            self._stream.log(_node_entity(node_id), series, static=True)

    def _log_tree_statuses(self) -> None:
        """The graph coloured by status, each node's status series and the tree as text, on the ticks where
        a status changed (the viewer shows the latest one at any tick)."""
        import rerun as rr

        graph, stream = self._graph, self._stream
        statuses = [node.status for node in graph.nodes]
        if statuses == self._statuses_logged:
            return
        nodes = rr.GraphNodes(
            graph.node_ids, positions=graph.positions, labels=graph.labels, colors=status_colours(graph)
        )
        stream.log("tree/graph", nodes)
        before = self._statuses_logged or [None] * len(statuses)
        for node_id, status, previous in zip(graph.node_ids, statuses, before, strict=True):
            if status != previous:
                stream.log(_node_entity(node_id), rr.Scalars(STATUS_VALUE[status]))
        text = plain_text(py_trees.display.unicode_tree(self._root, show_status=True))
        stream.log("tree/status", rr.TextDocument(text))
        self._statuses_logged = statuses

    def _log_robot(self, live) -> None:
        import rerun as rr

        stream, camera = self._stream, live.camera
        self._tcp_path_base.append(live.T_base_tcp[:3, 3].astype(np.float32))
        stream.log("world/tcp_path", rr.LineStrips3D([np.array(self._tcp_path_base)], colors=[LIVE_RGB]))
        stream.log("world/tcp", _pose(live.T_base_tcp), rr.TransformAxes3D(0.05))
        stream.log("world/wrist_camera", _pose(live.T_base_cam))
        if not self._pinhole_logged:
            pinhole = rr.Pinhole(
                image_from_camera=camera.K, resolution=[camera.width, camera.height], image_plane_distance=0.05
            )
            stream.log("world/wrist_camera/image", pinhole, static=True)
            self._pinhole_logged = True
        stream.log("world/wrist_camera/image/rgb", rr.Image(live.rgb).compress(jpeg_quality=JPEG_QUALITY))
        stream.log("world/wrist_camera/image/depth", _depth_png(live.depth))
        if live.segmentation is not None:
            mask = np.clip(live.segmentation, 0, np.iinfo(np.uint16).max).astype(np.uint16)
            stream.log("world/wrist_camera/image/mask", rr.SegmentationImage(mask))

    def _log_alignment(self, tick: Tick) -> None:
        import rerun as rr

        stream, view = self._stream, tick.events.alignment
        if view is None:
            if self._clouds_shown:
                stream.log("world/wrist_camera/points", rr.Clear(recursive=True))
                stream.log("demo/flow", rr.Clear(recursive=False))
                self._clouds_shown = False
            return
        target, live, result = view.target, view.live, view.result
        shown = (view.frame, id(target))
        if shown != self._demo_shown:
            stream.log("demo/rgb", rr.Image(target.demo.rgb).compress(jpeg_quality=JPEG_QUALITY))
            stream.log("demo/mask", rr.SegmentationImage(target.mask.astype(np.uint8)))
            self._demo_shown = shown
        if result.flow is not None:
            flow = np.zeros((*target.mask.shape, 3), np.uint8)
            flow[target.window], _ = flow_colours(result.flow)
            stream.log("demo/flow", rr.Image(flow).compress(jpeg_quality=JPEG_QUALITY))
        else:  # a warm start refined on the depth alone: the last flow shown is not this tick's
            stream.log("demo/flow", rr.Clear(recursive=False))
        points, colours = _live_cloud(live.depth, live.rgb, live.camera.K)
        stream.log("world/wrist_camera/points/live", rr.Points3D(points, colors=colours, radii=0.001))
        stream.log("world/wrist_camera/points/demo_before", rr.Points3D(target.points_demo, colors=[DEMO_RGB]))
        if result.T_live_demo is not None:
            aligned = se3.transform_points(result.T_live_demo, target.points_demo)
            stream.log("world/wrist_camera/points/demo_after", rr.Points3D(aligned, colors=[ALIGNED_RGB]))
        else:
            stream.log("world/wrist_camera/points/demo_after", rr.Clear(recursive=False))
        self._clouds_shown = True

    def on_end(self, summary: RunSummary) -> None:
        import rerun as rr

        if self._stream is None:
            return
        text = f"outcome {summary.outcome} after {summary.ticks} ticks" + (
            f": {summary.reason}" if summary.reason else ""
        )
        self._stream.log("run/summary", rr.TextLog(text, level="ERROR" if summary.outcome == "error" else "INFO"))
        self._stream.flush()
        self._stream.disconnect()
        self._stream = None
