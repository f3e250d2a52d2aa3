"""``--rerun serve``: addresses, option checks, busy ports, a multi-run scenario read back from
the server, and the web viewer rendering a run in a real (headless) browser.

Everything listens on 127.0.0.1 only, on ports the OS says are free.
"""

from __future__ import annotations

import ipaddress
import os
import queue
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from collections.abc import Iterator
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from wiping import cli
from wiping.errors import ConfigError
from wiping.viz.server import ServeParams, check_port_free, rerun_executable

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
SHORT = ["--set", "task.periods=1", "--set", "task.demo_periods=2"]
"""One adaptation period after two demonstrated ones (after a single one the DMP's first target is
far enough from the demonstration's that the switch takes the iiwa's elbow to 1.05 of its rating:
the joint-speed monitor stops that run, which then exits 1)."""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _ports() -> tuple[int, int]:
    a = _free_port()
    b = _free_port()
    while b == a:
        b = _free_port()
    return a, b


# ---------------------------------------------------------------------------------------------
# addresses and option checks
# ---------------------------------------------------------------------------------------------


def test_default_addresses_are_local_and_say_where_to_look() -> None:
    p = ServeParams()
    assert (p.host, p.grpc_port, p.web_port) == ("127.0.0.1", 9876, 9090)
    assert p.url == "rerun+http://127.0.0.1:9876/proxy"
    assert p.web_url == "http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9876%2Fproxy"
    assert p.connect_command == "rerun --connect rerun+http://127.0.0.1:9876/proxy"


def test_wildcard_and_ipv6_hosts_give_connectable_addresses() -> None:
    assert ServeParams(host="0.0.0.0").url == "rerun+http://127.0.0.1:9876/proxy"
    assert ServeParams(host="::").url == "rerun+http://[::1]:9876/proxy"
    assert ServeParams(host="::1", web_port=8080).web_url.startswith("http://[::1]:8080/?url=")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("localhost", None, None), "--rerun-host must be an IP address such as 127.0.0.1 or "
         "0.0.0.0, got 'localhost'"),
        ((None, "abc", None), "--rerun-port must be an integer in [1, 65535], got 'abc'"),
        ((None, "0", None), "--rerun-port must be an integer in [1, 65535], got '0'"),
        ((None, None, "70000"), "--rerun-web-port must be an integer in [1, 65535], got '70000'"),
        ((None, "9090", None), "--rerun-web-port must differ from --rerun-port, both are 9090"),
    ],
)  # fmt: skip
def test_bad_serve_options_are_config_errors(args: tuple, message: str) -> None:
    with pytest.raises(ConfigError) as err:
        ServeParams.parse(*args)
    assert str(err.value) == message


def _one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--rerun-host", "0.0.0.0"], "--rerun-host needs --rerun serve"),
        (["--rerun", "save", "--rerun-web-port", "9000"], "--rerun-web-port needs --rerun serve"),
        (["--rerun", "save", "--rerun-port", "9000"],
         "--rerun-port needs --rerun serve or --rerun spawn"),
        (["--rerun", "serve", "--rerun-port", "x"],
         "--rerun-port must be an integer in [1, 65535], got 'x'"),
    ],
)  # fmt: skip
def test_cli_rejects_misplaced_or_bad_rerun_options(
    extra: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    code = cli.main(["run", "flat_acquire", "--quiet", "--out", str(out), *extra])
    assert code == 2
    assert _one_error_line(capsys) == f"wiping: error: {message}"
    assert not out.exists()


def test_spawn_without_display_fails_before_the_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    if not sys.platform.startswith("linux"):
        pytest.skip("display detection is Linux-only")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    out = tmp_path / "out"
    assert cli.main(["run", "flat_acquire", "--quiet", "--out", str(out), "--rerun", "spawn"]) == 2
    assert _one_error_line(capsys).startswith("wiping: error: rerun mode 'spawn' needs a display")
    assert not out.exists()


@pytest.mark.parametrize("busy", ["--rerun-port", "--rerun-web-port"])
def test_a_busy_port_is_one_line_before_the_run(
    busy: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    grpc, web = _ports()
    taken = grpc if busy == "--rerun-port" else web
    out = tmp_path / "out"
    with socket.socket() as blocker:
        blocker.bind(("127.0.0.1", taken))
        blocker.listen()
        code = cli.main(
            ["run", "flat_acquire", "--quiet", "--out", str(out), "--rerun", "serve",
             "--rerun-port", str(grpc), "--rerun-web-port", str(web)]
        )  # fmt: skip
    assert code == 2
    assert _one_error_line(capsys) == (
        f"wiping: error: port {taken} on 127.0.0.1 is in use; choose another with {busy}"
    )
    assert not out.exists()  # nothing ran


def test_check_port_free_accepts_a_free_port() -> None:
    check_port_free("127.0.0.1", _free_port(), "--rerun-port")


# ---------------------------------------------------------------------------------------------
# a served scenario, in a subprocess
# ---------------------------------------------------------------------------------------------


class Served:
    """``wiping run ... --rerun serve`` as a subprocess; its stderr lines arrive on a queue."""

    def __init__(self, args: list[str], out: Path, env: dict[str, str]) -> None:
        self.grpc, self.web = _ports()
        cmd = [sys.executable, "-m", "wiping", "run", *args, "--quiet", "--no-figures",
               "--out", str(out), "--rerun", "serve",
               "--rerun-port", str(self.grpc), "--rerun-web-port", str(self.web)]  # fmt: skip
        self.proc = subprocess.Popen(
            cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        self.lines: queue.Queue[str] = queue.Queue()
        self.seen: list[str] = []
        assert self.proc.stderr is not None
        threading.Thread(target=self._read, args=(self.proc.stderr,), daemon=True).start()

    def _read(self, stream: object) -> None:
        for line in stream:  # type: ignore[attr-defined]
            self.lines.put(line.rstrip("\n"))

    def wait_for(self, prefix: str, timeout: float) -> str:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.5)
            except queue.Empty:
                if self.proc.poll() is not None:
                    break
                continue
            self.seen.append(line)
            if line.startswith(prefix):
                return line
        raise AssertionError(f"no line starting {prefix!r}; stderr so far: {self.seen}")

    def stop(self, sig: int = signal.SIGINT) -> int:
        """Ctrl-C (by default), as a person would; the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            return self.proc.wait(timeout=30)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()


@pytest.fixture
def env(tmp_path: Path) -> dict[str, str]:
    """The environment of the served run: the rerun executable's settings and analytics state in
    a temporary home, its usage analytics off (it would try to reach the internet)."""
    home = tmp_path / "home"
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    env.update(XDG_CONFIG_HOME=str(home / "config"), XDG_DATA_HOME=str(home / "data"))
    subprocess.run(
        [str(rerun_executable()), "analytics", "disable"], env=env, capture_output=True, timeout=60
    )
    return env


@pytest.fixture
def served_flat(tmp_path: Path, env: dict[str, str]) -> Iterator[Served]:
    served = Served(["flat_acquire", *SHORT], tmp_path / "out", env)
    yield served
    served.stop()


def _listening(port: int) -> set[str]:
    """The addresses a TCP port listens on, from /proc/net/tcp and tcp6 (Linux)."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not Path(table).exists():
            continue
        for row in Path(table).read_text().splitlines()[1:]:
            local, state = row.split()[1], row.split()[3]
            addr, hexport = local.split(":")
            if state != "0A" or int(hexport, 16) != port:  # 0A: LISTEN
                continue
            raw = bytes.fromhex(addr)
            # the kernel prints each 32-bit word in host (little-endian) order
            words = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
            found.add(str(ipaddress.ip_address(words)))
    return found


def _reader(path: Path) -> RrdReader:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a downloaded live stream has no footer
        return RrdReader(path)


def _download(url: str, folder: Path, expect: int, timeout: float = 60.0) -> Path:
    """What the server holds, via ``rerun download`` (a live stream: stopped once the file has
    ``expect`` recordings and stopped growing)."""
    proc = subprocess.Popen(
        [str(rerun_executable()), "download", url, "-o", str(folder)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    path = folder / "output.rrd"
    deadline, size, stable = time.monotonic() + timeout, -1, 0
    try:
        while time.monotonic() < deadline:
            time.sleep(0.5)
            new = path.stat().st_size if path.exists() else -1
            stable = stable + 1 if new == size and new > 0 else 0
            size = new
            if stable >= 3 and len(_reader(path).recordings()) >= expect:
                break
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return path


@pytest.mark.slow
def test_every_run_of_a_multi_run_scenario_is_served(tmp_path: Path, env: dict[str, str]) -> None:
    served = Served(["tilted_compare", *SHORT], tmp_path / "out", env)
    try:
        web = served.wait_for("rerun: web viewer at ", 120)
        assert web == (
            f"rerun: web viewer at http://127.0.0.1:{served.web}/?url=rerun%2Bhttp%3A%2F%2F"
            f"127.0.0.1%3A{served.grpc}%2Fproxy"
        )
        native = served.wait_for("rerun: native viewer: ", 10)
        assert native == (
            f"rerun: native viewer: rerun --connect rerun+http://127.0.0.1:{served.grpc}/proxy"
        )
        if Path("/proc/net/tcp").exists():  # Linux: what the two ports listen on
            assert _listening(served.grpc) == _listening(served.web) == {"127.0.0.1"}
        serving = served.wait_for("rerun: serving ", 600)
        assert "3 recording(s) (velocity_resolved, direct, diff)" in serving
        url = f"rerun+http://127.0.0.1:{served.grpc}/proxy"
        rrd = _download(url, tmp_path, expect=3)
        reader = _reader(rrd)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "several recording stores": we pass store=
            entries = {e.recording_id: e for e in reader.recordings()}
            assert sorted(entries) == ["diff", "direct", "velocity_resolved"]
            for entry in entries.values():
                assert entry.application_id == "wiping"
                chunks = list(reader.stream(store=entry).to_chunks())
                paths = {c.entity_path for c in chunks}
                names = [
                    c.to_record_batch().column("RecordingInfo:name").to_pylist()
                    for c in chunks
                    if c.entity_path == "/__properties"
                    and "RecordingInfo:name" in c.to_record_batch().schema.names
                ]
                assert names == [[[entry.recording_id]]], names  # listed by the run's name
                for p in ("/world/bodies/link7", "/world/contact_force", "/plots/force/measured",
                          "/plots/tutor_force", "/world/dmp_path/period_1"):  # fmt: skip
                    assert p in paths, (entry.recording_id, p)
    finally:
        code = served.stop()
    assert code == 0, served.seen
    # Ctrl-C stopped the server too: both ports are free again
    check_port_free("127.0.0.1", served.grpc, "--rerun-port")
    check_port_free("127.0.0.1", served.web, "--rerun-web-port")


# ---------------------------------------------------------------------------------------------
# the web viewer in a real browser
# ---------------------------------------------------------------------------------------------

CHROMIUM_ARGS = [
    "--no-sandbox",  # CI runs as root
    "--headless",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def _browser_or_skip() -> None:
    if not Path(CHROMIUM).exists():
        pytest.skip(f"needs Debian's chromium at {CHROMIUM} (apt-get install chromium)")
    pytest.importorskip("playwright.sync_api", reason="needs the playwright package (dev extra)")


def _viewer_state(page: object) -> str:
    """The web viewer's own state (its JS handle), as text: the recordings it has and its views."""
    raw = page.evaluate(  # type: ignore[attr-defined]
        "() => window._handle ? Array.from(window._handle.viewer_state()) : []"
    )
    return bytes(raw).decode("latin-1")


@pytest.mark.slow
def test_web_viewer_renders_a_served_run_in_chromium(served_flat: Served) -> None:
    _browser_or_skip()
    from playwright.sync_api import sync_playwright

    t_start = time.monotonic()
    line = served_flat.wait_for("rerun: web viewer at ", 120)
    web_url = line.removeprefix("rerun: web viewer at ")
    served_flat.wait_for("rerun: serving ", 300)
    with tempfile.TemporaryDirectory() as profile, sync_playwright() as pw:
        context = pw.chromium.launch_persistent_context(
            profile,
            executable_path=CHROMIUM,
            args=CHROMIUM_ARGS,
            headless=True,
            viewport={"width": 1280, "height": 800},
        )
        try:
            # hermetic: the page may load only from this machine (it also asks for web fonts)
            context.route(
                "**/*",
                lambda route: (
                    route.continue_()
                    if route.request.url.startswith(("http://127.0.0.1", "ws://127.0.0.1"))
                    else route.abort()
                ),
            )
            page = context.new_page()
            page.goto(web_url)
            blank = page.screenshot()
            deadline = time.monotonic() + 300
            state, paths = _wait_for_recording(page, Path(profile) / "held.rrd", deadline)
            assert "recording_id=velocity_resolved" in state, "the recording never arrived"
            # the blueprint's views, by their entities
            for origin in ("plots/force", "plots/error", "plots/tool_height", "plots/tutor_force"):
                assert origin in state, origin
            assert set(EXPECTED) <= paths, sorted(set(EXPECTED) - paths)
            shot = _wait_for_scene(page, deadline)
            assert shot is not None, "the 3-D view stayed blank"
            assert shot != blank
        finally:
            context.close()
    print(f"browser test: {time.monotonic() - t_start:.0f} s", file=sys.stderr)
    assert served_flat.stop(signal.SIGTERM) == 0  # a service manager's stop: a clean exit too


EXPECTED = ("/plots/force/measured", "/plots/tutor_force", "/world/bodies/link7",
            "/world/contact_force", "/world/dmp_path/period_1")  # fmt: skip


def _wait_for_recording(page: object, held: Path, deadline: float) -> tuple[str, set[str]]:
    """Poll until the viewer holds the run: its state names the recording and the views, and
    its own save of the recording (its JS handle) has every entity of :data:`EXPECTED` (the
    data stream in for a while). Returns the last state and entity paths seen."""
    from playwright.sync_api import Error as PlaywrightError

    state, paths = "", set[str]()
    while time.monotonic() < deadline:
        state = _viewer_state(page)
        if "recording_id=velocity_resolved" in state:
            try:
                raw = page.evaluate("() => Array.from(window._handle.save_recording())")  # type: ignore[attr-defined]
            except PlaywrightError:  # no active recording yet
                raw = []
            held.write_bytes(bytes(raw))
            try:
                paths = {c.entity_path for c in _reader(held).stream().to_chunks()}
            except ValueError:  # the viewer knows of the recording but holds no data yet
                paths = set()
            if set(EXPECTED) <= paths:
                break
        time.sleep(2)
    return state, paths


def _scene_pixels(png: bytes) -> tuple[int, int]:
    """(distinct colours, robot-orange pixels) in the 3-D view's area of a screenshot (left of
    the plots, below the top bar, right of the side panel). The loading screen is one colour;
    the welcome screen has no orange robot."""
    import io

    from PIL import Image

    img = Image.open(io.BytesIO(png)).convert("RGB")
    w, h = img.size
    view = img.crop((int(0.2 * w), int(0.1 * h), int(0.55 * w), int(0.7 * h)))
    flat = getattr(view, "get_flattened_data", view.getdata)
    pixels = list(flat())
    # the iiwa's orange (0.96, 0.45, 0.02), lit and shaded: red well above green above blue
    orange = sum(1 for r, g, b in pixels if r > 80 and r > 1.6 * g and g > 2 * b + 10)
    return len(set(pixels)), orange


def _wait_for_scene(page: object, deadline: float) -> bytes | None:
    """A screenshot once the 3-D view shows the shaded robot, or None at the deadline."""
    while time.monotonic() < deadline:
        shot: bytes = page.screenshot()  # type: ignore[attr-defined]
        colours, orange = _scene_pixels(shot)
        if colours > 200 and orange > 500:
            return shot
        time.sleep(2)
    return None
