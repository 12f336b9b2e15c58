"""The iiwa's Cartesian impedance: the bridge's command line (rotations in KUKA's A, B, C order), KUKA's
ranges, and the stiffness turned from the tool frame into the base frame."""

import numpy as np
import pytest

from fcbt.hw.real.cartesian_impedance import CartesianImpedance

FACING_DOWN = np.diag([1.0, -1.0, -1.0])


def test_the_command_gives_the_rotational_stiffness_about_z_y_x_and_reads_back():
    impedance = CartesianImpedance((1500.0, 1200.0, 4000.0), (10.0, 20.0, 30.0), 0.7)
    assert impedance.command() == "setCartImpCtrl 1500 1200 4000 30 20 10 0.7"
    values = [float(word) for word in impedance.command().split()[1:]]
    assert CartesianImpedance.from_command_values(values) == impedance


def test_a_damping_outside_the_bridges_range_reads_as_one_as_the_bridge_sets_it():
    read = CartesianImpedance.from_command_values([100, 100, 100, 10, 10, 10, 0.0])
    assert read.damping == 1.0


@pytest.mark.parametrize(
    "translational, rotational, damping, wrong",
    [
        ((6000.0, 100.0, 100.0), (10.0, 10.0, 10.0), 0.7, "translational stiffness"),
        ((-1.0, 100.0, 100.0), (10.0, 10.0, 10.0), 0.7, "translational stiffness"),
        ((100.0, 100.0), (10.0, 10.0, 10.0), 0.7, "translational stiffness"),
        ((100.0, 100.0, 100.0), (10.0, 400.0, 10.0), 0.7, "rotational stiffness"),
        ((100.0, 100.0, 100.0), (10.0, float("nan"), 10.0), 0.7, "rotational stiffness"),
        ((100.0, 100.0, 100.0), (10.0, 10.0, 10.0), 0.05, "damping"),
    ],
)
def test_stiffness_and_damping_outside_kukas_ranges_are_refused(translational, rotational, damping, wrong):
    with pytest.raises(ValueError, match=wrong):
        CartesianImpedance(translational, rotational, damping)


def test_the_stiffness_follows_the_tool_into_the_base_frame():
    impedance = CartesianImpedance((500.0, 2000.0, 4000.0), (50.0, 100.0, 150.0))
    translational, rotational = impedance.stiffness_in_base(FACING_DOWN)
    np.testing.assert_allclose(translational, np.diag([500.0, 2000.0, 4000.0]))  # the axes flip, the springs stay
    quarter_turn = FACING_DOWN @ np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    translational, rotational = impedance.stiffness_in_base(quarter_turn)
    np.testing.assert_allclose(translational, np.diag([2000.0, 500.0, 4000.0]), atol=1e-9)  # yawed 90 degrees
    np.testing.assert_allclose(rotational, np.diag([100.0, 50.0, 150.0]), atol=1e-9)
