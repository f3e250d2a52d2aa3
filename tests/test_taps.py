"""Run taps: a real run recorded to Rerun and read back; the viewer without a display."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from wiping import WipingError, cli
from wiping.app.taps import ViewerTap

ROOT = Path(__file__).resolve().parents[1]


def test_rerun_save_records_the_cell_the_path_and_the_plots(tmp_path: Path) -> None:
    code = cli.main(
        [
            "run",
            "coaching_force",
            "--set",
            "task.periods=2",
            "--rerun",
            "save",
            "--out",
            str(tmp_path),
            "--quiet",
            "--no-figures",
        ]
    )
    assert code == 0
    rrd = tmp_path / "diff.rrd"
    chunks = list(RrdReader(rrd).stream().to_chunks())
    static = {c.entity_path for c in chunks if c.is_static}
    rows: dict[str, int] = {}
    for c in chunks:
        if not c.is_static:
            rows[c.entity_path] = rows.get(c.entity_path, 0) + c.num_rows
    # geometry of robot, tool and table, and per-step poses of the moving bodies
    for body in ("link1", "link7", "tool", "sponge"):
        assert any(p.startswith(f"/world/bodies/{body}/") for p in static), body
        assert rows.get(f"/world/bodies/{body}", 0) > 100, body
    assert any(p.startswith("/world/bodies/table/") for p in static)
    # the contact force arrow at the display rate, the DMP path per period
    assert rows["/world/contact_force"] > 100
    assert "/world/dmp_path/period_1" in static | set(rows)
    # the plotted series, at the task rate (2 periods x 500 samples)
    for series in ("force/measured", "force/reference", "force/true", "error", "tool_height"):
        assert rows[f"/plots/{series}"] == 1000, series
    assert rows["/plots/tutor_force"] == 1000
    # the DMP's Ω and the person's, one row a tick
    assert rows["/plots/omega/estimate"] == rows["/plots/omega/true"] == 1000


def test_viewer_without_display_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(WipingError, match=r"^--viewer needs a display"):
        ViewerTap()


def test_viewer_cli_exits_cleanly_without_display(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert cli.main(["run", "coaching_force", "--viewer", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "--viewer needs a display" in err[0]


@pytest.mark.skipif(
    shutil.which("xvfb-run") is None, reason="needs Xvfb (Debian's xvfb) for a display"
)
@pytest.mark.parametrize("scenario", ["coaching_force", "coaching_gesture"])
def test_viewer_runs_on_a_virtual_display(tmp_path: Path, scenario: str) -> None:
    """The passive viewer opens on Xvfb, the run is paced to real time and completes, and the
    process exits cleanly (with the camera's EGL context too: the viewer's render thread is
    joined before GLFW terminates at exit, which crashed the process when it was not)."""
    out = subprocess.run(
        ["xvfb-run", "-a", "-s", "-screen 0 1280x720x24", sys.executable, "-m", "wiping", "run",
         scenario, "--viewer", "--set", "task.periods=1", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=600, cwd=ROOT,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "diff" in out.stdout
    assert (tmp_path / "metrics.json").exists()
    assert (tmp_path / "diff_coaching_path.png").exists()


def test_rerun_save_of_a_camera_run_has_every_camera_frame(tmp_path: Path) -> None:
    """Gesture coaching seen by the camera: one image (with its detection boxes) per camera
    frame, the first one exposed before the recorder opens included; the marker-tracking figure."""
    code = cli.main(
        [
            "run",
            "coaching_gesture",
            "--set",
            "task.periods=3",
            "--rerun",
            "save",
            "--out",
            str(tmp_path),
            "--quiet",
        ]
    )
    assert code == 0
    rows: dict[str, int] = {}
    for c in RrdReader(tmp_path / "diff.rrd").stream().to_chunks():
        if not c.is_static:
            rows[c.entity_path] = rows.get(c.entity_path, 0) + c.num_rows
    frames = 3 * 2 * 30  # 3 periods of 2 s at 30 Hz
    assert rows["/camera/image"] == frames
    assert rows["/camera/image/detections"] == frames
    assert rows["/world/markers"] == frames
    assert (tmp_path / "diff_marker_tracking.png").stat().st_size > 10_000
