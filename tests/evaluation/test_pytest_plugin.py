"""The pytest plugin collects ``*.fcbt.yaml`` specs as tests and reports failures readably."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def grasp_tree_with(old: str, new: str) -> str:
    text = (ROOT / "tasks" / "grasp.yaml").read_text()
    assert old in text
    return text.replace(old, new).replace("../datasets/grasp", str(ROOT / "datasets" / "grasp"))


@pytest.mark.render
def test_a_deliberately_broken_tree_fails_its_spec_with_episode_leaf_and_reason(pytester):
    # the hold is checked against the demo's open fingers (frame 2) instead of its closed ones: every grasp fails it
    (pytester.path / "reactions").symlink_to(ROOT / "tasks" / "reactions")
    pytester.makefile(".yaml", broken=grasp_tree_with("held: 26,", "held: 2,"))
    pytester.makefile(
        ".fcbt.yaml",
        broken="fcbt_spec: 1\ntree: broken.yaml\nworld: {variation: default, seeds: [3]}\nexpect: {outcome: success}\n",
    )
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*broken.fcbt.yaml: broken: FAILED*", "*seed 3: outcome failure, expected success (*"])
    assert "Traceback" not in result.stdout.str()


def test_a_malformed_spec_is_a_readable_failure(pytester):
    pytester.makefile(".fcbt.yaml", bad="fcbt_spec: 1\nworld: {seeds: [0]}\nexpect: {outcome: success}\n")
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*bad.fcbt.yaml: needs 'tree'*"])


def test_specs_are_collected_beside_normal_tests(pytester):
    pytester.makepyfile(test_plain="def test_one():\n    assert True\n")
    pytester.makefile(".fcbt.yaml", nothing="fcbt_spec: 1\n")
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--collect-only", "-q")
    result.stdout.fnmatch_lines(["*test_plain.py::test_one*"])
    result.stdout.fnmatch_lines(["*nothing.fcbt.yaml::nothing*"])


def test_fcbt_test_checks_a_recorded_run(capsys):
    from fcbt.cli import main

    assert main(["test", str(ROOT / "tests" / "specs" / "grasp_recorded.fcbt.yaml")]) == 0
    assert "passed" in capsys.readouterr().out
