"""robomimic files that are damaged or built wrongly (broken links, unreadable or wrongly typed datasets,
corrupted bytes) end in a ConversionError naming the file and the key, and nothing is written."""

import h5py
import numpy as np
import pytest

from fcbt.demos.convert.checks import ConversionError
from fcbt.demos.convert.robomimic import convert_robomimic
from tests.demos.test_convert_robomimic import make_hdf5, source

ACTIONS = "data/demo_0/actions"


def replaced(key, make):
    def edit(handle):
        del handle[key]
        make(handle, key)

    return edit


def link(target):
    def make(handle, key):
        handle[key] = target

    return make


def dataset(**options):
    def make(handle, key):
        handle.create_dataset(key, **options)

    return make


def unknown_filter(handle, key):
    stored = handle.create_dataset(
        key, shape=(4, 7), dtype="f8", chunks=(4, 7), compression=32001, allow_unknown_filter=True
    )
    stored.id.write_direct_chunk((0, 0), bytes(4 * 7 * 8))


def named_type(handle, key):
    handle[key] = np.dtype("f8")


CASES = {
    "a dangling link to obs": (
        replaced("data/demo_0/obs", link(h5py.SoftLink("/nowhere"))),
        r"cannot read data/demo_0/obs \(KeyError",
    ),
    "a dangling link to actions": (replaced(ACTIONS, link(h5py.SoftLink("/gone"))), "cannot read data/demo_0/actions"),
    "a dangling demo link": (lambda h: h.__setitem__("data/demo_7", h5py.SoftLink("/x")), "cannot read data/demo_7"),
    "data in a missing file": (
        replaced("data", link(h5py.ExternalLink("elsewhere.hdf5", "/data"))),
        r"cannot read data \(KeyError",
    ),
    "a filter that is not installed": (replaced(ACTIONS, unknown_filter), r"cannot read data/demo_0/actions \(OSError"),
    "a named datatype": (replaced(ACTIONS, named_type), "data/demo_0/actions is a named datatype, expected a dataset"),
    "an empty dataset": (replaced(ACTIONS, dataset(data=h5py.Empty("f8"))), "actions is float64 without data"),
    "a scalar": (replaced(ACTIONS, dataset(data=3.0)), r"actions is float64 \(\), expected numbers"),
    "a record type": (
        replaced(ACTIONS, dataset(data=np.zeros((4, 7), [("a", "f8")]))),
        "actions is .* expected numbers with",
    ),
    "booleans": (replaced(ACTIONS, dataset(data=np.zeros((4, 7), bool))), r"actions is bool \(4, 7\)"),
    "variable-length images": (
        replaced("data/demo_1/obs/robot0_eye_in_hand_image", dataset(shape=(4,), dtype=h5py.vlen_dtype(np.uint8))),
        "data/demo_1/obs/robot0_eye_in_hand_image is object",
    ),
    "a 3-D action array": (replaced(ACTIONS, dataset(data=np.zeros((4, 7, 1)))), r"actions is float64 \(4, 7, 1\)"),
    "text gripper positions": (
        replaced("data/demo_0/obs/robot0_gripper_qpos", dataset(data=np.array([[b"a", b"b"]] * 4))),
        "robot0_gripper_qpos is |S1",
    ),
    "a missing obs group": (lambda h: h.__delitem__("data/demo_1/obs"), "data/demo_1 has no 'obs'"),
    "no data group": (lambda h: h.__delitem__("data"), "the file has no 'data'"),
    "data as a dataset": (replaced("data", dataset(data=np.zeros(3))), "data is a dataset, expected a group"),
}


@pytest.mark.parametrize("name", CASES)
def test_a_damaged_file_is_a_conversion_error_naming_file_and_key(tmp_path, name):
    edit, message = CASES[name]
    path = tmp_path / "demo.hdf5"
    make_hdf5(path)
    with h5py.File(path, "a") as handle:
        edit(handle)
    with pytest.raises(ConversionError, match=message) as raised:
        convert_robomimic(path, tmp_path / "out", source(), task="t")
    assert str(raised.value).startswith(f"{path}: ")
    assert not (tmp_path / "out").exists()


def test_a_demo_numbered_with_other_digits_sorts_last_instead_of_failing(tmp_path):
    path = tmp_path / "demo.hdf5"
    make_hdf5(path, demos=1)
    with h5py.File(path, "a") as handle:
        handle.copy("data/demo_0", "data/demo_\u00b2")
    assert convert_robomimic(path, tmp_path / "out", source(), task="t").n_episodes == 2


def test_corrupted_bytes_end_in_a_conversion_error_or_a_conversion(tmp_path):
    good = tmp_path / "good.hdf5"
    make_hdf5(good, demos=1, n=2)
    data = good.read_bytes()
    rng = np.random.default_rng(5)
    failures = []
    for trial in range(40):
        damaged = bytearray(data)
        start = int(rng.integers(0, 4000))
        damaged[start : start + 8] = rng.integers(0, 256, 8, dtype=np.uint8).tobytes()
        path = tmp_path / f"damaged{trial}.hdf5"
        path.write_bytes(bytes(damaged))
        try:
            convert_robomimic(path, tmp_path / f"out{trial}", source(), task="t")
        except ConversionError as error:
            failures.append(str(error))
            assert str(error).startswith(f"{path}: ") and not (tmp_path / f"out{trial}").exists()
    assert failures  # some damage is found (the rest lands in data the checks accept)
