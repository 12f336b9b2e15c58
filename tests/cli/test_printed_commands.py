"""What fcbt prints for a shell is quoted: pasted into one, it runs the command it says (its words are the
paths as they are) and nothing a path holds (a ``;``, a ``$(...)``)."""

import json
import shlex
import subprocess
from pathlib import Path

from fcbt.cli import main
from fcbt.demos.schema import DEPTH
from fcbt.run import viewer

HOSTILE = "run; touch pasted $(touch pasted) `touch pasted` 'q"  # run where the marker "pasted" would be made


def pasted_words(line: str, cwd: Path) -> list[str]:
    """The words a POSIX shell makes of ``line`` (the command itself is not run: printf shows its words)."""
    result = subprocess.run(["sh", "-c", f"printf '%s\\n' {line}"], cwd=cwd, capture_output=True, text=True, check=True)
    return result.stdout.splitlines()


def test_the_viewer_command_of_a_hostile_path_pastes_as_that_path(tmp_path, capsys):
    marker = tmp_path / "pasted"
    run = tmp_path / HOSTILE
    run.mkdir()
    (run / "run.rrd").write_bytes(b"")
    assert main(["view", str(run), "--dry-run"]) == 0
    line = capsys.readouterr().out.strip()
    assert shlex.split(line) == [str(viewer.viewer_binary()), str(run / "run.rrd")]
    assert pasted_words(line, tmp_path) == [str(viewer.viewer_binary()), str(run / "run.rrd")]
    assert not marker.exists()


def test_the_upgrade_command_an_old_layout_is_told_pastes_as_its_path(tmp_path, capsys):
    marker = tmp_path / "pasted"
    dataset = tmp_path / HOSTILE
    (dataset / "meta").mkdir(parents=True)
    features = {DEPTH: {"dtype": "float32", "info": {"fcbt_schema_version": 1}}}
    (dataset / "meta" / "info.json").write_text(json.dumps({"codebase_version": "v3.0", "features": features}))
    assert main(["demo", "info", str(dataset)]) == 2
    command = capsys.readouterr().err.partition("in place with `")[2].rstrip().removesuffix("`")
    assert pasted_words(command, tmp_path) == ["fcbt", "demo", "upgrade", str(dataset)]
    assert not marker.exists()


def test_no_fcbt_module_runs_a_command_through_a_shell():
    root = Path(__file__).resolve().parents[2] / "fcbt"
    sources = {path: path.read_text() for path in root.rglob("*.py")}
    assert not [path for path, text in sources.items() if "shell=True" in text or "os.system(" in text]
    assert not [path for path, text in sources.items() if "os.popen(" in text]
