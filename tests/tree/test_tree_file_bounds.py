"""The bounds a tree file is read within (size, kind of file, encoding, nesting, aliases), and the finite-number
check of every number parameter of every registered node type, declared once in params.py."""

import math
import os
import types
import typing
from pathlib import Path

import pytest

from fcbt.tree import registry
from fcbt.tree.bounded_yaml import MAX_BYTES, MAX_DEPTH, MAX_VALUES, RefusedError, compose
from fcbt.tree.loader import load_tree
from fcbt.tree.located import TreeValidationError
from fcbt.tree.params import declared_problems, fields_of, read_value
from fcbt.tree.spec import MAX_NODE_DEPTH

ROOT = Path(__file__).resolve().parents[2]
TREE = f"fcbt_tree: 1\ndemo: {{dataset: {ROOT / 'datasets' / 'grasp'}}}\nroot:\n  wait: {{ticks: 1}}\n"


def problems(path: Path) -> list[str]:
    with pytest.raises(TreeValidationError) as caught:
        load_tree(path)
    return [str(error) for error in caught.value.errors]


def test_a_file_over_the_size_limit_is_refused_as_a_whole(tmp_path):
    path = tmp_path / "huge.yaml"
    path.write_text(TREE + "# padding\n" * (MAX_BYTES // 10 + 1))
    assert problems(path) == [f"{path}: the file is larger than 1 MiB (a tree file is a few kB of text)"]


def test_a_file_just_under_the_size_limit_is_read(tmp_path):
    path = tmp_path / "long.yaml"
    path.write_text(TREE + "# padding\n" * ((MAX_BYTES - len(TREE)) // 10))
    assert load_tree(path).root.kind == "wait"


@pytest.mark.timeout(30)
def test_a_directory_or_a_fifo_is_refused_without_waiting_on_it(tmp_path):
    (tmp_path / "folder.yaml").mkdir()
    os.mkfifo(tmp_path / "pipe.yaml")
    for name in ("folder.yaml", "pipe.yaml"):
        assert problems(tmp_path / name) == [f"{tmp_path / name}: not a regular file"]


def test_a_missing_file_is_a_located_error(tmp_path):
    assert problems(tmp_path / "none.yaml") == [f"{tmp_path / 'none.yaml'}: cannot read (No such file or directory)"]


def test_a_utf8_byte_order_mark_is_read(tmp_path):
    path = tmp_path / "bom.yaml"
    path.write_bytes(b"\xef\xbb\xbf" + TREE.encode())
    assert load_tree(path).root.kind == "wait"


def test_nesting_is_read_up_to_the_bound_and_refused_beyond_it():
    assert compose("[" * MAX_DEPTH + "]" * MAX_DEPTH) is not None
    with pytest.raises(RefusedError, match=f"nesting deeper than {MAX_DEPTH} levels"):
        compose("[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1))


def test_aliases_within_the_bound_are_read_and_share_a_body(tmp_path):
    path = tmp_path / "aliases.yaml"
    body = "      - servo: &careful {frame: 3, object: cube_main, gain: 0.5}\n      - servo: *careful\n"
    path.write_text(TREE.replace("  wait: {ticks: 1}\n", "  sequence:\n    children:\n" + body))
    leaves = [node for node in load_tree(path).root.walk() if not node.children]
    assert [(leaf.kind, leaf.params.gain, leaf.line) for leaf in leaves] == [("servo", 0.5, 6), ("servo", 0.5, 7)]


def test_an_alias_expansion_just_over_the_bound_is_refused():
    items = MAX_VALUES // 2
    text = f"a: &a [{', '.join(['x'] * items)}]\nb: [*a, *a]\n"
    with pytest.raises(RefusedError, match=f"more than {MAX_VALUES} values") as caught:
        compose(text)
    assert caught.value.line == 2


def _number_fields():
    """(node type, field, whether it holds a list) for every number parameter of every registered node type."""
    for node_type in registry.node_types():
        for field in fields_of(node_type.params).values():
            options = typing.get_args(field.hint) if typing.get_origin(field.hint) is types.UnionType else ()
            if field.hint is float or float in options:
                yield node_type.name, field, False
            elif typing.get_origin(field.hint) is tuple and typing.get_args(field.hint)[0] is float:
                yield node_type.name, field, True


NUMBER_FIELDS = list(_number_fields())


def test_the_number_parameters_include_the_ones_users_reported():
    names = {(kind, field.name) for kind, field, _ in NUMBER_FIELDS}
    expected = {("servo", "threshold_mm"), ("wait", "seconds"), ("timeout", "seconds"), ("move", "rotation_deg")}
    assert expected | {("track", "slow_mm"), ("measure", "max_chroma_shift")} <= names


@pytest.mark.parametrize("kind, field, listed", NUMBER_FIELDS, ids=lambda v: getattr(v, "name", v))
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 10**400, True])
def test_every_number_parameter_refuses_non_finite_values_and_bools(kind, field, listed, bad):
    value = [0.0, bad, 0.0] if listed else bad
    ok, converted, message = read_value(field.name, field.hint, value)
    assert (ok, converted) == (False, None)
    assert message.startswith(f"{field.name} must be ")
    assert ("finite" in message) is not isinstance(bad, bool)


@pytest.mark.parametrize("kind, field, listed", NUMBER_FIELDS, ids=lambda v: getattr(v, "name", v))
def test_parameters_made_in_code_with_nan_are_reported_too(kind, field, listed):
    params_type = registry.get(kind).params
    required = {name: 0 for name, f in fields_of(params_type).items() if f.required and f.hint is int}
    required |= {name: "x" for name, f in fields_of(params_type).items() if f.required and f.hint is str}
    params = params_type(**required, **{field.name: (math.nan, 0.0, 0.0) if listed else math.nan})
    found = [message for name, message in declared_problems(params) if name == field.name]
    assert len(found) == 1 and "finite number" in found[0]


def test_nodes_nested_through_included_files_are_bounded(tmp_path):
    """Each file is within the YAML bounds, but a chain of includes nests nodes without end (a traceback
    once Python's stack ran out): the loader stops at MAX_NODE_DEPTH nodes with a located message."""
    for index in range(6):
        leaf = f"{{include: {{file: part{index + 1}.yaml}}}}" if index < 5 else "{wait: {ticks: 1}}"
        body = leaf
        for _ in range(20):
            body = f"{{sequence: [{body}]}}"
        demo = TREE.splitlines()[1] + "\n" if index == 0 else ""
        (tmp_path / f"part{index}.yaml").write_text(f"fcbt_tree: 1\n{demo}root: {body}\n")
    found = problems(tmp_path / "part0.yaml")
    assert len(found) == 1
    assert found[0].startswith(str(tmp_path / "part3.yaml") + ":2:19: root/sequence[0]/")
    assert found[0].endswith(f"/sequence[0]: nodes nested deeper than {MAX_NODE_DEPTH} levels (included files too)")
