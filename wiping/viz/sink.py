"""Where a Rerun recording goes, and the options a :class:`~wiping.viz.recorder.RerunRecorder`
is made with (:class:`RerunParams`): an ``.rrd`` file (``save``), a native viewer started for it
(``spawn``, which needs a display: :func:`check_can_spawn`) or a running server (``serve``,
:mod:`wiping.viz.server`). :func:`open_recording` opens one recording's own stream there (the
global stream is never used).
"""

from __future__ import annotations

import os
import sys
import uuid
from dataclasses import dataclass
from pathlib import Path

import rerun as rr

from wiping.errors import ConfigError, WipingError
from wiping.util.validation import check_choice, check_int, check_positive

#: Where a recording goes: an ``.rrd`` file, a native viewer started for it, or a running server.
MODES = ("save", "spawn", "serve")

_URL_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")


@dataclass(frozen=True)
class RerunParams:
    """Options of :class:`RerunRecorder`, validated on construction.

    Attributes:
        mode: ``save`` (write ``path``), ``spawn`` (start a native viewer on ``port``; needs a
            display) or ``serve`` (stream to the running server at ``url``, e.g.
            :attr:`wiping.viz.server.RerunServer.url`).
        path: ``save``: the ``.rrd`` file to write (its folder is created).
        url: ``serve``: the server's ``rerun+http://HOST:PORT/proxy`` address.
        port: ``spawn``: the port the native viewer listens on.
        rate_hz: Display rate of body poses and the force arrow [Hz] (an upper bound; see the
            cost model of :mod:`wiping.viz.recorder`).
        force_scale: Length of the force arrow per newton [m/N].
        normal_length: Length of the normal and tool-axis arrows [m].
        groups: MuJoCo geom groups to draw (3, collision-only by convention, is left out).
        buffer_frames: Display frames buffered before they are sent.

    Raises:
        ConfigError: A value is out of range, ``save`` has no ``.rrd`` path or ``serve`` no
            server address.
    """

    mode: str = "save"
    path: str | os.PathLike[str] | None = None
    url: str | None = None
    port: int = 9876
    rate_hz: float = 30.0
    force_scale: float = 0.01
    normal_length: float = 0.08
    groups: tuple[int, ...] = (0, 1, 2)
    buffer_frames: int = 256

    def __post_init__(self) -> None:
        check_choice("mode", self.mode, MODES)
        if self.mode == "save" and (self.path is None or not os.fspath(self.path).endswith(".rrd")):
            raise ConfigError(f"path must be a file name ending in .rrd, got {self.path!r}")
        if self.mode == "serve" and not (self.url or "").startswith(_URL_SCHEMES):
            raise ConfigError(
                f"url must be a running server's rerun+http://HOST:PORT/proxy address, "
                f"got {self.url!r}"
            )
        check_int("port", self.port, 1, 65535)
        check_positive("rate_hz", self.rate_hz)
        check_positive("force_scale", self.force_scale)
        check_positive("normal_length", self.normal_length)
        check_int("buffer_frames", self.buffer_frames, 1)


def check_can_spawn() -> None:
    """Check that ``spawn`` can open a native viewer window.

    Raises:
        WipingError: On Linux without a display (neither DISPLAY nor WAYLAND_DISPLAY is set).
    """
    has_display = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    if sys.platform.startswith("linux") and not has_display:
        raise WipingError(
            "rerun mode 'spawn' needs a display (no DISPLAY/WAYLAND_DISPLAY); "
            "use mode 'save' or 'serve'"
        )


def open_recording(
    params: RerunParams, application_id: str, recording_id: str | None
) -> rr.RecordingStream:
    """A new recording stream, going where ``params`` says.

    Args:
        params: The sink (``mode``, and ``path``, ``port`` or ``url``).
        application_id: Rerun application id.
        recording_id: Rerun recording id (default: a fresh UUID); a streamed recording
            (``spawn``, ``serve``) also gets it as its name, which the viewer lists it by (a saved
            one is known by its file name).

    Returns:
        The stream, without log time (the same run gives the same ``.rrd``).
    """
    p = params
    rec = rr.RecordingStream(application_id, recording_id=recording_id or str(uuid.uuid4()))
    rec.set_log_time_enabled(False)
    if p.mode == "save":
        assert p.path is not None
        path = Path(p.path)
        path.parent.mkdir(parents=True, exist_ok=True)
        rec.save(path)
    elif p.mode == "spawn":
        rec.spawn(port=p.port)
    else:
        assert p.url is not None
        rec.connect_grpc(p.url)
    if p.mode != "save" and recording_id is not None:
        # a streamed recording has no file name: the viewer lists it by this name
        rec.send_recording_name(recording_id)
    return rec


__all__ = ["MODES", "RerunParams", "check_can_spawn", "open_recording"]
