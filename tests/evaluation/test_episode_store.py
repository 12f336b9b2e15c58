"""Episode keys and the episode store: content hashes that follow what a tree does and what a demo holds,
one file per episode written whole, and clear errors for a stored file that is not one."""

import dataclasses
import json
import shutil
from pathlib import Path

import pytest

from fcbt.evaluation.episode_job import load_keyed_tree as load_tree
from fcbt.evaluation.episode_key import EpisodeKey, code_hash, demo_hash, source_hash, tree_hash
from fcbt.evaluation.episode_store import EpisodeStore, EpisodeStoreError

ROOT = Path(__file__).resolve().parents[2]
KEY = EpisodeKey("t" * 64, "d" * 64, "c" * 64, "grasp", "default", "ideal", 3, 40)


def copy_tree(tmp_path: Path, text: str) -> Path:
    """The grasp tree's text (changed) beside a link to its dataset, so that it loads from tmp_path."""
    (tmp_path / "tasks").mkdir(exist_ok=True)
    datasets = tmp_path / "datasets"
    if not datasets.exists():
        datasets.symlink_to(ROOT / "datasets")
    path = tmp_path / "tasks" / f"tree{len(list((tmp_path / 'tasks').iterdir()))}.yaml"
    path.write_text(text)
    return path


def test_the_tree_hash_follows_what_the_tree_does_not_how_it_is_written(tmp_path):
    text = (ROOT / "tasks" / "grasp.yaml").read_text()
    original = tree_hash(load_tree(copy_tree(tmp_path, text)))
    commented = copy_tree(tmp_path, "# a comment\n" + text.replace("description: >", "description: >\n  Another."))
    assert tree_hash(load_tree(commented)) == original
    changed = copy_tree(tmp_path, text.replace("threshold_mm: 1.5", "threshold_mm: 1.4"))
    assert tree_hash(load_tree(changed)) != original
    assert tree_hash(load_tree(ROOT / "tasks" / "grasp.yaml")) == original  # the same wherever it lies


def test_the_demo_hash_follows_the_frames_not_where_the_dataset_lies(tmp_path):
    demo = load_tree(ROOT / "tasks" / "grasp.yaml").demo
    moved = dataclasses.replace(demo, path=str(tmp_path))
    assert demo_hash(moved) == demo_hash(demo)
    frames = list(demo.frames)
    rgb = frames[3].rgb.copy()
    rgb[10, 10, 0] ^= 1
    frames[3] = dataclasses.replace(frames[3], rgb=rgb)
    assert demo_hash(dataclasses.replace(demo, frames=frames)) != demo_hash(demo)


def test_the_code_hash_follows_every_source_file(tmp_path):
    package = tmp_path / "package"
    (package / "sub").mkdir(parents=True)
    (package / "a.py").write_text("x = 1\n")
    (package / "sub" / "b.py").write_text("y = 2\n")
    before = source_hash(package)
    assert source_hash(package) == before
    (package / "sub" / "b.py").write_text("y = 3\n")
    changed = source_hash(package)
    (package / "sub" / "c.py").write_text("")
    assert len({before, changed, source_hash(package)}) == 3
    assert len(code_hash()) == 64


def test_keys_differ_in_every_field_and_their_digest_is_stable():
    digests = {
        dataclasses.replace(KEY, **{f.name: value}).digest
        for f, value in zip(
            dataclasses.fields(KEY),
            ("x" * 64, "y" * 64, "z" * 64, "localise", "wide", "sr300", 4, 41, "moved"),
            strict=True,
        )
    }
    assert len(digests | {KEY.digest}) == 10
    assert KEY.digest == EpisodeKey(*KEY.as_dict().values()).digest


def test_a_stored_episode_comes_back_and_nothing_partial_is_left(tmp_path):
    store = EpisodeStore(tmp_path / "store")
    assert store.get(KEY) is None and len(store) == 0
    episode = {"seed": 3, "success": True, "ticks": 12, "alignment_trace": [{"translation_mm": 1.5}]}
    path = store.put(KEY, episode)
    assert store.get(KEY) == episode and len(store) == 1
    assert [p.name for p in (tmp_path / "store").iterdir()] == [path.name]
    stored = json.loads(path.read_text())
    assert stored["key"] == KEY.as_dict() and stored["fcbt_version"]


def test_a_damaged_or_foreign_stored_file_is_an_error_naming_it(tmp_path):
    store = EpisodeStore(tmp_path)
    store.path(KEY).write_text('{"key": ')
    with pytest.raises(EpisodeStoreError, match=f"{store.path(KEY)}: a stored episode that is not JSON"):
        store.get(KEY)
    other = dataclasses.replace(KEY, seed=4)
    store.put(other, {"seed": 4})
    shutil.copy(store.path(other), store.path(KEY))
    with pytest.raises(EpisodeStoreError, match="not the stored episode of its key; delete it"):
        store.get(KEY)
    (tmp_path / "file").write_text("")
    with pytest.raises(EpisodeStoreError, match="is a file, not a folder"):
        EpisodeStore(tmp_path / "file")
