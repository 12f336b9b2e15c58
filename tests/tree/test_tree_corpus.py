"""Every malformed tree in tests/tree/bad_trees gives its expected errors (file, line, node path), no traceback
and no hang (alias bombs, deep nesting and files that are not text included)."""

import pytest

from fcbt.cli import main
from tests.tree.corpus import BAD, CASES, expectations


def test_the_corpus_is_large_enough():
    assert len(CASES) >= 30


@pytest.mark.timeout(60)
@pytest.mark.parametrize("path", CASES, ids=lambda p: p.stem)
def test_malformed_tree_is_reported_with_file_line_and_path(path, capsys, monkeypatch):
    monkeypatch.chdir(BAD)
    assert main(["validate", path.name]) == 3
    err = capsys.readouterr().err
    assert "Traceback" not in err
    for expected in expectations(path):
        assert expected in err, f"expected {expected!r} in:\n{err}"
