"""The ``wiping`` command: outputs, exit codes, and what bad input gets (one line, exit 2)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wiping import cli

ROOT = Path(__file__).resolve().parents[1]
SHORT = ["--set", "task.periods=2", "--quiet", "--no-figures"]


def wiping(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "wiping", *args],
        capture_output=True,
        text=True,
        cwd=cwd or ROOT,
        timeout=600,
    )


def test_list_shows_every_bundled_scenario_on_one_line() -> None:
    out = wiping("list")
    assert out.returncode == 0
    names = [line.split()[0] for line in out.stdout.splitlines()]
    assert names == sorted(
        [
            "area_lissajous",
            "area_wavy",
            "bowl_surface",
            "coaching_force",
            "coaching_gesture",
            "cylinder_surface",
            "coaching_obstacle",
            "flat_acquire",
            "sinusoidal_force",
            "sinusoidal_surface",
            "tempo_follow",
            "steep_tilt",
            "tilted_compare",
            "tilted_velocity_resolved",
            "wavy_surface",
        ]
    )


def test_run_writes_metrics_series_and_figures(tmp_path: Path) -> None:
    out = wiping("run", "sinusoidal_force", "--set", "task.periods=2", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert "direct" in out.stdout  # the metrics table
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["scenario"] == "sinusoidal_force"
    assert m["config"]["task"]["periods"] == 2
    run = m["runs"]["direct"]
    assert run["method"] == "direct"
    assert run["status"] == "ok"
    assert run["reason"] is None
    assert len(run["force_rms_per_period"]) == 2
    for key in ("hysteresis", "contact_fraction", "periods_to_1N"):
        assert key in run
    series = np.load(tmp_path / "direct.npz")
    for key in ("t", "phase", "period", "tool_pos", "target", "force_meas", "force_true"):
        assert key in series
    assert series["t"].shape[0] == 2 * 500
    assert series["weights"].shape == (3, 3, 25)  # start of adaptation + end of each period
    assert list(series["weights_period"]) == [0, 1, 2]
    assert (tmp_path / "direct_height_force.png").stat().st_size > 10_000
    assert (tmp_path / "direct_force_reference.png").exists()


def test_set_reaches_the_documented_keys(tmp_path: Path) -> None:
    sets = [
        "robot=lwr4",
        "surface.tilt_deg=3",
        "force.target_n=8",
        "task.period_s=2.5",
        "task.stroke_m=0.1",
        "task.periods=1",
        "sensor.noise_std_n=0.1",
        "seed=3",
    ]
    args = ["run", "tilted_velocity_resolved", "--out", str(tmp_path), "--quiet", "--no-figures"]
    for s in sets:
        args += ["--set", s]
    out = wiping(*args)
    assert out.returncode == 0, out.stderr
    cfg = json.loads((tmp_path / "metrics.json").read_text())["config"]
    assert cfg["robot"] == "lwr4"
    assert cfg["surface"]["tilt_deg"] == 3
    assert cfg["force"]["target_n"] == 8
    assert cfg["task"]["period_s"] == 2.5
    assert cfg["task"]["stroke_m"] == 0.1
    assert cfg["sensor"]["noise_std_n"] == 0.1
    assert cfg["seed"] == 3


def test_same_scenario_and_seed_give_identical_metrics(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        assert wiping("run", "flat_acquire", *SHORT, "--out", str(d)).returncode == 0
    assert (a / "metrics.json").read_bytes() == (b / "metrics.json").read_bytes()


def test_a_diverging_run_is_recorded_and_the_others_complete(tmp_path: Path) -> None:
    """Diff at the top of its gain range hits the 100 N limit in period 1 (measured: 101.8 N at
    t = 0.34 s). (Direct at kl = 1 no longer does since the laws start at P = p̄.) The joint-speed
    stop is off: it would stop the run earlier, with its own status (test_monitor.py); so is the
    tempo governor, which slows the phase enough that the run completes."""
    out = wiping(
        "run",
        "tilted_compare",
        "--set",
        "gains.diff.kl=1.0",
        "--set",
        "control.joint_speed_stop=false",
        "--set",
        "control.speed_governor=false",
        *SHORT,
        "--out",
        str(tmp_path),
    )
    assert out.returncode == 1
    assert "diverged" in out.stderr
    runs = json.loads((tmp_path / "metrics.json").read_text())["runs"]
    assert runs["diff"]["status"] == "diverged"
    assert runs["diff"]["reason"]
    assert runs["velocity_resolved"]["status"] == "ok"
    assert runs["direct"]["status"] == "ok"
    kept = np.load(tmp_path / "diff.npz")
    assert 0 < kept["t"].shape[0] < 2 * 500  # the data until it stopped


def one_line_error(out: subprocess.CompletedProcess[str]) -> str:
    assert out.returncode == 2, (out.stdout, out.stderr)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert "Traceback" not in out.stderr
    return lines[0]


def test_unknown_scenario_lists_the_available_ones() -> None:
    line = one_line_error(wiping("run", "flat_aquire"))
    assert "unknown scenario 'flat_aquire'" in line
    assert "flat_acquire" in line and "tilted_compare" in line


def test_malformed_toml_names_file_and_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[task]\nperiods = = 3\n')
    line = one_line_error(wiping("run", str(bad)))
    assert f"{bad}:3:" in line
    assert "invalid TOML" in line


def test_unknown_key_names_the_closest_valid_key(tmp_path: Path) -> None:
    line = one_line_error(wiping("run", "flat_acquire", "--set", "surface.tilt_dg=3"))
    assert "unknown key 'surface.tilt_dg' in --set; did you mean 'surface.tilt_deg'?" in line
    bad = tmp_path / "typo.toml"
    bad.write_text("[force]\ntarget_nn = 5\n")
    line = one_line_error(wiping("run", str(bad)))
    assert "unknown key 'force.target_nn'; did you mean 'force.target_n'?" in line


def test_wrong_type_and_out_of_range_name_key_and_range() -> None:
    line = one_line_error(wiping("run", "flat_acquire", "--set", "force.target_n=abc"))
    assert "force.target_n must be a number, got 'abc'" in line
    line = one_line_error(wiping("run", "flat_acquire", "--set", "surface.tilt_deg=50"))
    assert "surface.tilt_deg must be in [0, 25], got 50" in line
    line = one_line_error(wiping("run", "flat_acquire", "--set", "robot=ur5"))
    assert "robot must be one of 'iiwa14', 'lwr4', 'panda', got 'ur5'" in line
    line = one_line_error(wiping("run", "flat_acquire", "--set", "task.periods=0"))
    assert "task.periods must be in [1, 10000], got 0" in line


def test_robot_without_its_optional_extra_exits_2(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """robot=panda without example-robot-data (simulated): one line naming the extra, exit 2."""
    import importlib.metadata

    def missing(name: str) -> importlib.metadata.Distribution:
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "distribution", missing)
    code = cli.main(
        ["run", "tilted_compare", "--set", "robot=panda", *SHORT, "--out", str(tmp_path)]
    )
    assert code == 2
    err = capsys.readouterr().err
    assert err == (
        "wiping: error: robot 'panda' needs the optional extra 'robots': "
        "pip install -e '.[robots]'\n"
    )
    assert not (tmp_path / "metrics.json").exists()


def test_interrupted_run_leaves_no_metrics_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import wiping.app.experiment as experiment

    out = tmp_path / "out"
    out.mkdir()
    old = out / "metrics.json"
    old.write_text('{"old": true}\n')

    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(experiment, "run_method", interrupted)
    code = cli.main(["run", "flat_acquire", *SHORT, "--out", str(out)])
    assert code == 130
    assert old.read_text() == '{"old": true}\n'
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging folder left


def test_video_renders_a_run_to_mp4(tmp_path: Path) -> None:
    av = pytest.importorskip("av")
    video = tmp_path / "run.mp4"
    args = ["run", "sinusoidal_force", "--set", "task.periods=1", "--quiet", "--no-figures"]
    out = wiping(*args, "--out", str(tmp_path), "--video", str(video))
    assert out.returncode == 0, out.stderr
    with av.open(str(video)) as container:
        stream = container.streams.video[0]
        assert stream.codec_context.name == "h264"
        frames = sum(1 for _ in container.decode(stream))
    assert frames == pytest.approx(2.0 * 30, abs=2)  # the recorded period, at 30 frames/s


def test_an_output_directory_that_cannot_be_made_is_one_line(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    line = one_line_error(wiping("run", "flat_acquire", *SHORT, "--out", str(blocker / "x")))
    assert str(blocker) in line


def test_task_rate_must_divide_the_physics_rate() -> None:
    line = one_line_error(wiping("run", "flat_acquire", "--set", "control.task_hz=300"))
    assert "control.task_hz must divide physics_hz (1000) into a whole number" in line


def test_camera_scenario_without_offscreen_gl_fails_in_one_line_before_running(
    tmp_path: Path,
) -> None:
    """A broken GL backend (MUJOCO_GL=disable: none at all): the camera scenario says what to
    install, exit 2, and writes nothing; with the oracle the same scenario runs."""
    import os

    env = {**os.environ, "MUJOCO_GL": "disable"}
    out_dir = tmp_path / "out"
    args = [sys.executable, "-m", "wiping", "run", "coaching_gesture", "--out", str(out_dir)]
    bad = subprocess.run(args, capture_output=True, text=True, cwd=ROOT, env=env, timeout=600)
    assert bad.returncode == 2, bad
    lines = bad.stderr.strip().splitlines()
    assert len(lines) == 1, bad.stderr
    assert lines[0].startswith(
        "wiping: error: coaching.perception = 'camera' needs offscreen OpenGL "
        "(MUJOCO_GL='disable'): install Mesa's EGL (apt-get install libegl1 libgl1-mesa-dri)"
    ), lines[0]
    assert not out_dir.exists()
    oracle = ["--set", "coaching.perception=oracle", *SHORT]
    ok = subprocess.run(
        [*args, *oracle], capture_output=True, text=True, cwd=ROOT, env=env, timeout=600
    )
    assert ok.returncode == 0, ok.stderr
    assert json.loads((out_dir / "metrics.json").read_text())["runs"]["diff"]["status"] == "ok"


def test_camera_scenario_runs_headless_without_mujoco_gl_set(tmp_path: Path) -> None:
    """The command picks EGL itself before MuJoCo is imported (nothing in the environment)."""
    import os

    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")
    }
    args = [sys.executable, "-m", "wiping", "run", "coaching_gesture", "--out", str(tmp_path)]
    out = subprocess.run(
        [*args, "--set", "task.periods=1", "--quiet", "--no-figures"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=600,
    )
    assert out.returncode == 0, out.stderr
    run = json.loads((tmp_path / "metrics.json").read_text())["runs"]["diff"]
    assert run["camera_frames"] == 60


# ------------------------------------------------------------ checked before anything runs


def nothing_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make any run (or sweep job) fail the test: the error must come before it."""
    import wiping.app.experiment as experiment
    import wiping.envelope.sweep as sweep

    def must_not_run(*args: object, **kwargs: object) -> None:
        raise AssertionError("a run started")

    monkeypatch.setattr(experiment, "run_method", must_not_run)
    monkeypatch.setattr(sweep, "sweep", must_not_run)


def main_error(args: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    """``cli.main(args)`` in this process: exit 2 and one line on stderr, returned."""
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err.rstrip("\n")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--workers", "0"], "wiping: error: --workers must be in [1, 64], got 0"),
        (["--periods", "5"], "wiping: error: --periods must be in [14, 10000], got 5"),
        (["--periods", "13"], "wiping: error: --periods must be in [14, 10000], got 13"),
    ],
)
def test_sweep_options_are_checked_before_any_job(
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    args: list[str],
    message: str,
) -> None:
    nothing_runs(monkeypatch)
    assert main_error(["sweep", *args, "--out", str(tmp_path / "s")], capsys) == message
    assert list(tmp_path.iterdir()) == []


def test_sweep_out_that_cannot_be_written_is_found_before_any_job(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    nothing_runs(monkeypatch)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    line = main_error(["sweep", "--out", str(blocker / "s")], capsys)
    assert line == f"wiping: error: --out {blocker / 's'}: {blocker} is not a folder"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["run", "x", "--rerun", "bogus"],
            "wiping: error: argument --rerun: invalid choice: 'bogus' (choose from 'save', "
            "'spawn', 'serve') (see 'wiping run --help')",
        ),
        (
            ["run", "flat_acquire", "--set"],
            "wiping: error: argument --set: expected one argument (see 'wiping run --help')",
        ),
        (
            ["run"],
            "wiping: error: the following arguments are required: scenario "
            "(see 'wiping run --help')",
        ),
        (
            ["bogus"],
            "wiping: error: argument command: invalid choice: 'bogus' (choose from 'list', "
            "'run', 'envelope', 'sweep', 'bench') (see 'wiping --help')",
        ),
        (
            ["bench", "--only", "xyz"],
            "wiping: error: argument --only: invalid choice: 'xyz' (choose from 'cell', 'dmp', "
            "'runner', 'envelope', 'perception', 'env', 'coverage', 'instructions') "
            "(see 'wiping bench --help')",
        ),
        (
            ["run", "flat_acquire", "--frobnicate"],
            "wiping: error: unrecognized arguments: --frobnicate (see 'wiping --help')",
        ),
        ([], "wiping: error: the following arguments are required: command (see 'wiping --help')"),
        (
            ["sweep", "--workers", "two"],
            "wiping: error: argument --workers: invalid int value: 'two' "
            "(see 'wiping sweep --help')",
        ),
        (
            ["run", "flat_acquire", "--out", ""],
            "wiping: error: argument --out: must name a folder, got '' (see 'wiping run --help')",
        ),
    ],
)
def test_command_line_errors_are_one_line(args: list[str], message: str) -> None:
    out = wiping(*args)
    assert one_line_error(out) == message


def test_help_still_works() -> None:
    for args in (["--help"], ["run", "--help"]):
        out = wiping(*args)
        assert out.returncode == 0 and out.stderr == ""
        assert out.stdout.startswith("usage: wiping") and out.stdout.count("\n") > 5


@pytest.mark.parametrize("name", ["../../escaped", "/an/absolute/path", ""])
def test_a_name_that_would_leave_out_is_refused(tmp_path: Path, name: str) -> None:
    line = one_line_error(wiping("run", "flat_acquire", "--set", f"name={name}", cwd=tmp_path))
    assert line == (
        "wiping: error: name must be 1 to 100 letters, digits, '_', '.' or '-', starting with a "
        f"letter or a digit (it names the output folder), got {name!r}"
    )
    assert list(tmp_path.iterdir()) == []


def test_a_read_only_out_is_found_before_the_run(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    nothing_runs(monkeypatch)
    out = tmp_path / "out"
    out.mkdir()
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: real(p, mode) and Path(p) != out)
    line = main_error(["run", "flat_acquire", "--out", str(out)], capsys)
    assert line == f"wiping: error: --out {out}: not writable (permission denied)"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_really_read_only_out_is_found_before_the_run(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    out.chmod(0o555)
    try:
        line = one_line_error(wiping("run", "flat_acquire", *SHORT, "--out", str(out)))
    finally:
        out.chmod(0o755)
    assert line == f"wiping: error: --out {out}: not writable (permission denied)"


def test_an_out_with_other_files_is_refused(tmp_path: Path) -> None:
    (tmp_path / "README.md").write_text("mine")
    line = one_line_error(wiping("run", "flat_acquire", *SHORT, "--out", str(tmp_path)))
    assert line == (
        f"wiping: error: --out {tmp_path}: holds 'README.md', which is not a wiping output; "
        "choose a new or empty folder (the whole folder is replaced by the new outputs)"
    )


@pytest.mark.parametrize(
    ("video", "message"),
    [
        ("x.avi", "--video must be a file name ending in .mp4, got '{d}/x.avi'"),
        (
            "a" * 300 + ".mp4",
            "--video {d}/" + "a" * 300 + ".mp4: file name too long (304 bytes; at most 255 here)",
        ),
        ("folder.mp4", "--video {d}/folder.mp4: is a folder, not a file"),
        ("file/x.mp4", "--video {d}/file/x.mp4: {d}/file is not a folder"),
        ("ro/x.mp4", "--video {d}/ro/x.mp4: permission denied in {d}/ro"),
    ],
)
def test_video_path_errors_name_the_path_before_the_run(
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    video: str,
    message: str,
) -> None:
    nothing_runs(monkeypatch)
    (tmp_path / "folder.mp4").mkdir()
    (tmp_path / "file").write_text("x")
    (tmp_path / "ro").mkdir()
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, m: real(p, m) and Path(p) != tmp_path / "ro")
    args = ["run", "flat_acquire", "--out", str(tmp_path / "out"), "--video", f"{tmp_path}/{video}"]
    assert main_error(args, capsys) == "wiping: error: " + message.format(d=tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "folder.mp4", "ro"]


def test_list_skips_a_folder_named_like_a_scenario(tmp_path: Path) -> None:
    (tmp_path / "real.toml").write_text('description = "a real one"\n')
    (tmp_path / "folder.toml").mkdir()
    out = subprocess.run(
        [sys.executable, "-m", "wiping", "list"],
        capture_output=True, text=True, cwd=ROOT, timeout=60,
        env={**os.environ, "WIPING_SCENARIOS": str(tmp_path)},
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["real", "a", "real", "one"]


def test_odd_scenario_files_are_one_line() -> None:
    line = one_line_error(wiping("run", "/dev/zero"))
    assert (
        line
        == "wiping: error: /dev/zero: not read: larger than 1 MB, too large for a scenario file"
    )
    line = one_line_error(wiping("run", "flat_acquire", "--set", "task.periods=2.0"))
    assert line == "wiping: error: task.periods must be an integer, got 2.0"


def test_tempo_follow_writes_the_tempo_figure_and_metrics(tmp_path: Path) -> None:
    out = wiping(
        "run",
        "tempo_follow",
        "--set",
        "task.periods=1",
        "--set",
        "task.demo_periods=2",
        "--quiet",
        "--out",
        str(tmp_path),
    )
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "diff_tempo.png").stat().st_size > 10_000
    run = json.loads((tmp_path / "metrics.json").read_text())["runs"]["diff"]
    assert len(run["omega_error_pct_per_demo_period"]) == 2
    assert len(run["shape_error_m_per_period"]) == 1
    series = np.load(tmp_path / "diff.npz")
    assert series["omega"][0] == pytest.approx(3.14159265)  # the told period, not the shown one


def test_a_bad_oscillator_gain_is_one_line_and_exit_2() -> None:
    out = wiping("run", "tempo_follow", "--set", "dmp.afo.coupling=600", "--quiet")
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        "wiping: error: dmp.afo.coupling must be < 2 · control.task_hz − (dmp.afo.n_harmonics + 1)"
        " · dmp.afo.learning_rate = 495 (above it the oscillator's Euler step overshoots and "
        "cannot converge at the task rate), got 600"
    ]


@pytest.mark.parametrize(
    ("sets", "message"),
    [
        (["surface.tilt_deg=30"], "wiping: error: surface.tilt_deg must be in [0, 25], got 30"),
        (
            ["surface.radius_m=0.2"],
            "wiping: error: surface.radius_m must be in [0.2839, 2] for a cylinder with "
            "task.stroke_m = 0.12 and tool.pad_radius_m = 0.025 (the normal within 25° of "
            "vertical over the stroke, the radius at least twice the pad's), got 0.2",
        ),
        (
            ["task.stroke_m=0.01", "surface.radius_m=0.04"],
            "wiping: error: surface.radius_m must be in [0.05, 2] for a cylinder with "
            "task.stroke_m = 0.01 and tool.pad_radius_m = 0.025 (the normal within 25° of "
            "vertical over the stroke, the radius at least twice the pad's), got 0.04",
        ),
    ],
)
def test_steep_or_small_curved_tables_exit_2_naming_key_and_range(
    sets: list[str], message: str
) -> None:
    """Bad input of surface-normal following: a tilt above 25°, a radius too small for the
    stroke or the pad (cylinder_surface)."""
    args = [a for s in sets for a in ("--set", s)]
    scenario = "steep_tilt" if sets[0].startswith("surface.tilt") else "cylinder_surface"
    assert one_line_error(wiping("run", scenario, *args)) == message


@pytest.mark.parametrize(
    ("sets", "message"),
    [
        (
            ["surface.amplitude_m=0.012"],
            "wiping: error: surface.amplitude_m must be in (0, 0.0118744] for wavelength_m = 0.16 "
            "(the steepest slope 2π amplitude_m / wavelength_m within tan 25°), got 0.012",
        ),
        (
            ["surface.wavelength_m=0.05", "surface.amplitude_m=0.0035"],
            "wiping: error: surface.amplitude_m must be in (0, 0.001267] for surface.wavelength_m "
            "= 0.05 and tool.pad_radius_m = 0.025 (the hollows' radius of curvature 1 / "
            "(amplitude_m (2π / wavelength_m)²) at least twice the pad's, so that the pad keeps "
            "contact), got 0.0035",
        ),
    ],
)
def test_too_steep_a_wave_exits_2_naming_key_and_range(sets: list[str], message: str) -> None:
    args = [a for s in sets for a in ("--set", s)]
    assert one_line_error(wiping("run", "wavy_surface", *args)) == message


def test_version_prints_the_package_version(capsys: pytest.CaptureFixture[str]) -> None:
    import wiping

    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out == f"wiping {wiping.__version__}\n"
    assert wiping.__version__ == "0.2.0"


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
def test_a_video_in_a_folder_that_takes_no_files_fails_before_anything_is_written(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """/proc passes a permission check (as root, too) but takes no new file: found by trying."""
    nothing_runs(monkeypatch)
    out = tmp_path / "out"
    args = ["run", "tilted_compare", "--out", str(out), "--video", "/proc/x.mp4"]
    assert main_error(args, capsys) == (
        "wiping: error: --video /proc/x_velocity_resolved.mp4: cannot write in /proc: "
        "No such file or directory"
    )
    assert list(tmp_path.iterdir()) == []
    assert not list(Path("/proc").glob(".wiping-probe-*"))
