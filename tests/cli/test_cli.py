import json
import subprocess
import sys
from pathlib import Path

import cv2
import pytest

from fcbt import __version__
from fcbt.cli import main

FCBT = str(Path(sys.executable).parent / "fcbt")  # the console script installed beside this interpreter


def test_version_and_help_from_the_console_command():
    version = subprocess.run([FCBT, "--version"], capture_output=True, text=True, check=True)
    assert version.stdout.strip() == f"fcbt {__version__}"
    usage = subprocess.run([FCBT, "--help"], capture_output=True, text=True, check=True)
    assert "align-demo" in usage.stdout


def test_no_command_prints_help_and_exits_with_usage_code(capsys):
    assert main([]) == 2
    assert "usage: fcbt" in capsys.readouterr().out


def test_unknown_option_is_a_usage_error():
    result = subprocess.run([sys.executable, "-m", "fcbt.cli", "align-demo", "--bogus"], capture_output=True, text=True)
    assert result.returncode == 2 and "--bogus" in result.stderr


@pytest.mark.render
@pytest.mark.parametrize("seed", [0, 3])
def test_align_demo_servo_converges_and_leaves_video_and_report(tmp_path, seed):
    out = tmp_path / "demo"
    assert main(["align-demo", "--out", str(out), "--seed", str(seed)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["converged"]
    assert report["final_true_rotation_deg"] < 1.0 and report["final_true_translation_mm"] < 2.0
    assert report["history"][0]["true_rotation_deg"] > 25
    video = cv2.VideoCapture(str(out / "video.mp4"))
    frames = 0
    while video.read()[0]:
        frames += 1
    assert frames == report["steps"]
    assert (out / "contact_sheet.png").stat().st_size > 10_000
