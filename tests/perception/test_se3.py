import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from fcbt.perception import se3

finite = st.floats(-1.0, 1.0, allow_nan=False)
vectors = st.tuples(finite, finite, finite).map(np.array)


def test_quaternion_order_is_xyzw():
    T = se3.from_quat_xyzw([0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)])
    np.testing.assert_allclose(T[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)
    np.testing.assert_allclose(se3.to_quat_xyzw(T), [0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)], atol=1e-12)


def test_composition_maps_points_left_to_right():
    T_a_b = se3.from_rotvec([0, 0, np.pi / 2], [1.0, 0, 0])
    T_b_c = se3.from_rotvec([0, 0, 0], [0, 2.0, 0])
    point_c = np.array([[0.0, 0.0, 0.0]])
    np.testing.assert_allclose(se3.transform_points(T_a_b @ T_b_c, point_c), [[1.0 - 2.0, 0.0, 0.0]], atol=1e-12)
    np.testing.assert_allclose(
        se3.transform_points(T_a_b, se3.transform_points(T_b_c, point_c)), se3.transform_points(T_a_b @ T_b_c, point_c)
    )


@settings(max_examples=50, deadline=None)
@given(vectors, vectors)
def test_invert_is_inverse(rotvec, translation):
    T = se3.from_rotvec(rotvec * 3, translation)
    np.testing.assert_allclose(se3.invert(T) @ T, np.eye(4), atol=1e-12)
    assert se3.is_rigid(se3.invert(T))


def test_rotation_angle_and_relative_error():
    T = se3.from_rotvec([0, 0.3, 0], [0.03, 0.04, 0])
    assert np.isclose(se3.rotation_angle(T), 0.3)
    assert np.isclose(se3.translation_norm(T), 0.05)
    rot, tr = se3.relative_error(T, T)
    assert rot < 1e-7 and tr < 1e-12
    rot, tr = se3.relative_error(T @ se3.from_rotvec([0.1, 0, 0]), T)
    assert np.isclose(rot, 0.1) and tr < 1e-12


def test_is_rigid_rejects_non_rigid():
    assert not se3.is_rigid(np.diag([1.0, 1.0, -1.0, 1.0]))
    assert not se3.is_rigid(np.full((4, 4), np.nan))
    assert se3.is_rigid(np.eye(4))


@settings(max_examples=50, deadline=None)
@given(vectors, vectors, st.floats(0.0, 1.0))
def test_scale_transform_scales_angle_and_translation(rotvec, translation, gain):
    T = se3.from_rotvec(rotvec * 2, translation)
    scaled = se3.scale_transform(T, gain)
    assert np.isclose(se3.rotation_angle(scaled), se3.rotation_angle(T) * gain, atol=1e-9)
    np.testing.assert_allclose(scaled[:3, 3], translation * gain, atol=1e-12)


def test_clip_transform_limits_and_reports():
    T = se3.from_rotvec([0, 0, 0.5], [0.3, 0.4, 0.0])
    clipped, was_clipped = se3.clip_transform(T, max_translation_m=0.05, max_rotation_rad=0.1)
    assert was_clipped
    assert np.isclose(se3.translation_norm(clipped), 0.05)
    assert np.isclose(se3.rotation_angle(clipped), 0.1)
    np.testing.assert_allclose(Rotation.from_matrix(clipped[:3, :3]).as_rotvec(), [0, 0, 0.1], atol=1e-12)
    np.testing.assert_allclose(clipped[:3, 3] / 0.05, [0.6, 0.8, 0.0], atol=1e-12)
    small = se3.from_rotvec([0, 0, 0.01], [0.001, 0, 0])
    same, was_clipped = se3.clip_transform(small, 0.05, 0.1)
    assert not was_clipped
    np.testing.assert_allclose(same, small, atol=1e-12)
