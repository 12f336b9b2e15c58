"""Malformed regression specs and run logs through ``fcbt test``: one located message each (file, and
line where there is one), exit 2, never a traceback."""

import json
import re

import pytest

from fcbt.cli import main
from fcbt.evaluation.regression import SpecError, check_spec, load_spec
from fcbt.evaluation.spec_file import EXPECT_KEYS

HEAD = "fcbt_spec: 1\ntree: tree.yaml\n"
WORLD = "world: {variation: default, seeds: [0]}\n"


def spec(expect: str = "expect: {outcome: success}\n", world: str = WORLD, head: str = HEAD) -> bytes:
    return (head + world + expect).encode()


ALIAS_BOMB = "".join(f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9)}]\n" for i in range(1, 8))


def without_column(text: str) -> str:
    """A located message with its column left out (``FILE:LINE:COL:`` as ``FILE:LINE:``), as the cases say them."""
    return re.sub(r"(:\d+):\d+:", r"\1:", text)


CASES = {
    # bytes that are not a spec's text
    "binary": (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xd8", ":1: not UTF-8 text: byte 0x89"),
    "latin-1": ("fcbt_spec: 1\nname: caf\u00e9\n".encode("latin-1"), ":2: not UTF-8 text: byte 0xe9"),
    "utf-16": ("fcbt_spec: 1\n".encode("utf-16"), ":1: the file is UTF-16 text"),
    "a NUL byte": (b"fcbt_spec: 1\nname: a\x00b\n", ":2: character U+0000 is not allowed"),
    "invalid YAML": (b"fcbt_spec: 1\nexpect: {outcome: [\n", ":3: invalid YAML"),
    "empty": (b"", ":1: the file is empty"),
    # the reader's bounds
    "an alias bomb": (("l0: &l0 [x]\n" + ALIAS_BOMB).encode(), "holds more than 100000 values"),
    "a recursive alias": (b"fcbt_spec: 1\nexpect: &e {outcome: *e}\n", "recursive alias"),
    "300 levels": (b"fcbt_spec: 1\nexpect: " + b"[" * 300 + b"]" * 300 + b"\n", ":2: nesting deeper than 100 levels"),
    "a python tag": (b"fcbt_spec: !!python/object:os.system 1\n", ":1: YAML tag !!python/object:os.system"),
    "a duplicate key": (b"fcbt_spec: 1\nfcbt_spec: 1\n", ":2: duplicate key 'fcbt_spec'"),
    # wrong shapes and types, at their lines
    "a list": (b"- fcbt_spec: 1\n", ":1: a spec is a mapping"),
    "an unknown key": (spec() + b"expected: {}\n", ":5: unknown key 'expected' in a spec"),
    "version true": (spec(head="fcbt_spec: true\ntree: tree.yaml\n"), ":1: needs 'fcbt_spec: 1' (got true)"),
    "version 2": (spec(head="fcbt_spec: 2\ntree: tree.yaml\n"), ":1: needs 'fcbt_spec: 1' (got 2)"),
    "a name that is a list": (spec() + b"name: [a]\n", ":5: name must be a non-empty string, got ['a']"),
    "a tree that is a number": (spec(head="fcbt_spec: 1\ntree: 5\n"), ":2: tree must be a non-empty string, got 5"),
    "no tree": (spec(head="fcbt_spec: 1\n"), ": needs 'tree'"),
    "max_ticks a string": (spec("expect: {max_ticks: lots}\n"), ":4: expect.max_ticks must be a whole number"),
    "max_ticks true": (spec("expect: {max_ticks: true}\n"), ":4: expect.max_ticks must be a whole number"),
    "success_rate 2": (
        spec("expect: {success_rate: 2}\n"),
        ":4: expect.success_rate must be a finite number in 0.0..1.0",
    ),
    "success_rate NaN": (spec("expect:\n  success_rate: .nan\n"), ":5: expect.success_rate must be a finite number"),
    "alignment a string": (spec("expect: {final_alignment_mm: '3'}\n"), ":4: expect.final_alignment_mm must be"),
    "alignment infinite": (spec("expect: {final_alignment_mm: .inf}\n"), ":4: expect.final_alignment_mm must be"),
    "an unknown outcome": (spec("expect: {outcome: won}\n"), ":4: expect.outcome must be one of success, failure"),
    "leaves a string": (spec("expect: {leaves_ran: lift}\n"), ":4: expect.leaves_ran must be a list of names"),
    "leaves of numbers": (
        spec("expect: {leaves_ran: [lift, 3]}\n"),
        ":4: each of expect.leaves_ran must be a non-empty",
    ),
    "an unknown expectation": (spec("expect: {outcomes: success}\n"), ":4: unknown key 'outcomes' in expect"),
    "expect a list": (spec("expect: [outcome]\n"), ":4: expect must be a mapping"),
    "a seed that is a string": (
        spec(world="world: {seeds: [0, one]}\n"),
        ":3: each of world.seeds must be a whole number",
    ),
    "a negative seed": (spec(world="world: {seeds: [-1]}\n"), ":3: each of world.seeds must be a whole number in 0.."),
    "a billion seeds": (spec(world="world: {seeds: {start: 0, count: 1000000000}}\n"), ":3: world.seeds.count must"),
    "an unknown world key": (spec(world="world: {seeds: [0], colour: red}\n"), ":3: unknown key 'colour' in world"),
    "a variation that is a list": (spec(world="world: {variation: [a], seeds: [0]}\n"), ":3: world.variation must be"),
    "an unknown sensor": (
        spec(world="world: {seeds: [0], sensor: webcam}\n"),
        ":3: world.sensor must be one of ideal, sr300",
    ),
    "an unknown perturbation": (
        spec(world="world: {seeds: [0], perturb: [wind]}\n"),
        ":3: each of world.perturb must be one of moved, slip, clutter, occluder, got 'wind'",
    ),
    "perturbations not a list": (
        spec(world="world: {seeds: [0], perturb: slip}\n"),
        ":3: world.perturb must be a list of perturbation names",
    ),
    "ticks per episode a string": (spec() + b"max_ticks_per_episode: many\n", ":5: max_ticks_per_episode must be"),
    "a run log that is a number": (b"fcbt_spec: 1\nrun_log: 5\nexpect: {outcome: success}\n", ":2: run_log must be"),
}


@pytest.mark.parametrize("name", CASES)
def test_a_malformed_spec_is_one_located_message(tmp_path, capsys, name):
    data, expected = CASES[name]
    path = tmp_path / "bad.fcbt.yaml"
    path.write_bytes(data)
    with pytest.raises(SpecError) as raised:
        load_spec(path)
    said = str(raised.value)
    assert said.startswith(f"{path}") and expected in without_column(said)
    assert re.match(rf"{re.escape(str(path))}(:\d+:\d+)?: ", said)  # FILE:LINE:COL: where it is located
    assert main(["test", str(path)]) == 2
    err = capsys.readouterr().err
    assert without_column(err).startswith(f"fcbt test: {path}") and expected in without_column(err)
    assert "Traceback" not in err and "internal error" not in err and err.count(str(path)) == 1


END = {"outcome": "success", "ticks": 10, "seconds": 1.0, "reason": "", "leaf_ticks": {"a": 1}, "leaf_names": {}}

LOGS = {
    "binary": (b"\x89PNG\x00\xff", "not UTF-8 text"),
    "not JSON": (b'{"event": "start"\nnot json\n', ":1: not a run log line"),
    "no end": (json.dumps({"event": "tick", "tick": 1, "changes": []}).encode(), "has no end line"),
    "ticks a string": (json.dumps({"event": "end", "summary": {**END, "ticks": "10"}}).encode(), "its ticks are '10'"),
    "outcome a number": (json.dumps({"event": "end", "summary": {**END, "outcome": 1}}).encode(), "its outcome is 1"),
    "alignment a list": (
        json.dumps({"event": "end", "summary": {**END, "last_alignment": [1]}}).encode(),
        "its last alignment is [1]",
    ),
    "leaf ticks a list": (
        json.dumps({"event": "end", "summary": {**END, "leaf_ticks": [1]}}).encode(),
        "leaf_ticks or leaf_names are not objects",
    ),
}


@pytest.mark.parametrize("name", LOGS)
def test_a_spec_whose_run_log_is_malformed_is_a_clear_error(tmp_path, capsys, name):
    data, expected = LOGS[name]
    (tmp_path / "run.jsonl").write_bytes(data)
    path = tmp_path / "recorded.fcbt.yaml"
    path.write_text("fcbt_spec: 1\nrun_log: run.jsonl\nexpect: {outcome: success, max_ticks: 20}\n")
    with pytest.raises(SpecError, match="run.jsonl") as raised:
        check_spec(load_spec(path))
    assert expected in str(raised.value)
    assert main(["test", str(path)]) == 2
    err = capsys.readouterr().err
    assert expected in err and "Traceback" not in err and "internal error" not in err


def test_a_missing_run_log_names_the_spec_and_the_log(tmp_path, capsys):
    path = tmp_path / "recorded.fcbt.yaml"
    path.write_text("fcbt_spec: 1\nrun_log: gone.jsonl\nexpect: {outcome: success}\n")
    assert main(["test", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: cannot read its run log {tmp_path / 'gone.jsonl'}" in err


def test_a_wellformed_recorded_run_still_passes_and_fails_as_before(tmp_path, capsys):
    (tmp_path / "run.jsonl").write_text(json.dumps({"event": "end", "summary": END}) + "\n")
    passing = tmp_path / "pass.fcbt.yaml"
    passing.write_text("fcbt_spec: 1\nrun_log: run.jsonl\nexpect: {outcome: success, max_ticks: 20, leaves_ran: [a]}\n")
    failing = tmp_path / "fail.fcbt.yaml"
    failing.write_text("fcbt_spec: 1\nrun_log: run.jsonl\nexpect: {max_ticks: 5}\n")
    assert check_spec(load_spec(passing)).passed
    assert main(["test", str(failing)]) == 1
    assert "took 10 ticks, at most 5 expected" in capsys.readouterr().out


def test_seeds_as_start_and_count_and_the_defaults(tmp_path):
    path = tmp_path / "range.fcbt.yaml"
    path.write_text("fcbt_spec: 1\ntree: t.yaml\nworld: {seeds: {start: 200, count: 3}}\nexpect: {success_rate: 1}\n")
    loaded = load_spec(path)
    assert loaded.seeds == (200, 201, 202) and loaded.variation == "default" and loaded.name == "range"
    assert loaded.tree == tmp_path / "t.yaml" and loaded.expect == {"success_rate": 1.0}


def test_a_spec_names_its_perturbations_once_each_in_the_registry_order(tmp_path):
    path = tmp_path / "perturbed.fcbt.yaml"
    world = "world: {seeds: [0], perturb: [slip, moved, slip]}\n"
    path.write_text("fcbt_spec: 1\ntree: t.yaml\n" + world + "expect: {max_ticks: 9}\n")
    assert load_spec(path).perturb == ("moved", "slip")
    path.write_text("fcbt_spec: 1\ntree: t.yaml\nworld: {seeds: [0]}\nexpect: {max_ticks: 9}\n")
    assert load_spec(path).perturb == ()


def test_the_pytest_plugin_reports_a_malformed_run_log_readably(pytester):
    pytester.path.joinpath("run.jsonl").write_bytes(b"\x89PNG\x00\xff")
    pytester.makefile(".fcbt.yaml", recorded="fcbt_spec: 1\nrun_log: run.jsonl\nexpect: {outcome: success}\n")
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*recorded.fcbt.yaml: its run log is not one: *run.jsonl: not a run log (not UTF-8*"])
    shown = result.stdout.str()
    assert "SpecError" not in shown and "def runtest" not in shown  # the message alone, no Python frames


def test_every_problem_of_a_spec_is_said_at_once_in_line_order(tmp_path):
    path = tmp_path / "typos.fcbt.yaml"
    path.write_bytes(spec("expect: {outcom: success, max_ticks: lots}\n", "world: {variaton: wide, seeds: [0]}\n"))
    with pytest.raises(SpecError) as raised:
        load_spec(path)
    assert str(raised.value).splitlines() == [
        f"{path}:3:9: unknown key 'variaton' in world; it has variation, seeds, sensor, perturb",
        f"{path}:4:10: unknown key 'outcom' in expect; it has {', '.join(EXPECT_KEYS)}",
        f"{path}:4:27: expect.max_ticks must be a whole number of at least 1, got 'lots'",
    ]
