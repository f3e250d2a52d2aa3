"""The served viewer of ``--rerun serve``: a gRPC server and a web viewer, bound to one address.

:class:`RerunServer` runs the ``rerun`` executable that ships with rerun-sdk (``rerun
--serve-web --bind HOST --port GRPC_PORT --web-viewer-port WEB_PORT``) as a child process: it
hosts the gRPC message proxy that recordings stream into and the web viewer's page, both on
``HOST`` (127.0.0.1 by default: only this machine can connect). The server is independent of
any recording, so every run of a scenario streams its own recording into it
(:class:`~wiping.viz.sink.RerunParams` ``mode="serve"``, ``url=server.url``) and one web
viewer shows them all; the server keeps them (up to 1 GiB) for viewers that connect late.

The ports are checked before anything starts (:func:`check_port_free`): a busy port is a
:class:`~wiping.errors.ConfigError` naming the port and the command-line option that moves it.
Binding another interface than the loopback lets anyone who can reach that interface read the
recordings: the server has no authentication.
"""

from __future__ import annotations

import atexit
import contextlib
import errno
import importlib.util
import ipaddress
import os
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO
from urllib.parse import quote

from wiping.errors import ConfigError, WipingError

#: The command-line option that sets each field of :class:`ServeParams`.
OPTIONS = {"host": "--rerun-host", "grpc_port": "--rerun-port", "web_port": "--rerun-web-port"}


def parse_port(option: str, value: int | str) -> int:
    """A TCP port from a command-line string or an int.

    Args:
        option: The option it came from (named in the message).
        value: The value.

    Returns:
        The port.

    Raises:
        ConfigError: Not an integer in [1, 65535].
    """
    try:
        port = int(value)
    except (TypeError, ValueError):
        port = -1
    if isinstance(value, bool) or port < 1 or port > 65535:
        raise ConfigError(f"{option} must be an integer in [1, 65535], got {value!r}")
    return port


@dataclass(frozen=True)
class ServeParams:
    """Where :class:`RerunServer` listens.

    Attributes:
        host: IP address both servers bind to (``--rerun-host``); ``0.0.0.0`` or ``::`` is every
            interface.
        grpc_port: Port of the gRPC server that recordings stream to and viewers read from
            (``--rerun-port``).
        web_port: Port of the web viewer's page (``--rerun-web-port``).

    Raises:
        ConfigError: The host is not an IP address, a port is outside [1, 65535], or both ports
            are the same. Messages name the command-line option.
    """

    host: str = "127.0.0.1"
    grpc_port: int = 9876
    web_port: int = 9090

    def __post_init__(self) -> None:
        try:
            ipaddress.ip_address(self.host)
        except ValueError:
            raise ConfigError(
                f"{OPTIONS['host']} must be an IP address such as 127.0.0.1 or 0.0.0.0, "
                f"got {self.host!r}"
            ) from None
        object.__setattr__(self, "grpc_port", parse_port(OPTIONS["grpc_port"], self.grpc_port))
        object.__setattr__(self, "web_port", parse_port(OPTIONS["web_port"], self.web_port))
        if self.grpc_port == self.web_port:
            raise ConfigError(
                f"{OPTIONS['web_port']} must differ from {OPTIONS['grpc_port']}, "
                f"both are {self.grpc_port}"
            )

    @classmethod
    def parse(cls, host: str | None, grpc_port: str | None, web_port: str | None) -> ServeParams:
        """Build from command-line strings; None keeps a field's default.

        Args:
            host: ``--rerun-host``.
            grpc_port: ``--rerun-port``.
            web_port: ``--rerun-web-port``.

        Returns:
            The validated parameters.

        Raises:
            ConfigError: As the constructor.
        """
        d = cls()
        grpc = d.grpc_port if grpc_port is None else parse_port(OPTIONS["grpc_port"], grpc_port)
        web = d.web_port if web_port is None else parse_port(OPTIONS["web_port"], web_port)
        return cls(host=d.host if host is None else host, grpc_port=grpc, web_port=web)

    @property
    def url_host(self) -> str:
        """The host to put in addresses: the loopback for a wildcard bind, IPv6 in brackets."""
        ip = ipaddress.ip_address(self.host)
        if ip.is_unspecified:
            ip = ipaddress.ip_address("::1" if ip.version == 6 else "127.0.0.1")
        return f"[{ip}]" if ip.version == 6 else str(ip)

    @property
    def url(self) -> str:
        """The gRPC address recordings stream to and native viewers connect to."""
        return f"rerun+http://{self.url_host}:{self.grpc_port}/proxy"

    @property
    def web_url(self) -> str:
        """The address to open in a browser: the web viewer, told where the gRPC server is."""
        return f"http://{self.url_host}:{self.web_port}/?url={quote(self.url, safe='')}"

    @property
    def connect_command(self) -> str:
        """The command that opens a native viewer on the served recordings."""
        return f"rerun --connect {self.url}"


def check_port_free(host: str, port: int, option: str) -> None:
    """Check that a TCP port can be bound on ``host`` by binding it for a moment.

    Args:
        host: IP address to bind.
        port: The port.
        option: The command-line option that sets the port (named in the message).

    Raises:
        ConfigError: The port is in use (or not available) on that address.
    """
    family = socket.AF_INET6 if ipaddress.ip_address(host).version == 6 else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as sock:
        if os.name == "posix":  # as servers do: a port in TIME_WAIT is free
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((host, port))
        except OSError as exc:
            why = "in use" if exc.errno == errno.EADDRINUSE else f"not available ({exc.strerror})"
            raise ConfigError(
                f"port {port} on {host} is {why}; choose another with {option}"
            ) from None


def rerun_executable() -> Path:
    """The ``rerun`` executable that ships with rerun-sdk (not the ``rerun`` Python wrapper on
    ``PATH``, which would not pass a stop signal on).

    Returns:
        Its path.

    Raises:
        WipingError: rerun-sdk's ``rerun_cli`` package or its executable is missing.
    """
    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.origin is not None:
        folder = Path(spec.origin).parent
        name = "rerun.exe" if sys.platform.startswith("win") else "rerun"
        for candidate in (folder / "Rerun.app" / "Contents" / "MacOS" / "Rerun", folder / name):
            if candidate.is_file():
                return candidate
    raise WipingError("--rerun serve needs the rerun executable of rerun-sdk (rerun_cli/rerun)")


def _accepts(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host.strip("[]"), port), timeout=0.5):
            return True
    except OSError:
        return False


class RerunServer:
    """The ``rerun`` executable serving a gRPC proxy and the web viewer, as a child process.

    Usage::

        server = RerunServer(ServeParams())
        server.start()                      # checks the ports, waits until both listen
        ... RerunRecorder(model, RerunParams(mode="serve", url=server.params.url)) ...
        server.stop()

    Args:
        params: Address and ports.
    """

    def __init__(self, params: ServeParams) -> None:
        self.params = params
        self.process: subprocess.Popen[bytes] | None = None
        self._log: IO[bytes] | None = None

    def start(self, timeout: float = 60.0) -> None:
        """Check both ports are free, start the server and wait until both ports accept
        connections.

        Args:
            timeout: Seconds to wait for the server to listen.

        Raises:
            ConfigError: A port is in use (nothing has been started then).
            WipingError: The executable is missing, or the server exited or did not listen in
                time (the message carries the last line of its log).
        """
        p = self.params
        check_port_free(p.host, p.grpc_port, OPTIONS["grpc_port"])
        check_port_free(p.host, p.web_port, OPTIONS["web_port"])
        exe = rerun_executable()
        cmd = [
            str(exe),
            "--serve-web",
            "--bind",
            p.host,
            "--port",
            str(p.grpc_port),
            "--web-viewer-port",
            str(p.web_port),
            # the page may be opened under any name of the host it is served from
            "--cors-allow-origin",
            f"http://*:{p.web_port}",
        ]
        self._log = tempfile.TemporaryFile()  # noqa: SIM115 - lives as long as the server
        self.process = subprocess.Popen(
            cmd, stdin=subprocess.DEVNULL, stdout=self._log, stderr=subprocess.STDOUT
        )
        atexit.register(self.stop)  # however the process ends (short of a kill), no orphan
        deadline = time.monotonic() + timeout
        host = p.url_host
        while not (_accepts(host, p.grpc_port) and _accepts(host, p.web_port)):
            if self.process.poll() is not None or time.monotonic() > deadline:
                why = (
                    f"exited with code {self.process.returncode}"
                    if self.process.poll() is not None
                    else f"did not listen within {timeout:g} s"
                )
                last = self._last_log_line()
                self.stop()
                raise WipingError(f"rerun serve: the server {why}" + (f": {last}" if last else ""))
            time.sleep(0.1)

    def _last_log_line(self) -> str:
        if self._log is None:
            return ""
        self._log.seek(0)
        lines = [ln.strip() for ln in self._log.read().decode(errors="replace").splitlines()]
        lines = [ln for ln in lines if ln]
        return lines[-1] if lines else ""

    def running(self) -> bool:
        """Whether the server process is alive."""
        return self.process is not None and self.process.poll() is None

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the server (terminate, then kill after ``timeout`` s). Idempotent."""
        proc, self.process = self.process, None
        atexit.unregister(self.stop)
        if proc is not None and proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if self._log is not None:
            with contextlib.suppress(OSError):
                self._log.close()
            self._log = None
