"""No backend, in any mode, moves the TCP by more than one clipped step per command, nor at all for a bad
command: the simulator's motion pipeline (with the simulator faked), the playback robot and the Sunrise
driver in dry-run mode, each from inside and from far outside the workspace box."""

import numpy as np
import pytest

from fcbt.hw.playback import PlaybackRobot
from fcbt.hw.real.kuka_sunrise import KukaSunriseIIWA, SunriseConfig
from fcbt.hw.robot import Observation
from fcbt.hw.safety import SafetyLayer, SafetyLimits
from fcbt.hw.sim.robosuite_iiwa import RobosuiteConfig, RobosuiteIIWA
from fcbt.perception import se3
from tests.hw.real.fake_sunrise import FakeFrameSource
from tests.hw.unsafe_commands import BAD_COMMANDS

LIMITS = SafetyLimits(
    max_step_translation_m=0.02,
    max_step_rotation_rad=float(np.deg2rad(5.0)),
    workspace_min_base_m=(0.2, -0.5, 0.0),
    workspace_max_base_m=(1.0, 0.5, 0.8),
)
FACING_DOWN = np.diag([1.0, -1.0, -1.0])
STARTS = {"inside": (0.5, 0.0, 0.3), "below_the_box": (0.5, 0.0, -0.5), "far_off": (3.0, -2.0, 2.0)}


class FakeSimIIWA(RobosuiteIIWA):
    """The simulator's ``move_tcp`` with the simulator faked: the TCP jumps to every goal it is tracked to."""

    def __init__(self, mode: str, T_base_tcp: np.ndarray) -> None:
        self.config = RobosuiteConfig(mode=mode, limits=LIMITS)
        self.safety = SafetyLayer(LIMITS)
        self.pose = T_base_tcp

    def T_base_tcp(self) -> np.ndarray:
        return self.pose

    def _track(self, T_base_goal: np.ndarray) -> None:
        self.pose = T_base_goal


class FakePlayback(PlaybackRobot):
    """A playback robot whose next frame is where the accepted command took the TCP."""

    def __init__(self, T_base_tcp: np.ndarray) -> None:
        camera = FakeFrameSource().camera
        frame = Observation(np.zeros((24, 32, 3), np.uint8), np.ones((24, 32), np.float32), camera, T_base_tcp, 0.08, 0)
        super().__init__([frame], LIMITS)

    @property
    def pose(self) -> np.ndarray:
        return self._observations[0].T_base_tcp

    def move_tcp(self, motion):
        report = super().move_tcp(motion)
        frame = self._observations[0]
        self._observations[0] = Observation(
            frame.rgb, frame.depth, frame.camera, frame.T_base_tcp @ report.T_tcp_sent, 0.08, 0
        )
        return report


class FakeDryRunSunrise(KukaSunriseIIWA):
    """The Sunrise driver in dry-run mode, starting at a chosen pose."""

    def __init__(self, T_base_tcp: np.ndarray) -> None:
        super().__init__(SunriseConfig(dry_run=True, limits=LIMITS), FakeFrameSource())
        self._state.T_base_tcp = T_base_tcp

    @property
    def pose(self) -> np.ndarray:
        return self.T_base_tcp()


BACKENDS = {
    "fake_sim_4dof": lambda T: FakeSimIIWA("4dof", T),
    "fake_sim_6dof": lambda T: FakeSimIIWA("6dof", T),
    "fake_playback": FakePlayback,
    "fake_dry_run_sunrise": FakeDryRunSunrise,
}


def random_commands(seed: int, count: int) -> list:
    rng = np.random.default_rng(seed)
    commands = [[0.0, 0.0, 0.0, 0.0], [0.01, 0.0, 0.0, 0.0]]
    for _ in range(count):
        translation = rng.normal(scale=0.1, size=3)
        kind = rng.integers(3)
        if kind == 0:
            commands.append([*translation, rng.normal(scale=1.0)])
        elif kind == 1:
            commands.append([*translation, *rng.normal(scale=1.0, size=3)])
        else:
            commands.append(se3.from_rotvec(rng.normal(scale=1.0, size=3), translation))
    return commands


def assert_one_step_at_most(before: np.ndarray, after: np.ndarray) -> None:
    rotation, translation = se3.relative_error(after, before)
    assert translation <= LIMITS.max_step_translation_m + 1e-9, f"moved {translation * 1e3:.1f} mm in one command"
    assert rotation <= LIMITS.max_step_rotation_rad + 1e-9, f"turned {np.rad2deg(rotation):.2f} deg in one command"


@pytest.mark.parametrize("start", STARTS)
@pytest.mark.parametrize("backend", BACKENDS)
def test_no_backend_moves_more_than_one_step_per_command(backend, start):
    robot = BACKENDS[backend](se3.make_transform(FACING_DOWN, STARTS[start]))
    for command in random_commands(seed=len(backend) + len(start), count=60):
        before = robot.pose.copy()
        report = robot.move_tcp(command)
        assert not report.rejected, report.reasons
        assert_one_step_at_most(before, robot.pose)


@pytest.mark.parametrize("name", BAD_COMMANDS)
@pytest.mark.parametrize("backend", BACKENDS)
def test_no_backend_moves_for_a_bad_command(backend, name):
    robot = BACKENDS[backend](se3.make_transform(FACING_DOWN, STARTS["inside"]))
    before = robot.pose.copy()
    report = robot.move_tcp(BAD_COMMANDS[name][0])
    assert report.rejected and BAD_COMMANDS[name][1] in report.reasons[0]
    np.testing.assert_array_equal(robot.pose, before)


def test_the_sims_top_down_mode_levels_a_tilted_tcp_within_the_step_limit():
    """The controller leaves the TCP a few degrees off facing down; turning it back shares the step's limit."""
    tilted = se3.from_rotvec([np.deg2rad(3.5), 0.0, 0.0]) @ se3.make_transform(FACING_DOWN, STARTS["inside"])
    robot = FakeSimIIWA("4dof", se3.make_transform(tilted[:3, :3], STARTS["inside"]))
    for command in ([0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0], [0.01, 0.0, 0.0, 0.0]):
        before = robot.pose.copy()
        robot.move_tcp(command)
        assert_one_step_at_most(before, robot.pose)
    np.testing.assert_allclose(robot.pose[:3, 2], [0.0, 0.0, -1.0], atol=1e-9)  # levelled in the end
