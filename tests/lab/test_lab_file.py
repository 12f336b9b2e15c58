"""Lab files: the shipped ones validate into the drivers' configurations; a broken one is refused with every
problem located by file, line and key, before anything connects; ``fcbt run --robot --dry-run`` connects
nothing."""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fcbt.hw.real.cartesian_impedance import CartesianImpedance
from fcbt.lab.lab_file import LabFileError, load_lab

ROOT = Path(__file__).resolve().parents[2]


def test_the_shipped_lab_files_validate_into_driver_configurations():
    cell = load_lab(ROOT / "labs" / "iiwa_cell.yaml")
    assert cell.arm.port == 30001 and cell.arm.motion == "blocking" and cell.emulate is None
    assert cell.gripper.host == "192.168.1.20" and cell.camera.serial_number == "123456789012"
    assert cell.limits.max_step_translation_m == 0.01 and cell.limits.workspace_max_base_m == (0.8, 0.35, 0.6)
    # the calibration is the 180-degree turn about z and the offset the file gives
    np.testing.assert_allclose(cell.T_tcp_cam[:3, :3], np.diag([-1.0, -1.0, 1.0]), atol=1e-12)
    np.testing.assert_allclose(cell.T_tcp_cam[:3, 3], [0.0, 0.05, -0.097])
    assert cell.arm.impedance() == CartesianImpedance((1500.0, 1500.0, 4000.0), (200.0, 200.0, 200.0), 0.7)
    emulated = load_lab(ROOT / "labs" / "emulated.yaml")
    assert emulated.emulate.world == "grasp" and emulated.emulate.sensor == "sr300"
    assert emulated.arm.impedance() == cell.arm.impedance()
    assert emulated.emulate.faults.active == []


BROKEN = """\
fcbt_lab: 1
arm:
  driver: sunrise
  port: many
  motion: sometimes
  speed: 3
gripper: {host: 10.0.0.2, port: 0}
camera: {width: 320}
T_tcp_cam: {translation_m: [0, 0], rotation_xyzw: [0, 0, 0, 2]}
limits: {workspace_min_base_m: [0, 0, 0], workspace_max_base_m: [1, -1, 1]}
emulate: {world: nowhere, sensor: sr300, faults: {drop_records: 1.5, teleport: true}}
"""


def test_a_broken_lab_file_names_every_problem_with_its_line(tmp_path):
    path = tmp_path / "lab.yaml"
    path.write_text(BROKEN)
    with pytest.raises(LabFileError) as raised:
        load_lab(path)
    found = {(error.line, error.path) for error in raised.value.errors}
    text = str(raised.value)
    assert (4, "arm.port") in found and "port must be an integer, got 'many'" in text
    assert (5, "arm.motion") in found and (6, "arm.speed") in found and "unknown key" in text
    assert (8, "camera") in found and "serial_number is required" in text
    assert (9, "T_tcp_cam.translation_m") in found and (9, "T_tcp_cam.rotation_xyzw") in found
    assert "not a unit quaternion (norm 2)" in text
    assert (10, "limits") in found and "workspace box is empty" in text
    assert (11, "emulate.world") in found and "unknown world 'nowhere'" in text
    assert (11, "emulate.faults.teleport") in found
    assert all(str(error).startswith(f"{path}:{error.line}:") for error in raised.value.errors)  # FILE:LINE:COL


def test_an_impedance_outside_kukas_ranges_is_located_at_the_arm(tmp_path):
    path = tmp_path / "lab.yaml"
    text = (ROOT / "labs" / "iiwa_cell.yaml").read_text()
    path.write_text(text.replace("impedance_n_m: [1500, 1500, 4000]", "impedance_n_m: [1500, 1500, 9000]"))
    with pytest.raises(LabFileError) as raised:
        load_lab(path)
    arm_line = text.splitlines().index("arm:") + 1
    assert [(error.line, error.path) for error in raised.value.errors] == [(arm_line, "arm")]
    assert "translational stiffness must be 3 numbers from 0 to 5000, got (1500.0, 1500.0, 9000.0)" in str(raised.value)


def test_port_zero_is_for_emulated_cells_only(tmp_path):
    path = tmp_path / "lab.yaml"
    text = (ROOT / "labs" / "iiwa_cell.yaml").read_text().replace("port: 30001", "port: 0")
    path.write_text(text)
    with pytest.raises(LabFileError, match=r"arm.port: 0 \(a free port\) is for emulated cells only"):
        load_lab(path)


def fcbt(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "fcbt.cli", *args], cwd=cwd, capture_output=True, text=True, timeout=300
    )


def test_a_dry_run_checks_both_files_says_what_it_would_connect_and_connects_nothing():
    done = fcbt("run", "tasks/grasp.yaml", "--robot", "labs/iiwa_cell.yaml", "--dry-run")
    assert done.returncode == 0, done.stderr
    assert "listening on 0.0.0.0:30001" in done.stdout and "WSG-50 at 192.168.1.20:1000" in done.stdout
    assert "nothing was connected" in done.stdout


def test_a_broken_lab_file_stops_the_run_before_anything_connects(tmp_path):
    path = tmp_path / "lab.yaml"
    path.write_text(BROKEN)
    done = fcbt("run", "tasks/grasp.yaml", "--robot", str(path))
    assert done.returncode == 3
    assert re.search(rf"{re.escape(str(path))}:4:\d+: arm.port: port must be an integer", done.stderr)
    assert "listening" not in done.stdout


def test_run_takes_one_place_to_run_in():
    both = fcbt("run", "tasks/grasp.yaml", "--sim", "--robot", "labs/emulated.yaml")
    neither = fcbt("run", "tasks/grasp.yaml")
    assert both.returncode == neither.returncode == 2 and "--sim" in both.stderr and "--robot" in neither.stderr


def test_the_world_options_set_an_emulated_labs_world_and_a_real_cell_refuses_them():
    emulated = fcbt("run", "tasks/wheel_insertion.yaml", "--robot", "labs/emulated.yaml", "--seed", "7", "--dry-run")
    assert emulated.returncode == 0, emulated.stderr
    assert "'wheel_insertion' (seed 7, variation default, sensor sr300)" in emulated.stdout  # the tree's world
    ideal = fcbt("run", "tasks/grasp.yaml", "--robot", "labs/emulated.yaml", "--sensor", "ideal", "--dry-run")
    assert "'grasp' (seed 0, variation default, sensor ideal)" in ideal.stdout
    real = fcbt("run", "tasks/grasp.yaml", "--robot", "labs/iiwa_cell.yaml", "--seed", "7", "--sensor", "ideal")
    assert real.returncode == 2 and "--seed, --sensor set an emulated world" in real.stderr
    perturbed = fcbt("run", "tasks/grasp.yaml", "--robot", "labs/emulated.yaml", "--perturb", "moved", "--dry-run")
    assert perturbed.returncode == 2 and "--perturb is for --sim" in perturbed.stderr
    recorded = fcbt("record", "--robot", "labs/iiwa_cell.yaml", "--task", "t", "--out", "unused", "--sensor", "d435")
    assert recorded.returncode == 2 and "--sensor set an emulated world" in recorded.stderr
