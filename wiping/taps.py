"""Observers of a run, hooked into :func:`wiping.runner.run_method`'s ``on_tick``.

A tap sees the cell after every task tick and must not change it. Three exist:
:class:`RerunTap` (a Rerun recording: geometry and body poses at a display rate, the
contact-force arrow, then the time series and the DMP path per period in batches at the
end), :class:`VideoTap` (offscreen MP4), and :class:`ViewerTap` (MuJoCo's passive viewer,
paced to real time; the mouse pushes on the tool are the coaching input).
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from wiping.errors import WipingError

if TYPE_CHECKING:
    from wiping.cell import WipingCell
    from wiping.runner import RunResult


class Tap:
    """Base class: ``tick`` after every task tick, ``finish`` once with the result."""

    def tick(self, cell: WipingCell, t: float) -> None:  # pragma: no cover - interface
        pass

    def finish(self, result: RunResult) -> None:  # pragma: no cover - interface
        pass


class RerunTap(Tap):
    """Streams one run to Rerun (``mode`` save | spawn | serve | memory)."""

    def __init__(self, mode: str, run_name: str, path: Path | None, serve_url: str | None = None):
        self.mode, self.run_name, self.path, self.serve_url = mode, run_name, path, serve_url
        self.recorder: Any = None
        self._next_t = -1.0
        self.seconds = 0.0
        """Wall time spent in this tap (s), to report what recording costs."""

    def tick(self, cell: WipingCell, t: float) -> None:
        if t < self._next_t:  # between display frames: nothing to do
            return
        t0 = time.perf_counter()
        if self.recorder is None:
            from wiping.viz.rerun_log import RerunRecorder

            kwargs: dict[str, Any] = {"path": self.path}
            if self.serve_url is not None:
                kwargs["serve_url"] = self.serve_url
            self.recorder = RerunRecorder(
                cell.model,
                "wiping",
                self.mode,
                recording_id=self.run_name,
                **kwargs,
            )
            self.recorder.log_static()
        rec = self.recorder
        self._next_t = t + 1.0 / rec.params.rate_hz - 1e-9
        rec.record_frame(t, cell.data)
        rec.record_force_arrow(t, cell.tool_tip_pos(), cell.true_contact_force_world())
        self.seconds += time.perf_counter() - t0

    def finish(self, result: RunResult) -> None:
        if self.recorder is None:
            return
        t0 = time.perf_counter()
        s = result.series
        self.recorder.record_scalar_block(
            s["t"],
            force_measured=s["force_meas"][:, 2],
            force_reference=s["force_ref"],
            force_true=s["force_true"][:, 2],
            error=s["signal"],
            tool_height=s["tool_pos"][:, 2],
            tutor_force=s["push_force"][:, 0],
        )
        for k in np.unique(s["period"]):
            sel = s["period"] == k
            self.recorder.record_path(
                f"period_{int(k)}", s["target"][sel], t=float(s["t"][sel][-1])
            )
        self.recorder.close()
        self.seconds += time.perf_counter() - t0

    @property
    def url(self) -> str | None:
        return None if self.recorder is None else self.recorder.url


class VideoTap(Tap):
    """Renders one run offscreen into an MP4 (needs ``MUJOCO_GL=egl`` or another GL backend)."""

    def __init__(self, path: Path, fps: float = 30.0):
        self.path, self.fps = path, fps
        self.video: Any = None

    def tick(self, cell: WipingCell, t: float) -> None:
        if self.video is None:
            from wiping.viz.video import VideoRecorder

            self.video = VideoRecorder(cell.model, self.path, fps=self.fps)
        self.video.capture(t, cell.data)

    def finish(self, result: RunResult) -> None:
        if self.video is not None:
            self.video.close()


def has_display() -> bool:
    """Whether a window can be opened (X11 or Wayland)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class ViewerTap(Tap):
    """MuJoCo's passive viewer, synced at ~60 Hz and paced to real time.

    Ctrl + right-drag on the tool applies a force to it (``xfrc_applied``); the F/T sensor
    measures it like a human push, so force coaching (eq. 18) learns from it.
    """

    def __init__(self) -> None:
        if not has_display():
            raise WipingError(
                "--viewer needs a display (neither DISPLAY nor WAYLAND_DISPLAY is set); "
                "run headless, or record with --rerun save / --video FILE.mp4"
            )
        self.viewer: Any = None
        self._start = 0.0
        self._next_sync = 0.0

    def tick(self, cell: WipingCell, t: float) -> None:
        if self.viewer is None:
            import mujoco.viewer

            self.viewer = mujoco.viewer.launch_passive(cell.model, cell.data)
            self._start = time.perf_counter() - t
        if t < self._next_sync or not self.viewer.is_running():
            return
        self._next_sync = t + 1.0 / 60.0
        ahead = t - (time.perf_counter() - self._start)
        if ahead > 0:
            time.sleep(ahead)
        self.viewer.sync()

    def finish(self, result: RunResult) -> None:
        if self.viewer is not None:
            self.viewer.close()
