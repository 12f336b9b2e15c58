import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def test_first_lines_are_the_setup_and_test_commands():
    block = re.search(r"```bash\n(.*?)```", README.read_text(), re.S).group(1).splitlines()
    assert block[0].startswith("bash setup.sh")
    assert block[1].startswith(".venv/bin/python -m pytest")
    ci = (README.parent / ".ci" / "run").read_text()
    assert "bash setup.sh" in ci and ".venv/bin/python -m pytest" in ci


@pytest.mark.render
def test_frame_align_example_runs(capsys):
    example = re.search(r"## FrameAlign\n+```python\n(.*?)```", README.read_text(), re.S).group(1)
    assert len(example.splitlines()) <= 14
    exec(compile(example, "README.md", "exec"), {})
    printed = capsys.readouterr().out.split()
    assert int(printed[0]) > 100
