"""Recording on the cell: the emulated cell's scripted hand drives the arm through the real drivers (open,
hover, descend, close, lift) and the demonstration is written as an fcbt demo dataset that fcbt reads
back: the poses the driver paired with each frame, metric depth, the motions between them and the gripper
commands as the hand gave them; and the keyboard's keys stand for the steps they name."""

import numpy as np
import pytest

from fcbt.demos.dataset import load_demo
from fcbt.hw.emulated.hand import HandConfig, ScriptedHand
from fcbt.hw.teleop import CLOSE, OPEN, key_command
from fcbt.lab.lab_file import load_lab
from fcbt.lab.lab_record import record_on_lab
from fcbt.perception import se3
from tests.lab.emulated_lab import EMULATED_LAB, ROOT


@pytest.mark.render
def test_the_scripted_hand_records_a_grasp_through_the_real_drivers(tmp_path):
    lab = load_lab(EMULATED_LAB)
    worlds = []

    def hand(emulators):
        worlds.append(emulators.world)
        return ScriptedHand(emulators.world, HandConfig(step_m=0.03, step_rad=0.15, close_frames=6))

    info = record_on_lab(lab, tmp_path / "demo", hand, task="lift the block", progress=lambda _: None)
    assert info.n_episodes == 1 and info.n_frames > 10
    assert worlds[0].task_success()  # the hand lifted the block in the emulated world
    _, frames = load_demo(tmp_path / "demo")
    commands = [frame.gripper_command for frame in frames]
    assert commands[0] == OPEN and commands.count(CLOSE) == 1 and commands[-1] == 0
    closed_at = commands.index(CLOSE)
    assert frames[-1].T_base_tcp[2, 3] - frames[closed_at].T_base_tcp[2, 3] > 0.09  # lifted by 10 cm
    assert frames[closed_at].gripper_width_m > frames[-1].gripper_width_m  # the fingers closed on it
    for before, after in zip(frames, frames[1:], strict=False):
        motion = se3.invert(before.T_base_tcp) @ after.T_base_tcp
        np.testing.assert_allclose(before.action[:3], motion[:3, 3], atol=1e-6)
    assert all(np.all(frame.depth >= 0) for frame in frames) and frames[0].depth.max() > 0.2  # metres
    np.testing.assert_allclose(info.camera.T_tcp_cam, lab.T_tcp_cam)


def test_keys_stand_for_the_steps_they_name():
    command = key_command("wwdq", 0.005, 0.1, moves=True)
    np.testing.assert_allclose(command.T_tcp_motion[:3, 3], [0.01, -0.005, 0.0])
    assert se3.rotation_angle(command.T_tcp_motion) == pytest.approx(0.1)
    assert key_command("c", 0.005, 0.1, moves=True).gripper == CLOSE
    guided = key_command("wwo\n", 0.005, 0.1, moves=False)  # hand-guided: the keys move nothing
    assert guided.T_tcp_motion is None and guided.gripper == OPEN and guided.done


def test_record_on_the_robot_says_what_it_needs(tmp_path, capsys):
    from fcbt.cli import main

    out = str(tmp_path / "demo")
    assert (
        main(
            [
                "record",
                "--robot",
                str(ROOT / "labs" / "iiwa_cell.yaml"),
                "--teleop",
                "scripted-hand",
                "--out",
                out,
                "--task",
                "t",
            ]
        )
        == 2
    )
    assert "needs an emulated cell" in capsys.readouterr().err
    assert main(["record", "--robot", str(ROOT / "labs" / "iiwa_cell.yaml"), "--out", out]) == 2
    assert "give --task" in capsys.readouterr().err
    assert main(["record", "--out", out]) == 2
    assert "name the world" in capsys.readouterr().err
