"""A run that goes unstable stops with a recorded reason on the run's own clock; numeric overflows
inside a run are divergences too, and no warning reaches the console."""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest

import wiping
from wiping import cli
from wiping.adaptation.base import LawStep, Observation
from wiping.adaptation.direct import Direct
from wiping.app.experiment import run_method

AT = re.compile(r" at t = (\d+\.\d{3}) s$")


def test_divergence_reason_gives_the_time_within_the_recorded_series() -> None:
    # Diff at the top of its gain range hits the 100 N limit in period 1 (Direct at kl = 1 no
    # longer does since the laws start at P = p̄)
    sc = wiping.load_scenario("tilted_compare", ["task.periods=2", "gains.diff.kl=1.0"])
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
