"""The corpus of unsafe motion commands: each one, with 1 cm of translation where it has any, is something
no backend in any mode may execute, and the words the safety layer's reason must contain."""

import numpy as np

from fcbt.perception import se3


def with_translation(block: np.ndarray, translation=(0.01, 0.0, 0.0)) -> np.ndarray:
    """A 4x4 matrix with the given 3x3 block and 1 cm of translation."""
    matrix = np.eye(4)
    matrix[:3, :3] = block
    matrix[:3, 3] = translation
    return matrix


SHEAR = np.eye(3) + np.array([[0, 0.5, 0], [0, 0, 0], [0, 0, 0]])
LAST_ROW_1234 = with_translation(np.eye(3))
LAST_ROW_1234[3] = [1, 2, 3, 4]
BAD_COMMANDS = {
    "reflection": (with_translation(np.diag([1.0, 1.0, -1.0])), "reflection"),
    "reflection_det_minus_1_rotation": (with_translation(-se3.from_rotvec([0, 0, 0.3])[:3, :3]), "reflection"),
    "scale_2": (with_translation(2 * np.eye(3)), "not orthonormal"),
    "shear": (with_translation(SHEAR), "not orthonormal"),
    "last_row_1234": (LAST_ROW_1234, "last row"),
    "zero_rotation_block": (with_translation(np.zeros((3, 3))), "singular"),
    "nan_matrix": (np.full((4, 4), np.nan), "not finite"),
    "inf_in_vector": ([0.01, 0, np.inf, 0], "not finite"),
    "nan_in_6_vector": ([0.01, 0, 0, 0, np.nan, 0], "not finite"),
    "complex_4_vector": (np.array([0.01, 0, 0, 0], dtype=complex), "complex"),
    "complex_with_imaginary_part": ([0.01 + 0.02j, 0, 0, 0], "complex"),
    "complex_matrix": (np.eye(4, dtype=complex), "complex"),
    "string_vector": (["0.01", "0", "0", "0"], "not real numbers"),
    "object_vector": (np.array([0.01, 0, 0, 0], dtype=object), "not real numbers"),
    "boolean_vector": ([True, False, False, False], "not real numbers"),
    "none": (None, "not real numbers"),
    "ragged": ([[0.01, 0], [0]], "not an array of numbers"),
    "shape_3": ([0.01, 0, 0], "shape (3,)"),
    "shape_5": (np.zeros(5), "shape (5,)"),
    "shape_3x3": (np.eye(3), "shape (3, 3)"),
    "shape_4x4x1": (np.eye(4)[..., None], "shape (4, 4, 1)"),
    "scalar": (0.01, "shape ()"),
    "huge_rotation": ([0.0, 0, 0, 0, 0, 1e300], "beyond"),
}
