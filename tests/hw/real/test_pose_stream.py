"""The stamped pose stream: a pose between two records is interpolated at its timestamp (translation
linearly, rotation along the shortest arc); beyond the records, the nearest one; old records are let go."""

import numpy as np
import pytest

from fcbt.hw.real.pose_stream import PoseStream
from fcbt.perception import se3


def test_a_pose_between_records_is_interpolated_at_its_timestamp():
    stream = PoseStream()
    stream.add(10.0, se3.from_rotvec([0, 0, 0.0], [0.0, 0.0, 0.3]))
    stream.add(10.1, se3.from_rotvec([0, 0, 0.2], [0.01, 0.0, 0.3]))
    quarter = stream.at(10.025)
    np.testing.assert_allclose(quarter[:3, 3], [0.0025, 0.0, 0.3], atol=1e-12)
    np.testing.assert_allclose(se3.rotation_angle(quarter), 0.05, atol=1e-9)
    np.testing.assert_allclose(stream.at(9.0), stream.at(10.0))  # before the first: the first
    np.testing.assert_allclose(stream.at(11.0)[:3, 3], [0.01, 0.0, 0.3])  # after the last: the last
    assert not stream.resting()
    stream.add(10.2, se3.from_rotvec([0, 0, 0.2], [0.01, 0.0, 0.3]))
    assert stream.resting()


def test_old_records_are_let_go_and_late_ones_ignored():
    stream = PoseStream(kept_s=1.0)
    for step in range(30):
        stream.add(step * 0.125, se3.from_rotvec([0, 0, 0], [step * 0.001, 0, 0]))
    assert stream.oldest_s == 2.625 and stream.newest_s == 3.625
    stream.add(0.5, np.eye(4))
    assert stream.newest_s == 3.625 and len(stream) == 9


def test_an_empty_stream_has_no_pose():
    with pytest.raises(ValueError, match="no pose"):
        PoseStream().at(0.0)
