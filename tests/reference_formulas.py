"""Textbook formulas the tests compare dqlib with, written independently of dqlib."""

import numpy as np


def rotation_matrix(r):
    """Rotation matrix of a unit quaternion ``r = [w, x, y, z]``."""
    w, x, y, z = r
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])
