"""One ``np.take`` that reads several :class:`mujoco.MjData` arrays at once.

MuJoCo allocates every array of ``mjData``'s main buffer (``qpos``, ``qvel``, ``qfrc_bias``,
``site_xmat``, ``sensordata``, ...) in one block of ``data.nbuffer`` bytes, at addresses that stay
fixed for the lifetime of the MjData. So the float64 elements of several such arrays are entries
of one flat view that spans them, and one ``np.take(span, index, out=row)`` copies them all into
a caller's buffer: one NumPy call instead of one per array, which is what the per-physics-step
code (:meth:`~wiping.control.impedance.CartesianImpedance.compute_linearized`,
:meth:`~wiping.control.sensor.FTSensor.record`) needs.

:func:`gather_index` builds the span and the index from the arrays' own addresses and checks
them: every array float64 and within one block no larger than ``nbuffer``, and the gathered
values equal to the arrays. When a check fails it returns ``None`` and the callers copy array by
array instead (same values, more calls).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

_F8 = np.dtype(np.float64)


def _address(a: np.ndarray) -> int:
    return int(a.__array_interface__["data"][0])


def gather_index(
    data: mujoco.MjData, arrays: Sequence[np.ndarray]
) -> tuple[np.ndarray, np.ndarray] | None:
    """``(span, index)`` with ``span[index]`` = the concatenated elements of ``arrays`` (row-major),
    read live from ``data``; ``None`` if the arrays do not pass the checks of the module
    docstring.

    Args:
        data: the MjData that owns the arrays.
        arrays: views of ``data``'s arrays (any shape; strided views allowed).
    """
    if not arrays or any(a.dtype != _F8 or min(a.strides, default=8) <= 0 for a in arrays):
        return None
    addresses = []
    for a in arrays:
        idx = np.indices(a.shape).reshape(a.ndim, -1)
        strides = np.asarray(a.strides, dtype=np.int64)[:, None]
        addresses.append(_address(a) + (strides * idx).sum(axis=0))
    byte = np.concatenate(addresses)
    lo, hi = int(byte.min()), int(byte.max()) + _F8.itemsize
    if hi - lo > int(data.nbuffer) or np.any((byte - lo) % _F8.itemsize):
        return None
    first = next(a for a in arrays if _address(a) == lo)  # positive strides: its first element
    span = np.lib.stride_tricks.as_strided(
        first, shape=((hi - lo) // _F8.itemsize,), strides=(_F8.itemsize,), writeable=False
    )
    index = ((byte - lo) // _F8.itemsize).astype(np.intp)
    if not np.array_equal(span[index], np.concatenate([np.ravel(a) for a in arrays])):
        return None
    return span, index


__all__ = ["gather_index"]
