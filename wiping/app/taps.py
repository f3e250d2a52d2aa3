"""Observers of a run, hooked into :func:`wiping.runner.run_method`'s ``on_tick``.

A tap sees the cell after every task tick and must not change it. Three exist:
:class:`RerunTap` (a Rerun recording: geometry and body poses at a display rate, the
contact-force arrow, then the time series and the DMP path per period in batches at the
end), :class:`VideoTap` (offscreen MP4), and :class:`ViewerTap` (MuJoCo's passive viewer,
paced to real time; the mouse pushes on the tool are the coaching input).
:class:`RerunSession` turns the command line's ``--rerun*`` options into one
:class:`RerunTap` per run (and, for ``--rerun serve``, runs the served viewer).
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from wiping.errors import ConfigError, WipingError

if TYPE_CHECKING:
    from wiping.cell import WipingCell
    from wiping.cell.patch import ContactPatch
    from wiping.perception import CameraFrame
    from wiping.runner import RunResult
    from wiping.viz.recorder import RerunRecorder
    from wiping.viz.server import RerunServer, ServeParams
    from wiping.viz.sink import RerunParams


class Tap:
    """Base class: ``tick`` after every task tick, ``frame`` with every camera frame (gesture
    coaching from the camera), ``finish`` once with the result."""

    def tick(self, cell: WipingCell, t: float) -> None:  # pragma: no cover - interface
        pass

    def frame(self, frame: CameraFrame) -> None:  # pragma: no cover - interface
        pass

    def finish(self, result: RunResult) -> None:  # pragma: no cover - interface
        pass


class RerunTap(Tap):
    """Records one run to Rerun (:class:`wiping.viz.recorder.RerunRecorder`).

    On the first tick it opens the recording (geometry, blueprint); on each tick the recorder's
    display-rate throttle decides whether to take a frame (body poses and the contact-force
    arrow), and between frames the tick returns after one comparison; ``finish`` sends the eight
    time series and the DMP path of every period — for a run with an estimated surface normal
    also the tool axis and the estimated and true normals as arrows at the display rate, and
    their three series; for a run with a dirt layer (``coverage``) the dirt on the table at the
    display rate; with the flat pad its elements in contact, coloured by their force, at each
    display frame — and closes the recording.

    Args:
        params: Sink and rates (``RerunParams``).
        run_name: The recording id (the run's name).
    """

    def __init__(self, params: RerunParams, run_name: str) -> None:
        self.params, self.run_name = params, run_name
        self.recorder: RerunRecorder | None = None
        self.seconds = 0.0
        """Wall time spent in this tap (s), to report what recording costs."""
        self._early: list[tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]
        self._early = []
        self._patch: ContactPatch | None = None
        self._patch_frames: list[tuple[float, np.ndarray, np.ndarray]] = []

    def tick(self, cell: WipingCell, t: float) -> None:
        if self.recorder is not None and not self.recorder.frame_due(t):
            return
        t0 = time.perf_counter()
        if self.recorder is None:
            from wiping.viz.recorder import RerunRecorder

            self.recorder = RerunRecorder(cell.model, self.params, recording_id=self.run_name)
            self.recorder.frame_due(t)  # the first frame
            for early in self._early:  # camera frames exposed before the first tick
                self.recorder.record_camera(*early)
            self._early.clear()
            self._patch = _face_patch(cell)
        self.recorder.record_frame(
            t, cell.data, cell.tool_tip_pos(), cell.true_contact_force_world()
        )
        if self._patch is not None:  # the flat pad: its elements' forces at this frame
            patch = self._patch
            patch.update()
            centres = cell.data.geom_xpos[patch.geom_ids]
            self._patch_frames.append((t, centres.copy(), patch.forces.copy()))
        self.seconds += time.perf_counter() - t0

    def frame(self, frame: CameraFrame) -> None:
        """Log a camera frame: the image with the detections, and the markers in 3-D."""
        t0 = time.perf_counter()
        dets = frame.detections
        pixels = np.stack([d.pixel for d in dets])
        boxes = np.stack([d.box for d in dets])
        found = np.stack([d.position for d in dets])
        if self.recorder is None:  # the recorder opens at the first tick, with the model
            self._early.append((frame.t, frame.rgb.copy(), pixels, boxes, found, frame.truth))
        else:
            self.recorder.record_camera(frame.t, frame.rgb, pixels, boxes, found, frame.truth)
        self.seconds += time.perf_counter() - t0

    def finish(self, result: RunResult) -> None:
        if self.recorder is None:
            return
        t0 = time.perf_counter()
        s = result.series
        self.recorder.record_series(
            s["t"],
            force_measured=s["force_meas"][:, 2],
            force_reference=s["force_ref"],
            force_true=s["force_true"][:, 2],
            error=s["signal"],
            tool_height=s["tool_pos"][:, 2],
            tutor_force=s["push_force"][:, 0],
            omega_estimate=s["omega"],
            omega_true=s["omega_true"],
        )
        for k in np.unique(s["period"]):
            sel = s["period"] == k
            self.recorder.record_path(
                f"period_{int(k)}", s["target"][sel], t=float(s["t"][sel][-1])
            )
        if result.normal_estimated:
            self._record_normals(result)
        if "dirt_final" in s and s["t"].size:
            self._record_dirt(result)
        if self._patch_frames:
            from wiping.scene.face import ELEMENT_RADIUS_M

            t, centres, forces = zip(*self._patch_frames, strict=True)
            self.recorder.record_patch(t, np.stack(centres), np.stack(forces), ELEMENT_RADIUS_M)
        self.recorder.close()
        self.seconds += time.perf_counter() - t0

    def _record_dirt(self, result: RunResult) -> None:
        """The dirt layer on the table at the display rate (area wiping): the run's layer wiped
        again from its recorded contact (:func:`wiping.runner.dirt.replay_series`)."""
        from wiping.runner.dirt import replay_series
        from wiping.viz.frames import frame_indices

        assert self.recorder is not None
        s = result.series
        i = frame_indices(s["t"], self.params.rate_hz)
        frames = replay_series(s, i)
        x, y = np.meshgrid(s["dirt_x"], s["dirt_y"])
        cells = np.stack([x.ravel(), y.ravel(), s["dirt_z"].ravel() + 0.001], axis=1)
        cell = float(s["dirt_params"][0])
        self.recorder.record_dirt(s["t"][i], cells, frames.reshape(frames.shape[0], -1), cell)

    def _record_normals(self, result: RunResult) -> None:
        """The tool axis and the normals at the display rate, and their series (estimated normal
        only)."""
        from wiping.analysis.normal import angle_deg

        assert self.recorder is not None
        s = result.series
        t = s["t"]
        if t.size == 0:
            return
        n_true = s["normal_true"]
        self.recorder.record_series(
            t,
            normal_force=np.sum(s["force_true"] * n_true, axis=1),
            tool_axis_error=angle_deg(-s["tool_axis"], n_true),
            normal_estimate_error=angle_deg(s["normal_est"], n_true),
        )
        from wiping.viz.frames import frame_indices

        i = frame_indices(t, self.params.rate_hz)  # the display frames of the poses
        self.recorder.record_normals(
            t[i],
            s["tool_pos"][i],
            tool_axis=-s["tool_axis"][i],
            estimated=s["normal_est"][i],
            true=n_true[i],
        )


def _face_patch(cell: WipingCell) -> ContactPatch | None:
    """The flat pad's contact reader for ``cell`` (``None``: the sphere)."""
    import mujoco

    from wiping.cell.patch import ContactPatch
    from wiping.scene.face import FACE_BODY

    if mujoco.mj_name2id(cell.model, mujoco.mjtObj.mjOBJ_BODY, FACE_BODY) < 0:
        return None
    return ContactPatch(cell.model, cell.data)


class RerunSession:
    """The Rerun side of ``wiping run --rerun MODE``: one :class:`RerunTap` per run.

    ``save`` writes ``OUT/<run>.rrd``; ``spawn`` streams into a native viewer (on ``port``);
    ``serve`` starts one :class:`~wiping.viz.server.RerunServer` before the first run, says where
    to look, streams every run into it as its own recording, and after the runs serves until
    Ctrl-C (or SIGTERM).

    Build it with :meth:`open`, which checks the options and, for ``serve``, the ports, before
    any run starts.

    Args:
        mode: ``save``, ``spawn`` or ``serve``.
        out: The output folder.
        serve: ``serve``: the server's address and ports.
        port: ``spawn``: the native viewer's port.
    """

    def __init__(self, mode: str, out: Path, serve: ServeParams | None, port: int) -> None:
        self.mode, self.out, self.serve, self.port = mode, out, serve, port
        self.server: RerunServer | None = None
        self.taps: list[RerunTap] = []
        self.import_seconds = 0.0
        """Wall time of importing the Rerun SDK (s), counted in :attr:`seconds`."""
        self._sigterm: Any = None

    @classmethod
    def open(
        cls,
        mode: str | None,
        out: Path,
        *,
        host: str | None = None,
        port: str | None = None,
        web_port: str | None = None,
    ) -> RerunSession | None:
        """Check the ``--rerun*`` options and, for ``serve``, start the server.

        Args:
            mode: ``--rerun`` (save, spawn, serve) or None.
            out: The output folder (``save`` writes ``<run>.rrd`` into it).
            host: ``--rerun-host`` (serve only).
            port: ``--rerun-port`` (serve: the gRPC port; spawn: the native viewer's).
            web_port: ``--rerun-web-port`` (serve only).

        Returns:
            The session, or None without ``--rerun``.

        Raises:
            ConfigError: An option that the mode does not take, a bad value, a busy port.
            WipingError: ``spawn`` without a display, or the server could not start.
        """
        if mode != "serve":
            for option, value in (("--rerun-host", host), ("--rerun-web-port", web_port)):
                if value is not None:
                    raise ConfigError(f"{option} needs --rerun serve")
        if mode not in ("serve", "spawn") and port is not None:
            raise ConfigError("--rerun-port needs --rerun serve or --rerun spawn")
        if mode is None:
            return None
        from wiping.viz.server import ServeParams, parse_port

        serve = ServeParams.parse(host, port, web_port) if mode == "serve" else None
        spawn_port = parse_port("--rerun-port", port) if port is not None else 9876
        session = cls(mode, out, serve, spawn_port)
        t0 = time.perf_counter()
        from wiping.viz.sink import check_can_spawn  # importing the SDK: part of the cost

        session.import_seconds = time.perf_counter() - t0
        if mode == "spawn":
            check_can_spawn()  # before the run, not at its first tick
        if serve is not None:
            session._start_server(serve)
        return session

    def _start_server(self, serve: ServeParams) -> None:
        from wiping.viz.server import RerunServer

        self.server = RerunServer(serve)
        self.server.start()
        if threading.current_thread() is threading.main_thread():
            self._sigterm = signal.signal(signal.SIGTERM, _sigterm_as_interrupt)
        print(f"rerun: web viewer at {serve.web_url}", file=sys.stderr)
        print(f"rerun: native viewer: {serve.connect_command}", file=sys.stderr)

    def tap(self, run_name: str) -> RerunTap:
        """The tap that records run ``run_name`` (recording id ``run_name``)."""
        from wiping.viz.sink import RerunParams

        if self.mode == "save":
            params = RerunParams(mode="save", path=self.out / f"{run_name}.rrd")
        elif self.mode == "spawn":
            params = RerunParams(mode="spawn", port=self.port)
        else:
            assert self.serve is not None
            params = RerunParams(mode="serve", url=self.serve.url)
        tap = RerunTap(params, run_name)
        self.taps.append(tap)
        return tap

    @property
    def seconds(self) -> float:
        """Wall time spent recording (s): importing the SDK and every run's tap."""
        return self.import_seconds + sum(tap.seconds for tap in self.taps)

    def wait(self) -> None:
        """``serve``: keep serving until Ctrl-C, SIGTERM or the server's end, then stop it.
        Other modes return at once."""
        if self.server is None or self.serve is None:
            return
        names = ", ".join(tap.run_name for tap in self.taps)
        print(
            f"rerun: serving {len(self.taps)} recording(s) ({names}) at {self.serve.web_url}; "
            "press Ctrl-C to stop",
            file=sys.stderr,
        )
        try:
            while self.server.running():
                time.sleep(0.2)
            print("rerun: the server stopped", file=sys.stderr)
        except KeyboardInterrupt:
            pass
        finally:
            self.close()

    def close(self) -> None:
        """Stop the server, if any (idempotent)."""
        if self.server is not None:
            self.server.stop()
            self.server = None
        if self._sigterm is not None:
            signal.signal(signal.SIGTERM, self._sigterm)
            self._sigterm = None


def _sigterm_as_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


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
        self._threads: list[threading.Thread] = []
        self._start = 0.0
        self._next_sync = 0.0

    def tick(self, cell: WipingCell, t: float) -> None:
        if self.viewer is None:
            import mujoco.viewer

            before = set(threading.enumerate())
            self.viewer = mujoco.viewer.launch_passive(cell.model, cell.data)
            self._threads = [t for t in threading.enumerate() if t not in before]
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
            # wait for the viewer's render thread to end: at exit GLFW terminates (an atexit
            # handler), and a render loop still running then crashes the process
            for thread in self._threads:
                thread.join(timeout=5.0)
