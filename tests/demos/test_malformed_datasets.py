"""Malformed, incomplete and hostile demo datasets: each is a DemoDatasetError naming the file and what is
wrong (in ``demo info``, ``demo show`` and ``validate`` too, never a traceback), and reading a local
dataset never reaches for the network."""

import json
import re
import shutil
import socket

import cv2
import httpx
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from fcbt.cli import main
from fcbt.demos.dataset import load_demo_lerobot as lerobot_reader
from fcbt.demos.dataset import read_info
from fcbt.demos.parquet_reader import load_demo_parquet as parquet_reader
from fcbt.demos.schema import ACTION, DEPTH, MASK, METADATA, RGB, STATE, DemoDatasetError, demo_features, demo_metadata
from tests.demos.test_demo_dataset import CAMERA, write_fixture

READERS = [lerobot_reader, parquet_reader]
DATA_FILE = "data/chunk-000/file-000.parquet"
DEPTH_INFO = f"features.{DEPTH}.info"


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    root = tmp_path_factory.mktemp("pristine") / "demo"
    write_fixture(root, episodes=2, frames=3)
    return root


@pytest.fixture
def demo(pristine, tmp_path):
    """A fresh copy of a small valid two-episode demo, to break."""
    root = tmp_path / "demo"
    shutil.copytree(pristine, root)
    return root


@pytest.fixture
def no_network(monkeypatch):
    """Every way out to the network (name lookups, sockets, httpx's transports) fails and is recorded;
    the test asserts none was tried."""
    attempts = []

    def refuse(*args, **kwargs):
        attempts.append(args[1:2] or args[:1])
        raise OSError("this test allows no network access")

    monkeypatch.setattr(socket, "getaddrinfo", refuse)
    monkeypatch.setattr(socket, "create_connection", refuse)
    monkeypatch.setattr(socket.socket, "connect", refuse)
    monkeypatch.setattr(httpx.HTTPTransport, "handle_request", refuse)
    monkeypatch.setattr(httpx.AsyncHTTPTransport, "handle_async_request", refuse)
    return attempts


def edit_info(root, change):
    """``change(info, metadata)`` applied to ``meta/info.json`` and to every frame's ``fcbt.metadata``."""
    path = root / "meta" / "info.json"
    info = json.loads(path.read_text())
    table = pq.read_table(root / DATA_FILE)
    metadata = json.loads(table[METADATA][0].as_py())
    change(info, metadata)
    path.write_text(json.dumps(info))
    index = table.schema.get_field_index(METADATA)
    cells = pa.array([json.dumps(metadata)] * table.num_rows, type=table.schema.field(index).type)
    pq.write_table(table.set_column(index, table.schema.field(index), cells), root / DATA_FILE)


def setter(key, value, top=False):
    def change(info, metadata):
        (info if top else metadata)[key] = value

    change.top = top
    return change


def remover(key, top=False):
    def change(info, metadata):
        del (info if top else metadata)[key]

    change.top = top
    return change


def depth_unit_mm(info, metadata):
    info["features"][DEPTH]["info"]["depth_unit"] = "mm"


depth_unit_mm.top = True


def where(demo, change):
    """The file (and episode) a malformed field's message starts with."""
    return demo / "meta" / "info.json" if change.top else f"{demo / DATA_FILE} (episode 0)"


def scaled_pose(factor_row):
    T = CAMERA.T_tcp_cam.copy()
    factor, row = factor_row
    T[row] = T[row] * factor if row < 3 else [1, 2, 3, 4]
    return T.tolist()


MALFORMED_FIELDS = {
    "fps missing": (remover("fps", top=True), "fps is missing"),
    "fps zero": (setter("fps", 0, top=True), "fps must be an integer >= 1, got 0"),
    "fps a float": (setter("fps", 20.5, top=True), "fps must be an integer >= 1, got 20.5"),
    "fps true": (setter("fps", True, top=True), "fps must be an integer"),
    "episodes a string": (setter("total_episodes", "2", top=True), "total_episodes must be an integer"),
    "features a list": (setter("features", [], top=True), "features must be an object"),
    "camera_K missing": (remover("camera_K"), f"{METADATA}.camera_K is missing"),
    "K zeros": (setter("camera_K", [[0, 0, 0]] * 3), "camera_K must have positive focal lengths"),
    "K NaN": (setter("camera_K", [[float("nan"), 0, 16], [0, 20, 12], [0, 0, 1]]), "camera_K must hold finite"),
    "K infinite": (setter("camera_K", [[float("inf"), 0, 16], [0, 20, 12], [0, 0, 1]]), "camera_K must hold finite"),
    "K of strings": (setter("camera_K", [["20", 0, 16], [0, 20, 12], [0, 0, 1]]), "camera_K must be a 3x3"),
    "K 2x2": (setter("camera_K", [[20, 0], [0, 20]]), "camera_K must be a 3x3"),
    "K last row": (setter("camera_K", [[20, 0, 16], [0, 20, 12], [0, 1, 1]]), "camera_K must be a pinhole"),
    "width a float": (setter("camera_width", 32.5), "camera_width must be an integer >= 1, got 32.5"),
    "width a string": (setter("camera_width", "32"), "camera_width must be an integer"),
    "height missing": (remover("camera_height"), "camera_height is missing"),
    "T scaled": (setter("T_tcp_cam", scaled_pose((2.0, 0))), "T_tcp_cam must have an orthonormal rotation"),
    "T reflected": (setter("T_tcp_cam", np.diag([1.0, 1, -1, 1]).tolist()), "determinant +1"),
    "T last row": (setter("T_tcp_cam", scaled_pose((1.0, 3))), "T_tcp_cam must have the last row [0 0 0 1]"),
    "T sheared": (setter("T_tcp_cam", [[1, 0.3, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]), "orthonormal"),
    "T NaN": (setter("T_tcp_cam", [[float("nan")] * 4] * 4), "T_tcp_cam must hold finite"),
    "keyframes floats": (setter("keyframes", [1.5]), "keyframes must be a list of integer frame indices"),
    "keyframes outside": (setter("keyframes", [2, 99]), "keyframes must be increasing frame indices in 0..5"),
    "keyframes unsorted": (setter("keyframes", [3, 1]), "keyframes must be increasing"),
    "objects a string": (setter("object_names", "block"), "object_names must be a list of non-empty strings"),
    "objects numbers": (setter("object_names", [1, 2]), "object_names must be a list of non-empty strings"),
    "objects empty name": (setter("object_names", ["block", " "]), "object_names must be a list of non-empty"),
    "objects repeated": (setter("object_names", ["block", "block"]), "['block'] more than once"),
    "schema version true": (setter("fcbt_schema_version", True), "fcbt schema version True"),
    "depth in mm": (depth_unit_mm, f"{DEPTH_INFO}.depth_unit must be 'm'"),
    "sensor a number": (setter("sensor", 3), f"{METADATA}.sensor must be a string"),
    "data path escapes": (setter("data_path", "../../{chunk_index}.parquet", top=True), "data_path must be"),
    "data path fields": (setter("data_path", "data/{chunk_index.real}/{x}.parquet", top=True), "data_path must"),
    "data path wide": (setter("data_path", "data/{chunk_index:>999999999}.parquet", top=True), "data_path must"),
    "data path a number": (setter("data_path", 7, top=True), "data_path must be a relative path template"),
}


@pytest.mark.parametrize("case", MALFORMED_FIELDS, ids=str)
def test_a_malformed_info_field_is_named_with_the_file(demo, case):
    change, expected = MALFORMED_FIELDS[case]
    edit_info(demo, change)
    with pytest.raises(DemoDatasetError) as raised:
        read_info(demo)
    message = str(raised.value)
    assert message.startswith(f"{where(demo, change)}: ") and expected in message, message


MALFORMED_FILES = {
    "binary": (b"\x89PNG\r\n\x1a\n\x00\xff\xfe", "is not UTF-8 text"),
    "NUL bytes": (b"\x00\x00\x00", "is not valid JSON"),
    "a list": (b"[1, 2, 3]", "must be a JSON object, got list"),
    "a number": (b"42", "must be a JSON object, got int"),
    "deeply nested": (b"[" * 100_000 + b"]" * 100_000, "is not valid JSON"),
    "no version": (b"{}", "codebase_version must be a LeRobot v3 version"),
    "huge": (b" " * (17 * 2**20) + b"{}", "larger than 16 MiB"),
}


@pytest.mark.parametrize("case", MALFORMED_FILES, ids=str)
def test_an_info_file_that_is_not_a_json_object_is_named(demo, case):
    content, expected = MALFORMED_FILES[case]
    (demo / "meta" / "info.json").write_bytes(content)
    with pytest.raises(
        DemoDatasetError, match=f"^{re.escape(str(demo / 'meta' / 'info.json'))}: .*{re.escape(expected)}"
    ):
        read_info(demo)


@pytest.mark.parametrize("case", ["binary", "a list", "K NaN", "T reflected", "objects repeated"])
def test_demo_info_show_and_validate_report_a_malformed_info_without_a_traceback(demo, tmp_path, case, capsys):
    if case in MALFORMED_FILES:
        (demo / "meta" / "info.json").write_bytes(MALFORMED_FILES[case][0])
        expected, named = MALFORMED_FILES[case][1], "info.json"
    else:
        edit_info(demo, MALFORMED_FIELDS[case][0])
        expected, named = MALFORMED_FIELDS[case][1], str(where(demo, MALFORMED_FIELDS[case][0]))
    tree = tmp_path / "tree.yaml"
    tree.write_text(f"fcbt_tree: 1\ndemo: {{dataset: {demo.name}, episode: 0}}\nroot:\n  wait: {{ticks: 1}}\n")
    for command, code in (
        (["demo", "info", str(demo)], 2),
        (["demo", "show", str(demo), "--out", str(tmp_path / "sheet.png")], 2),
        (["validate", str(tree)], 3),
    ):
        assert main(command) == code, command
        err = capsys.readouterr().err
        assert named in err and expected in err and "Traceback" not in err, (command, err)
    assert not (tmp_path / "sheet.png").exists()


MISSING = {
    "tasks": "meta/tasks.parquet",
    "episodes": "meta/episodes/chunk-000/file-000.parquet",
    "data": DATA_FILE,
    "info": "meta/info.json",
}


@pytest.mark.parametrize("reader", READERS, ids=lambda r: r.__name__)
@pytest.mark.parametrize("missing", MISSING, ids=str)
def test_a_missing_file_is_named_and_the_network_is_never_tried(demo, reader, missing, no_network):
    (demo / MISSING[missing]).unlink()
    with pytest.raises(DemoDatasetError, match=re.escape(f"file missing: {demo / MISSING[missing]}")):
        reader(demo)
    assert no_network == []


@pytest.mark.parametrize("reader", READERS, ids=lambda r: r.__name__)
def test_an_episode_without_frames_in_its_data_file_is_an_error_not_a_download(demo, reader, no_network):
    path = demo / DATA_FILE
    table = pq.read_table(path)
    keep = pa.compute.not_equal(table["episode_index"], 1)
    pq.write_table(table.filter(keep), path)
    assert len(reader(demo, 0)[1]) == 3
    with pytest.raises(DemoDatasetError, match="episode 1 has no frames in .*file-000.parquet"):
        reader(demo, 1)
    assert no_network == []


def test_lerobot_reads_with_the_hub_switched_off(demo, no_network):
    from huggingface_hub import constants
    from huggingface_hub.errors import OfflineModeIsEnabled
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from fcbt.demos.local_files import hub_offline

    (demo / "meta" / "tasks.parquet").unlink()
    online = constants.HF_HUB_OFFLINE
    with pytest.raises(OfflineModeIsEnabled), hub_offline():
        LeRobotDataset("fcbt/demo", root=demo, episodes=[0])
    assert no_network == [] and online == constants.HF_HUB_OFFLINE
    assert not (demo / "meta" / "tasks.parquet").exists()


def replace_cell(root, column, row, value):
    """Row ``row`` of a data column set to ``value`` (the file's schema and metadata kept)."""
    path = root / DATA_FILE
    table = pq.read_table(path)
    index = table.schema.get_field_index(column)
    values = table[column].to_pylist()
    values[row] = value
    field = table.schema.field(index)
    pq.write_table(table.set_column(index, field, pa.array(values, type=field.type)), path)


def png(image):
    return {"bytes": cv2.imencode(".png", image)[1].tobytes(), "path": None}


BAD_FRAMES = {
    "grey image": (RGB, png(np.zeros((24, 32), np.uint8)), f"{RGB} is uint8 [24, 32, 1]"),
    "smaller image": (RGB, png(np.zeros((12, 16, 3), np.uint8)), f"{RGB} is uint8 [12, 16, 3], expected"),
    "image with alpha": (RGB, png(np.zeros((24, 32, 4), np.uint8)), f"{RGB} is uint8 [24, 32, 4]"),
    "NaN state": (STATE, [float("nan")] * 8, f"{STATE} holds a value that is not a finite number"),
    "zero quaternion": (STATE, [0.0] * 8, "quaternion (qx qy qz qw) has norm 0"),
    "infinite action": (ACTION, [float("inf")] + [0.0] * 6, f"{ACTION} holds a value that is not a finite"),
}


@pytest.mark.parametrize("reader", READERS, ids=lambda r: r.__name__)
@pytest.mark.parametrize("case", BAD_FRAMES, ids=str)
def test_a_frame_that_does_not_fit_the_camera_is_named(demo, reader, case):
    column, value, expected = BAD_FRAMES[case]
    replace_cell(demo, column, 4, value)
    with pytest.raises(DemoDatasetError) as raised:
        reader(demo, 1)
    message = str(raised.value)
    assert f"{demo}: episode 1 frame 1: " in message and expected in message, message
    assert len(reader(demo, 0)[1]) == 3


@pytest.mark.parametrize("reader", READERS, ids=lambda r: r.__name__)
@pytest.mark.parametrize("image", [None, {"bytes": None, "path": None}, {"bytes": b"not a png", "path": None}])
def test_an_image_cell_without_an_image_is_an_error(demo, reader, image):
    replace_cell(demo, RGB, 1, image)
    with pytest.raises(DemoDatasetError, match="cannot read episode 0"):
        reader(demo)


def test_demo_show_reports_a_grey_frame_without_a_traceback(demo, tmp_path, capsys):
    replace_cell(demo, RGB, 0, png(np.zeros((24, 32), np.uint8)))
    sheet = tmp_path / "sheet.png"
    assert main(["demo", "show", str(demo), "--out", str(sheet)]) == 2
    captured = capsys.readouterr()
    assert "episode 0 frame 0: observation.images.wrist is uint8 [24, 32, 1]" in captured.err
    assert "wrote" not in captured.out and not sheet.exists()


@pytest.mark.filterwarnings("ignore:invalid value encountered")
def test_non_finite_and_negative_depth_reads_as_invalid_in_both_readers(tmp_path):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from fcbt.demos.dataset_writer import lerobot_frame
    from fcbt.demos.schema import state_vector

    root = tmp_path / "holes"
    dataset = LeRobotDataset.create("fcbt/holes", fps=20, features=demo_features(CAMERA), root=root, use_videos=False)
    depth = np.full((24, 32), 0.4, np.float32)
    depth[0, :4] = [np.nan, np.inf, -np.inf, -0.2]
    frame = {
        RGB: np.zeros((24, 32, 3), np.uint8),
        DEPTH: depth,
        MASK: np.zeros((24, 32), np.uint8),
        STATE: state_vector(np.eye(4), 0.05),
        ACTION: np.zeros(7, np.float32),
    }
    dataset.add_frame(lerobot_frame({**frame, "task": "t"}, demo_metadata(CAMERA, ()), 0.0))
    dataset.save_episode()
    dataset.finalize()
    for reader in READERS:
        read = reader(root)[1][0].depth
        assert read.dtype == np.float32 and np.all(np.isfinite(read)), reader.__name__
        np.testing.assert_array_equal(read[0, :4], 0.0)
        np.testing.assert_array_equal(read[1:], np.float32(0.4))


def test_demo_show_out_must_be_a_writable_png(demo, tmp_path, capsys, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("keep me")
    for out, expected in (
        (tmp_path / "sheet.jpeg", "the contact sheet is a PNG, give a path ending in .png"),
        (tmp_path / "sheet", "give a path ending in .png"),
        (blocker / "sheet.png", f"{blocker} is a file, not a directory"),
        (blocker / "deeper" / "sheet.png", f"{blocker} is a file, not a directory"),
        (tmp_path, "give a path ending in .png"),
    ):
        assert main(["demo", "show", str(demo), "--out", str(out)]) == 2, out
        captured = capsys.readouterr()
        assert expected in captured.err and "wrote" not in captured.out, captured
    assert blocker.read_text() == "keep me"

    from pathlib import Path

    def refused(self, data):
        raise PermissionError(13, "Permission denied", str(self))

    sheet = tmp_path / "sheets" / "sheet.png"
    monkeypatch.setattr(Path, "write_bytes", refused)
    assert main(["demo", "show", str(demo), "--out", str(sheet)]) == 2
    captured = capsys.readouterr()
    assert "cannot write the contact sheet (Permission denied)" in captured.err and "wrote" not in captured.out
    assert not sheet.exists() and list(sheet.parent.iterdir()) == []


def test_an_existing_sheet_survives_a_failed_write(demo, tmp_path, monkeypatch, capsys):
    from pathlib import Path

    sheet = tmp_path / "sheet.png"
    sheet.write_bytes(b"old sheet")

    def refused(self, target):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Path, "replace", refused)
    assert main(["demo", "show", str(demo), "--out", str(sheet)]) == 2
    assert "No space left on device" in capsys.readouterr().err
    assert sheet.read_bytes() == b"old sheet" and sorted(p.name for p in tmp_path.iterdir()) == ["demo", "sheet.png"]


def test_a_calibration_stored_to_four_decimals_is_rigid_enough(demo):
    from fcbt.perception import se3

    T = se3.from_rotvec([0.3, -0.2, np.pi / 4], [0.01, 0.05, -0.1]).round(4)
    edit_info(demo, setter("T_tcp_cam", T.tolist()))
    np.testing.assert_array_equal(read_info(demo).camera.T_tcp_cam, T)
    T[:3, :3] *= 1.002
    edit_info(demo, setter("T_tcp_cam", T.tolist()))
    with pytest.raises(DemoDatasetError, match="orthonormal"):
        read_info(demo)


@pytest.mark.parametrize("reader", READERS, ids=lambda r: r.__name__)
@pytest.mark.parametrize("broken", ["tasks", "episodes", "data"], ids=str)
def test_a_truncated_parquet_file_is_named(demo, reader, broken, no_network):
    path = demo / MISSING[broken]
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(DemoDatasetError, match=re.escape(f"{path}: not a readable parquet file")):
        reader(demo)
    assert no_network == []
