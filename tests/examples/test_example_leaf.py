"""The example plugin (examples/fcbt_example_leaf) found through its real ``fcbt.nodes`` entry point.

Nothing is installed: each check runs fcbt in a subprocess whose ``PYTHONPATH`` holds the plugin's
source and a generated ``.dist-info`` folder with the entry points its pyproject.toml declares, which
is what ``pip install`` would leave for ``importlib.metadata`` to find. The test process itself never
imports the plugin, so the registry the other tests see holds the built-in node types only.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tomllib
from importlib.metadata import entry_points
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "fcbt_example_leaf"
TREE = EXAMPLE / "grasp_checked.yaml"
BAD_TREE = """fcbt_tree: 1
demo: {dataset: ../datasets/grasp}
root:
  sequence:
    - focus: {object: cube_main}
    - check_depth:
        frame: 5
        min_valid: 1.5
    - check_depth: {frame: 0, object: cube_main, max_depth_m: 0.2}
    - check_depth: {frame: 0, min_depth_m: 0.3, max_depth_m: 0.1}
"""
BAD_TREE_ERRORS = [
    "bad.yaml:8:9: root/sequence[1]/check_depth: min_valid must be in (0, 1], got 1.5",
    "bad.yaml:9:7: root/sequence[2]/check_depth: the demo's own depth at frame 0 is valid over 0% of 'cube_main', "
    "under min_valid 0.9 (check min_depth_m and max_depth_m)",
    "bad.yaml:10:49: root/sequence[3]/check_depth: max_depth_m must be above min_depth_m (0.3), got 0.1",
    "bad.yaml: 3 errors",
]


@pytest.fixture(scope="module")
def plugin_site(tmp_path_factory) -> Path:
    """A folder with the ``.dist-info`` that installing the example would write (entry points included)."""
    project = tomllib.loads((EXAMPLE / "pyproject.toml").read_text())["project"]
    site = tmp_path_factory.mktemp("site")
    info = site / f"{project['name'].replace('-', '_')}-{project['version']}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {project['name']}\nVersion: {project['version']}\n")
    lines = []
    for group, declared in project["entry-points"].items():
        lines += [f"[{group}]", *(f"{name} = {target}" for name, target in declared.items()), ""]
    (info / "entry_points.txt").write_text("\n".join(lines))
    return site


def fcbt(*args: str, site: Path | None, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """``fcbt ARGS`` in a fresh process that sees the plugin's source, and its entry point if ``site``."""
    paths = [str(p) for p in (site, EXAMPLE / "src", ROOT) if p is not None]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(paths)}
    command = [sys.executable, "-m", "fcbt.cli", *args] if args[0] != "-m" else [sys.executable, *args]
    return subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def test_the_declared_entry_point_names_the_leaf_module():
    project = tomllib.loads((EXAMPLE / "pyproject.toml").read_text())["project"]
    assert project["entry-points"]["fcbt.nodes"] == {"check_depth": "fcbt_example_leaf.check_depth"}
    assert (EXAMPLE / "src" / "fcbt_example_leaf" / "check_depth.py").is_file()


def test_the_guide_quotes_the_example_as_it_is():
    """docs/writing_a_leaf.md walks through check_depth.py: every Python block it shows is in the file."""
    source = (EXAMPLE / "src" / "fcbt_example_leaf" / "check_depth.py").read_text()
    guide = (ROOT / "docs" / "writing_a_leaf.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", guide, re.S)
    assert len(blocks) == 4
    for block in blocks:
        assert block in source, f"docs/writing_a_leaf.md shows code check_depth.py does not have:\n{block}"


def test_the_example_tree_validates_and_renders_with_the_plugin(plugin_site):
    validated = fcbt("validate", str(TREE), site=plugin_site)
    assert validated.returncode == 0, validated.stderr
    assert "ok (12 leaves, demo grasp with 31 frames)" in validated.stdout
    rendered = fcbt("render", str(TREE), "--ascii", site=plugin_site)
    assert rendered.returncode == 0, rendered.stderr
    assert "check depth @5 cube_main | depth over 90%" in rendered.stdout


def test_without_the_entry_point_check_depth_is_an_unknown_node_type():
    """The leaf comes from the entry point: with the plugin importable but not declared, fcbt knows no such type."""
    if any(ep.name == "check_depth" for ep in entry_points(group="fcbt.nodes")):
        pytest.skip("fcbt-example-leaf is installed in this environment (pip uninstall -y fcbt-example-leaf)")
    result = fcbt("validate", str(TREE), site=None)
    assert result.returncode == 3
    assert f"{TREE}:30" in result.stderr and "unknown node type 'check_depth'" in result.stderr


def test_bad_parameters_are_reported_with_file_and_line(plugin_site, tmp_path):
    (tmp_path / "trees").mkdir()
    (tmp_path / "trees" / "bad.yaml").write_text(BAD_TREE)
    (tmp_path / "datasets").symlink_to(ROOT / "datasets")
    result = fcbt("validate", "bad.yaml", site=plugin_site, cwd=tmp_path / "trees")
    assert result.returncode == 3
    assert result.stderr.splitlines() == BAD_TREE_ERRORS


def test_the_generated_schema_has_the_plugin_node_type(plugin_site, tmp_path):
    result = fcbt("schema", "--out", str(tmp_path / "schema.json"), site=plugin_site)
    assert result.returncode == 0, result.stderr
    node = json.loads((tmp_path / "schema.json").read_text())["$defs"]["check_depth"]["properties"]["check_depth"]
    assert node["additionalProperties"] is False and node["required"] == ["frame"]
    min_valid = node["properties"]["min_valid"]
    assert (min_valid["exclusiveMinimum"], min_valid["maximum"], min_valid["default"]) == (0, 1, 0.9)
    assert min_valid["description"] == "The fraction of the region that must have valid depth."
    assert readme_table() == {
        name: ("required" if name in node["required"] else yaml_value(field["default"]), field["description"])
        for name, field in node["properties"].items()
        if name != "name"
    }


def yaml_value(value: object) -> str:
    """A schema default as the README's table writes it."""
    if value is None:
        return "`null`"
    if value == "":
        return '`""`'
    return f"`{value:g}`" if isinstance(value, float) else f"`{value}`"


def readme_table() -> dict[str, tuple[str, str]]:
    """The parameters table of the example's README: name -> (default, meaning)."""
    text = (EXAMPLE / "README.md").read_text()
    table = text.split("| parameter | default | range | meaning |\n", 1)[1].split("\n\n", 1)[0]
    rows = [[cell.strip() for cell in line.split("|")[1:-1]] for line in table.splitlines()[1:]]
    return {name.strip("`"): (default, meaning) for name, default, _, meaning in rows}


@pytest.mark.render
def test_the_leaf_runs_against_the_fake_robot(plugin_site, tmp_path):
    result = fcbt("-m", "tests.examples.run_check_depth", str(tmp_path), site=plugin_site)
    assert result.returncode == 0, result.stderr
    runs = json.loads(result.stdout.splitlines()[-1])
    passes, fails = runs["passes"], runs["fails"]
    assert (passes["outcome"], passes["ticks"], passes["commands"]) == ("success", 1, []), passes["reason"]
    assert {"leaf": "check depth @0", "depth": {"object": "block0", "coverage": 1.0}} in passes["records"]
    assert (fails["outcome"], fails["ticks"], fails["commands"], fails["sent"]) == ("failure", 4, [], 0)
    assert [r["depth"]["coverage"] for r in fails["records"] if "depth" in r] == [0.0] * 4
    assert fails["reason"] == "check depth @0: depth valid over 0% of 'block0', under 90% (4 of 4)"
    assert fails["written_by"] == ["check depth @0"]
