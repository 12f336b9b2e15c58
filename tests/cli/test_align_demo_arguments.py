"""align-demo's image size and step count are whole numbers of at least 1: anything else is a usage error
naming the option, before a scene is built."""

import pytest

from fcbt.cli import main
from fcbt.cli.conventions import EXIT_USAGE


@pytest.mark.parametrize("option", ["--width", "--height", "--max-steps"])
@pytest.mark.parametrize("value", ["0", "-1"])
def test_a_size_or_step_count_below_1_is_a_usage_error(option, value, tmp_path, capsys):
    assert main(["align-demo", option, value, "--out", str(tmp_path / "out")]) == EXIT_USAGE
    assert f"argument {option}: must be at least 1, got {value}" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
