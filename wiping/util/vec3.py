"""Products of 3-vectors for the per-tick code, without NumPy's per-call overhead.

``numpy.cross`` handles any broadcast shape and so spends about 10 µs a call on moving axes; a
tick of a run that follows the table's normal took two of them (about an eighth of its wall
time on ``steep_tilt``). :func:`cross` is the same product on two 3-vectors in Python floats, each
component ``a_i b_j − a_j b_i`` with the two products rounded, then their difference: the
operations ``numpy.cross`` performs, in its order, so the result is identical to the bit
(``tests/test_vec3.py``).
"""

from __future__ import annotations

import numpy as np


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a × b`` of two 3-vectors (float arrays of shape (3,)), a new array, equal to the bit to
    ``numpy.cross(a, b)``."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0))


__all__ = ["cross"]
