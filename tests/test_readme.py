"""The README and docs/ say what the code does: the first commands are CI's, examples run, commands parse."""

import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").rglob("*.md"))
CODE_BLOCK = re.compile(r"```(\w*)\n(.*?)```", re.S)


def _blocks(path: Path, language: str) -> list[str]:
    return [body for lang, body in CODE_BLOCK.findall(path.read_text()) if lang == language]


def _fcbt_commands() -> list[tuple[str, str]]:
    """Every ``.venv/bin/fcbt ...`` line of a bash block in the README and docs/, without its comment."""
    commands = []
    for path in (README, *DOCS):
        for block in _blocks(path, "bash"):
            for line in block.splitlines():
                if line.startswith(".venv/bin/fcbt "):
                    commands.append((path.name, line.split(" #")[0].strip()))
    return commands


def test_first_lines_are_the_setup_and_test_commands():
    block = re.search(r"```bash\n(.*?)```", README.read_text(), re.S).group(1).splitlines()
    setup, tests = block[0].split(" #")[0].strip(), block[1].split(" #")[0].strip()
    assert setup == "bash setup.sh --dev"  # the tests need the test tools: the first line must install them
    assert tests.startswith(".venv/bin/python -m pytest")
    ci = [line for line in (README.parent / ".ci" / "run").read_text().splitlines() if not line.startswith("#")]
    assert setup in ci and tests in ci


@pytest.mark.parametrize(("doc", "command"), _fcbt_commands())
def test_documented_commands_parse(doc, command):
    from fcbt.cli.main import build_parser

    try:
        build_parser().parse_args(shlex.split(command)[1:])
    except SystemExit as error:
        pytest.fail(f"{doc}: `{command}` does not parse (exit {error.code})")


@pytest.mark.parametrize("path", [README, *DOCS], ids=lambda path: str(path.relative_to(ROOT)))
def test_relative_links_exist(path):
    for target in re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", path.read_text()):
        assert (path.parent / target).exists(), f"{path.name} links to {target}, which does not exist"


def test_readme_example_tree_validates(tmp_path):
    from fcbt.tree.loader import load_tree

    (example,) = [block for block in _blocks(README, "yaml") if block.startswith("fcbt_tree:")]
    tree_file = tmp_path / "my_grasp.yaml"
    tree_file.write_text(example.replace("../datasets/grasp", str(ROOT / "datasets" / "grasp")))
    tree = load_tree(tree_file)
    assert tree.world == "grasp"


@pytest.mark.render
def test_frame_align_example_runs(capsys):
    example = re.search(r"## API\n+```python\n(.*?)```", (ROOT / "docs" / "frame_align.md").read_text(), re.S)
    assert len(example.group(1).splitlines()) <= 14
    exec(compile(example.group(1), "docs/frame_align.md", "exec"), {})
    printed = capsys.readouterr().out.split()
    assert int(printed[0]) > 100
