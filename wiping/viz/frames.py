"""The display frames of a recording: what it logs per task tick (the cost model of
:mod:`wiping.viz.recorder`, points 1 and 2).

:class:`DisplayFrames` is the display-rate throttle (:meth:`DisplayFrames.due`: at most
``rate_hz`` frames a second; between frames the caller pays one comparison) and the buffer of the
frames' data, the moving bodies' world poses and the force arrow, in preallocated NumPy arrays;
a full buffer goes out as columns with ``send_columns``, one call per entity, not per frame.
:func:`frame_indices` picks the same frames from a finished run's times.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
import rerun as rr

from wiping.viz.layout import CONTACT_FORCE, TIMELINE


def frame_indices(t: np.ndarray, rate_hz: float) -> np.ndarray:
    """The indices of the samples at times ``t`` that :meth:`DisplayFrames.due` would take as
    display frames (the first, then the first at least ``1/rate_hz`` after the previous).

    Args:
        t: Non-decreasing times [s].
        rate_hz: The display rate [Hz].

    Returns:
        The indices, in order.
    """
    out, next_t, period = [], -np.inf, 1.0 / rate_hz
    for i, ti in enumerate(np.asarray(t, dtype=float)):
        if ti >= next_t:
            out.append(i)
            next_t = ti + period - 1e-9
    return np.array(out, dtype=np.intp)


class DisplayFrames:
    """The display frames of one recording (module docstring).

    Args:
        rec: The recording the frames go to.
        bodies: The moving bodies whose poses each frame holds (ids of the model).
        body_paths: Their entity paths.
        rate_hz: The display rate [Hz] (an upper bound).
        buffer_frames: Frames buffered before they are sent.
        force_scale: Length of the force arrow per newton [m/N].
    """

    def __init__(
        self,
        rec: rr.RecordingStream,
        bodies: np.ndarray,
        body_paths: list[str],
        rate_hz: float,
        buffer_frames: int,
        force_scale: float,
    ) -> None:
        self.rec = rec
        self._bodies = bodies
        self._body_paths = body_paths
        self._force_scale = force_scale
        self._buffer_frames = nf = buffer_frames
        nb = len(bodies)
        self._period = 1.0 / rate_hz
        self.next_t = -np.inf
        """Earliest time of the next display frame (read by :meth:`due`)."""
        self._t = np.zeros(nf)
        self._pos = np.zeros((nf, nb, 3))
        self._quat = np.zeros((nf, nb, 4))
        self._arrow_o = np.zeros((nf, 3))
        self._arrow_v = np.zeros((nf, 3))
        self._n = 0

    def due(self, t: float) -> bool:
        """Whether time ``t`` starts a new display frame; if so, the next one is due ``1/rate_hz``
        later.

        Args:
            t: Simulated time [s], non-decreasing from call to call.

        Returns:
            True for the first call and then for the first call at least ``1/rate_hz`` after the
            previous frame (minus 1 ns, against rounding).
        """
        if t < self.next_t:
            return False
        self.next_t = t + self._period - 1e-9
        return True

    def add(
        self,
        t: float,
        data: mujoco.MjData,
        force_origin: Sequence[float] | np.ndarray,
        force: Sequence[float] | np.ndarray,
    ) -> None:
        """Buffer one display frame (the poses read from ``data``, the force arrow from
        ``force_origin`` along ``force``, scaled), and send the buffer when it is full."""
        i = self._n
        self._t[i] = t
        np.take(data.xpos, self._bodies, axis=0, out=self._pos[i])
        np.take(data.xquat, self._bodies, axis=0, out=self._quat[i])
        self._arrow_o[i] = force_origin
        np.multiply(force, self._force_scale, out=self._arrow_v[i])
        self._n = i + 1
        if self._n == self._buffer_frames:
            self.send()

    def send(self) -> None:
        """Send the buffered frames (if any) as columns, one ``send_columns`` per entity."""
        n = self._n
        if n == 0:
            return
        times = [rr.TimeColumn(TIMELINE, duration=self._t[:n].copy())]
        quat = self._quat[:n][..., [1, 2, 3, 0]]
        for j, path in enumerate(self._body_paths):
            self.rec.send_columns(
                path,
                indexes=times,
                columns=rr.Transform3D.columns(
                    translation=self._pos[:n, j].copy(), quaternion=quat[:, j].copy()
                ),
            )
        self.rec.send_columns(
            CONTACT_FORCE,
            indexes=[rr.TimeColumn(TIMELINE, duration=self._t[:n].copy())],
            columns=rr.Arrows3D.columns(
                origins=self._arrow_o[:n].copy(), vectors=self._arrow_v[:n].copy()
            ),
        )
        self._n = 0


__all__ = ["DisplayFrames", "frame_indices"]
