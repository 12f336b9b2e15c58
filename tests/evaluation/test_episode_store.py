"""Episode keys and the episode store: content hashes that follow what a tree does and what a demo holds,
one file per episode written whole, and clear errors for a stored file that is not one."""

import dataclasses
import json
from pathlib import Path

import pytest

from fcbt.evaluation.episode_job import load_keyed_tree as load_tree
from fcbt.evaluation.episode_key import EpisodeKey, code_hash, demo_hash, source_hash, tree_hash
from fcbt.evaluation.episode_store import EpisodeStore, EpisodeStoreError

ROOT = Path(__file__).resolve().parents[2]
KEY = EpisodeKey("t" * 64, "d" * 64, "c" * 64, "grasp", "default", "ideal", 3, 40)


def copy_tree(tmp_path: Path, text: str) -> Path:
    """The grasp tree's text (changed) beside links to its dataset and the subtrees it includes, so that it
    loads from tmp_path."""
    (tmp_path / "tasks").mkdir(exist_ok=True)
    datasets, reactions = tmp_path / "datasets", tmp_path / "tasks" / "reactions"
    if not datasets.exists():
        datasets.symlink_to(ROOT / "datasets")
        reactions.symlink_to(ROOT / "tasks" / "reactions")
    path = tmp_path / "tasks" / f"tree{len(list((tmp_path / 'tasks').glob('tree*.yaml')))}.yaml"
    path.write_text(text)
    return path


def test_the_tree_hash_follows_what_the_tree_does_not_how_it_is_written(tmp_path):
    text = (ROOT / "tasks" / "grasp.yaml").read_text()
    original = tree_hash(load_tree(copy_tree(tmp_path, text)))
    commented = copy_tree(tmp_path, "# a comment\n" + text.replace("description: >", "description: >\n  Another."))
    assert tree_hash(load_tree(commented)) == original
    changed = copy_tree(tmp_path, text.replace("held: 26", "held: 25"))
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


EPISODE = {
    "seed": 3,
    "success": True,
    "outcome": "success",
    "task_success": True,
    "ticks": 12,
    "seconds": 1.5,
    "object_position_m": [0.1, 0.0, 0.8],
    "object_yaw_deg": 12.5,
    "final_alignment_mm": 0.8,
    "final_alignment_deg": 0.2,
    "true_error_mm": None,
    "true_error_deg": None,
    "failure": "",
    "leaf_ticks": {"root/servo": 12},
    "leaf_names": {"root/servo": "servo"},
    "alignment_trace": [{"tick": 1, "leaf": "servo", "translation_mm": 1.5, "rotation_deg": 0.3}],
    "perturb": "moved",
    "perturbations": [{"tick": 7, "kind": "moved", "object": "cube_main", "phase": "approach", "shift_m": 0.021}],
}


def test_a_stored_episode_comes_back_and_nothing_partial_is_left(tmp_path):
    store = EpisodeStore(tmp_path / "store")
    assert store.get(KEY) is None and len(store) == 0
    path = store.put(KEY, EPISODE)
    assert store.get(KEY) == EPISODE and len(store) == 1
    assert [p.name for p in (tmp_path / "store").iterdir()] == [path.name]
    stored = json.loads(path.read_text())
    assert stored["key"] == KEY.as_dict() and stored["fcbt_version"]


def test_a_real_episode_record_fits_the_schema():
    from fcbt.evaluation.episode import run_episode
    from fcbt.evaluation.episode_schema import episode_problem

    episode = run_episode(str(ROOT / "tasks" / "grasp.yaml"), "default", 0, 3)
    assert episode_problem(json.loads(json.dumps(episode))) is None


def _stored(**changes) -> bytes:
    """The file the store writes for KEY, with top-level fields or episode fields (``episode_NAME``) changed."""
    stored = {"format": 1, "key": KEY.as_dict(), "fcbt_version": "0", "stored_at": "now", "episode": dict(EPISODE)}
    for name, value in changes.items():
        if name.startswith("episode_"):
            stored["episode"][name.removeprefix("episode_")] = value
        else:
            stored[name] = value
    return json.dumps(stored).encode()


BAD_FILES = {
    "not JSON": (b'{"key": ', "not JSON"),
    "binary": (b"\x89PNG\r\n\x1a\n\x00\xff", "not UTF-8"),
    "deeply nested": (b"[" * 100_000 + b"]" * 100_000, "nested more than"),
    "nested in a field": (_stored(episode_leaf_names={"a": {"b": {"c": {"d": {"e": "f"}}}}}), "must be str"),
    "a list": (b"[1, 2]", "must be a mapping"),
    "ticks a string": (_stored(episode_ticks="12"), "episode.ticks must be int"),
    "success a number": (_stored(episode_success=1), "episode.success must be bool"),
    "seed true": (_stored(episode_seed=True), "got bool"),
    "trace not a list": (_stored(episode_alignment_trace={"a": 1}), "must be a list"),
    "a field missing": (json.dumps({"format": 1, "key": KEY.as_dict()}).encode(), "lacks"),
    "an unknown field": (_stored(extra=1), "unknown fields"),
    "a huge string": (_stored(episode_failure="x" * 20_000), "at most 10000"),
    "another key": (_stored(key={**KEY.as_dict(), "seed": 4}), "another episode's key"),
    "another seed": (_stored(episode_seed=4), "seed 4"),
    "another format": (_stored(format=2), "format 2"),
    "a number of 5000 digits": (_stored().replace(b'"ticks": 12', b'"ticks": ' + b"9" * 5000), "not JSON fcbt reads"),
}


@pytest.mark.parametrize(("data", "says"), BAD_FILES.values(), ids=BAD_FILES.keys())
def test_a_bad_stored_file_is_a_missing_episode_named_in_a_warning(tmp_path, data, says):
    warnings = []
    store = EpisodeStore(tmp_path, warn=warnings.append)
    store.path(KEY).write_bytes(data)
    assert store.get(KEY) is None
    assert len(warnings) == 1 and warnings[0].startswith(f"{store.path(KEY)}: not a stored episode (")
    assert says in warnings[0] and warnings[0].endswith("computing the episode again")
    store.put(KEY, EPISODE)  # computed again: replaced whole
    assert store.get(KEY) == EPISODE and len(warnings) == 1


def test_a_file_over_the_size_limit_is_not_read_whole(tmp_path):
    from fcbt.evaluation.episode_schema import StoreLimits

    warnings = []
    store = EpisodeStore(tmp_path, StoreLimits(file_bytes=1000), warnings.append)
    store.path(KEY).write_bytes(_stored(episode_failure="x" * 2000))
    assert store.get(KEY) is None and "over 1000 bytes" in warnings[0]


def test_an_episode_that_does_not_fit_the_schema_is_not_stored(tmp_path):
    store = EpisodeStore(tmp_path)
    with pytest.raises(EpisodeStoreError, match="not storing an episode that does not fit the schema"):
        store.put(KEY, {"seed": 3})
    assert not list(tmp_path.iterdir())


def test_an_unreadable_store_is_an_error_naming_it(tmp_path):
    store = EpisodeStore(tmp_path)
    store.path(KEY).mkdir()
    with pytest.raises(EpisodeStoreError, match=f"{store.path(KEY)}: cannot read a stored episode"):
        store.get(KEY)
    (tmp_path / "file").write_text("")
    with pytest.raises(EpisodeStoreError, match="is a file, not a folder"):
        EpisodeStore(tmp_path / "file")
