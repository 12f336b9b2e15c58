"""Masks that LeRobot shows and counts right: palette PNGs of the ids' codes, whose colours a conversion to RGB
shows, whose codes LeRobot's viewer shows as distinct greys, whose statistics are one channel; fcbt reads
back the same ids, from schema 3 and from schema 2's grey PNGs of ids, which ``fcbt demo upgrade`` rewrites."""

import io
import json
import warnings

import numpy as np
import PIL.Image
import pyarrow.parquet as pq
import pytest

import fcbt.demos.dataset_writer as dataset_writer
import fcbt.demos.schema as schema
from fcbt.cli import main
from fcbt.demos.dataset import load_demo_lerobot, read_info, write_demo
from fcbt.demos.frame_codec import MASK_COLOURS, decode_mask, mask_frame
from fcbt.demos.local_files import hub_offline
from fcbt.demos.parquet_reader import load_demo_parquet
from fcbt.demos.schema import DEPTH, MASK, RGB
from tests.demos.test_demo_dataset import CAMERA
from tests.demos.test_lerobot_tools import _episodes

READERS = [load_demo_lerobot, load_demo_parquet]
OBJECTS = ("peg", "hole", "pin")


def _png(image: PIL.Image.Image) -> bytes:
    packed = io.BytesIO()
    image.save(packed, format="PNG")
    return packed.getvalue()


def _lerobot(root, **options):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    with hub_offline():
        return LeRobotDataset(f"fcbt/{root.name}", root=root, **options)


def _stored_masks(root) -> list[PIL.Image.Image]:
    images = []
    for path in sorted((root / "data").glob("*/*.parquet")):
        for cell in pq.read_table(path).column(MASK).to_pylist():
            images.append(PIL.Image.open(io.BytesIO(cell["bytes"])))
    return images


def _assert_same_frames(root, episodes):
    for reader in READERS:
        for number, written in enumerate(episodes):
            _, frames = reader(root, number)
            for frame, original in zip(frames, written, strict=True):
                np.testing.assert_array_equal(frame.mask, original[MASK])
                np.testing.assert_array_equal(frame.rgb, original[RGB])
                np.testing.assert_array_equal(frame.depth, original[DEPTH])


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    root = tmp_path_factory.mktemp("palette") / "pegs"
    episodes = _episodes(2, "insert the pegs", len(OBJECTS))
    write_demo(root, CAMERA, OBJECTS, 20, episodes)
    return root, episodes


def test_every_id_survives_a_palette_png_and_a_grey_png_of_ids_reads_as_ids():
    ids = np.arange(256, dtype=np.uint8).reshape(16, 16)
    image = PIL.Image.open(io.BytesIO(_png(mask_frame(ids))))
    assert image.mode == "P"
    np.testing.assert_array_equal(decode_mask(_png(mask_frame(ids))), ids)
    np.testing.assert_array_equal(decode_mask(_png(PIL.Image.fromarray(ids, mode="L"))), ids)
    np.testing.assert_array_equal(decode_mask(_png(mask_frame(np.zeros((3, 4), np.uint8)))), 0)
    np.testing.assert_array_equal(np.array(image.convert("RGB")), MASK_COLOURS[ids])


def test_the_first_ids_have_distinct_bright_colours_and_the_background_is_black():
    colours = MASK_COLOURS[:11].astype(int)
    assert colours[0].tolist() == [0, 0, 0]
    assert colours[1:].max(axis=1).min() >= 200  # every object bright
    distances = np.abs(colours[1:, None] - colours[None, 1:]).sum(axis=2)
    assert distances[~np.eye(10, dtype=bool)].min() >= 60


def test_lerobot_reads_one_channel_statistics_of_the_codes(demo):
    root, episodes = demo
    stats = _lerobot(root).meta.stats[MASK]
    assert {name: np.shape(value) for name, value in stats.items() if name != "count"} == {
        name: (1, 1, 1) for name in ("min", "max", "mean", "std", "q01", "q10", "q50", "q90", "q99")
    }
    codes = np.stack([np.array(image) for image in _stored_masks(root)]).astype(float) / 255.0
    ids = np.stack([frame[MASK] for episode in episodes for frame in episode])
    assert codes.max() == pytest.approx(192 / 255) and codes.min() == 0  # id 3's code, and the background
    assert np.ravel(stats["max"])[0] == pytest.approx(codes.max())
    assert np.ravel(stats["mean"])[0] == pytest.approx(codes.mean(), rel=1e-6)
    assert np.ravel(stats["std"])[0] == pytest.approx(codes.std(), rel=1e-4)
    assert int(np.ravel(stats["count"])[0]) == len(ids)


def test_every_reader_gives_back_the_ids_written(demo):
    root, episodes = demo
    _assert_same_frames(root, episodes)


def test_lerobot_dataset_viz_shows_every_object_in_its_own_non_black_grey(demo, tmp_path):
    import rerun.recording
    from lerobot.scripts.lerobot_dataset_viz import visualize_dataset

    root, episodes = demo
    with hub_offline():
        # as lerobot-dataset-viz --episode-index 1 loads and shows it
        recording = visualize_dataset(_lerobot(root, episodes=[1]), 1, save=True, output_dir=tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        chunks = list(rerun.recording.load_recording(recording).chunks())
    (chunk,) = [chunk for chunk in chunks if str(chunk.entity_path) == f"/{MASK}"]
    batch = chunk.to_record_batch()
    rows = zip(batch.column("frame_index").to_pylist(), batch.column("Image:buffer").to_pylist(), strict=True)
    shown = [
        np.asarray(pixels, np.uint8).reshape(CAMERA.height, CAMERA.width)
        for _, pixels in sorted(rows, key=lambda row: row[0])
    ]
    assert len(shown) == len(episodes[1])
    for image, frame in zip(shown, episodes[1], strict=True):
        ids = frame[MASK]
        assert (image[ids == 0] == 0).all()
        greys = {object_id: set(image[ids == object_id].tolist()) for object_id in range(1, len(OBJECTS) + 1)}
        assert all(len(grey) == 1 and min(grey) >= 64 for grey in greys.values()), greys
        assert len({min(grey) for grey in greys.values()}) == len(OBJECTS)


@pytest.fixture
def schema_2_demo(tmp_path, monkeypatch):
    """A demo as fcbt wrote schema 2: masks as grey PNGs of the ids, LeRobot's own statistics of them."""

    def grey_ids(mask):
        return PIL.Image.fromarray(np.asarray(mask, np.uint8), mode="L")

    episodes = _episodes(3, "insert the pegs", len(OBJECTS))
    with monkeypatch.context() as old:
        old.setattr(schema, "SCHEMA_VERSION", 2)
        old.setattr(dataset_writer, "mask_frame", grey_ids)
        old.setattr(dataset_writer, "keep_mask_stats", lambda dataset: None)
        write_demo(tmp_path / "old", CAMERA, OBJECTS, 20, episodes)
    assert {image.mode for image in _stored_masks(tmp_path / "old")} == {"L"}
    return tmp_path / "old", episodes


def test_a_schema_2_demo_reads_and_upgrades_to_palette_masks_with_every_frame_the_same(schema_2_demo, capsys):
    root, episodes = schema_2_demo
    assert read_info(root).schema_version == 2
    assert np.shape(_lerobot(root).meta.stats[MASK]["mean"]) == (3, 1, 1)
    _assert_same_frames(root, episodes)
    assert main(["demo", "upgrade", str(root)]) == 0
    assert "upgraded to the current layout" in capsys.readouterr().out
    assert [read_info(root, episode).schema_version for episode in range(2)] == [3, 3]
    assert {image.mode for image in _stored_masks(root)} == {"P"}
    _assert_same_frames(root, episodes)
    stats = _lerobot(root).meta.stats[MASK]
    assert np.shape(stats["mean"]) == np.shape(stats["q99"]) == (1, 1, 1)
    written = json.loads((root / "meta" / "stats.json").read_text())[MASK]
    assert np.shape(written["max"]) == (1, 1, 1) and written["count"] == [sum(len(e) for e in episodes)]
    assert main(["demo", "upgrade", str(root)]) == 0
    assert "already in the current layout" in capsys.readouterr().out


def test_an_upgrade_that_cannot_read_a_mask_says_so_and_leaves_the_dataset_as_it_was(schema_2_demo, capsys):
    import pyarrow as pa

    root, _ = schema_2_demo
    data = root / "data" / "chunk-000" / "file-000.parquet"
    table = pq.read_table(data)
    cells = table.column(MASK).to_pylist()
    cells[2] = {"bytes": b"not a PNG", "path": cells[2]["path"]}
    field = table.schema.field(MASK)
    pq.write_table(table.set_column(table.column_names.index(MASK), field, pa.array(cells, field.type)), data)
    before = {path: path.read_bytes() for path in root.rglob("*") if path.is_file()}
    assert main(["demo", "upgrade", str(root)]) == 2
    error = capsys.readouterr().err
    assert f"{data}: cannot upgrade its masks" in error and "not upgraded (left as they were)" in error
    assert {path: path.read_bytes() for path in root.rglob("*") if path.is_file()} == before
    assert sorted(path.name for path in root.parent.iterdir()) == ["old"]
