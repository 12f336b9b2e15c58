"""Every malformed tree in tests/tree/bad_trees gives its expected errors (file, line, node path), no traceback."""

from pathlib import Path

import pytest

from fcbt.cli import main

BAD = Path(__file__).parent / "bad_trees"
CASES = sorted(p for p in BAD.glob("*.yaml") if "# expect:" in p.read_text())


def expectations(path: Path) -> list[str]:
    return [line.split("# expect:", 1)[1].strip() for line in path.read_text().splitlines() if "# expect:" in line]


def test_the_corpus_is_large_enough():
    assert len(CASES) >= 30


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.stem)
def test_malformed_tree_is_reported_with_file_line_and_path(path, capsys, monkeypatch):
    monkeypatch.chdir(BAD)
    assert main(["validate", path.name]) == 3
    err = capsys.readouterr().err
    assert "Traceback" not in err
    for expected in expectations(path):
        assert expected in err, f"expected {expected!r} in:\n{err}"
