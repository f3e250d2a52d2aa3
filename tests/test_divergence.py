"""A run that goes unstable stops with a recorded reason on the run's own clock; numeric overflows
inside a run are divergences too, and no warning reaches the console."""

from __future__ import annotations

import json
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

import wiping
from wiping import cli
from wiping.adaptation.base import LawStep, Observation
from wiping.adaptation.direct import Direct
from wiping.app.experiment import ScenarioResult, run_method

AT = re.compile(r" at t = (\d+\.\d{3}) s$")


def test_divergence_reason_gives_the_time_within_the_recorded_series() -> None:
    # Diff at the top of its gain range hits the 100 N limit in period 1 (Direct at kl = 1 no
    # longer does since the laws start at P = p̄); the joint-speed stop, on by default, would
    # stop its violent first motion even earlier (test_monitor.py), and the tempo governor slows
    # the phase enough that it completes (joint speed peak 1.31)
    sets = ["task.periods=2", "gains.diff.kl=1.0", "control.joint_speed_stop=false"]
    sets.append("control.speed_governor=false")
    sc = wiping.load_scenario("tilted_compare", sets)
    r = run_method(sc, "diff")
    assert r.status == "diverged"
    assert r.reason is not None and r.reason.startswith("measured contact force ")
    m = AT.search(r.reason)
    assert m is not None, r.reason
    t, dt = r.series["t"], 1.0 / sc.control.task_hz
    assert 0 < t.size < 2 * 500
    # the tick that diverged is the one after the last recorded
    assert float(m[1]) == pytest.approx(t[-1] + dt, abs=1e-3)
    assert t[0] <= float(m[1]) <= t[-1] + dt


def _overflowing_numpy(self: Direct, obs: Observation) -> LawStep:
    if obs.t < 0.1:
        return LawStep()
    return LawStep(error=float(np.float64(1e308) * 10.0))


def _overflowing_python(self: Direct, obs: Observation) -> LawStep:
    if obs.t < 0.1:
        return LawStep()
    return LawStep(error=math.exp(1e3))


@pytest.mark.parametrize(
    ("step", "reason"),
    [
        (_overflowing_numpy, "floating-point error (overflow encountered in scalar multiply)"),
        (_overflowing_python, "floating-point error (math range error)"),
    ],
)
def test_an_overflow_inside_a_run_is_a_recorded_divergence_without_warnings(
    monkeypatch: pytest.MonkeyPatch, step: object, reason: str
) -> None:
    monkeypatch.setattr(Direct, "step", step)
    sc = wiping.load_scenario("tilted_compare", ["task.periods=1", "methods=['direct']"])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = run_method(sc, "direct")
    assert [str(w.message) for w in caught] == []
    assert r.status == "diverged"
    assert r.reason == f"{reason} at t = 0.100 s"
    assert r.series["t"].size == 25  # 0.1 s at 250 Hz recorded before


def test_the_command_prints_the_divergence_and_no_warning(
    monkeypatch: pytest.MonkeyPatch, capfd: pytest.CaptureFixture[str], tmp_path: object
) -> None:
    monkeypatch.setattr(Direct, "step", _overflowing_numpy)
    args = ["run", "tilted_compare", "--set", "task.periods=1", "--set", "methods=['direct']"]
    code = cli.main([*args, "--quiet", "--no-figures", "--out", str(tmp_path)])
    assert code == 1
    err = capfd.readouterr().err
    assert err == (
        "wiping: run 'direct' diverged: floating-point error (overflow encountered in scalar "
        "multiply) at t = 0.100 s\n"
    )


def test_an_overflow_while_setting_up_is_a_recorded_divergence(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import wiping.runner.run as runner

    real = runner.assemble

    def overflowing(*args: object, **kwargs: object) -> object:
        _ = np.float64(1e308) * 10.0  # the overflow is the point
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(runner, "assemble", overflowing)
    sc = wiping.load_scenario("tilted_compare", ["task.periods=1", "methods=['direct']"])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = run_method(sc, "direct")
    assert [str(w.message) for w in caught] == []
    assert (r.status, r.reason) == (
        "diverged",
        "floating-point error (overflow encountered in scalar multiply) during the set-up",
    )
    assert r.series["t"].size == 0


def test_mujoco_warnings_are_a_divergence_not_console_output(
    monkeypatch: pytest.MonkeyPatch, capfd: pytest.CaptureFixture[str], tmp_path: object
) -> None:
    from wiping.cell import WipingCell

    real = WipingCell.apply_tool_force
    monkeypatch.setattr(WipingCell, "apply_tool_force", lambda self, f: real(self, f * 1e300))
    monkeypatch.chdir(tmp_path)  # MuJoCo's default handler would write MUJOCO_LOG.TXT here
    sets = ["task.periods=1", "coaching.pushes=[{period = 1, peak_n = 12.0}]"]
    sc = wiping.load_scenario("coaching_force", sets)
    capfd.readouterr()
    r = run_method(sc, "diff")
    assert r.status == "diverged"
    assert r.reason is not None and r.reason.startswith("MuJoCo warning mjWARN_BAD"), r.reason
    assert capfd.readouterr() == ("", "")
    assert list(tmp_path.iterdir()) == []  # type: ignore[attr-defined]


FAST = ["task.periods=2", "methods=['diff']", "control.speed_governor=false"]
"""``cylinder_surface`` at its T = 2 s without the tempo governor: following the curved table takes
the iiwa 14's elbow past its rated 75 deg/s at the first period's start (1.13 times its rating
over the run, 1.16 with the sphere pad; with the governor it stays within, test_governor.py)."""


def test_the_joint_speed_monitor_stops_a_run_and_keeps_its_series(tmp_path: Path) -> None:
    sc = wiping.load_scenario("cylinder_surface", FAST)
    r = run_method(sc, "diff")
    assert r.status == "joint_speed_limit"
    assert r.reason == (
        "joint 4 at 75.7 deg/s exceeds its rated 75 deg/s for 6 ms (control.joint_speed_stop) "
        "at t = 0.108 s"
    )
    assert r.series["t"].size == 27  # the ticks before the one that stopped, 0.004 s each
    for key in ("tool_pos", "force_true", "joint_speed_ratio", "torque_saturated", "t"):
        assert np.isfinite(r.series[key]).all(), key
    assert r.series["joint_speed_ratio"][-1] > 1.0  # the last recorded tick was already over
    written = wiping.write_outputs(ScenarioResult(sc, {"diff": r}), tmp_path, figures=False)
    assert tmp_path / "diff.npz" in written
    assert np.load(tmp_path / "diff.npz")["t"].size == 27
    summary = json.loads((tmp_path / "metrics.json").read_text())["runs"]["diff"]
    assert (summary["status"], summary["reason"]) == (r.status, r.reason)


def test_the_command_exits_1_on_the_joint_speed_limit(
    capfd: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    args = ["run", "cylinder_surface", *(x for s in FAST for x in ("--set", s))]
    code = cli.main([*args, "--no-figures", "--out", str(tmp_path)])
    assert code == 1
    out, err = capfd.readouterr()
    assert "diff                 joint_speed_limit " in out  # the summary table's status column
    assert err == (
        "wiping: run 'diff' was stopped at the joint-speed limit: joint 4 at 75.7 deg/s exceeds "
        "its rated 75 deg/s for 6 ms (control.joint_speed_stop) at t = 0.108 s\n"
    )
    assert (tmp_path / "diff.npz").is_file()


def test_with_the_monitor_off_the_same_run_completes_over_the_ratings() -> None:
    sc = wiping.load_scenario("cylinder_surface", [*FAST, "control.joint_speed_stop=false"])
    r = run_method(sc, "diff")
    assert (r.status, r.reason) == ("ok", None)
    assert max(r.metrics["joint_speed_peak_per_period"]) > 1.05  # 1.13 in its 2nd period


def test_torque_saturation_is_none_on_a_quiet_run() -> None:
    sc = wiping.load_scenario("tilted_compare", ["task.periods=1", "methods=['diff']"])
    r = run_method(sc, "diff")
    assert r.status == "ok"
    assert r.metrics["torque_saturation_fraction"] == 0.0
    assert r.series["torque_saturated"].shape == r.series["t"].shape
