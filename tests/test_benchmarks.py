"""The benchmark modules behind ``wiping bench`` run and report their figures (no timing is
asserted: the figures depend on the machine's load; ``docs/performance.md`` has the measured
ones)."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest

from wiping import cli
from wiping.benchmarks import AREAS

from helpers import needs_gl


def test_every_area_is_listed() -> None:
    assert AREAS == (
        "cell", "dmp", "runner", "envelope", "perception", "env", "coverage", "instructions"
    )  # fmt: skip


@pytest.mark.slow
def test_instruction_counts_of_a_tick_and_its_physics() -> None:
    """callgrind counts (valgrind, installed by .ci/run): one period's ticks of tilted_compare."""
    from wiping.benchmarks import instructions

    if any(shutil.which(p) is None for p in instructions.PROGRAMS):
        pytest.skip("needs valgrind and callgrind_annotate (apt-get install valgrind)")

    out = instructions.run(short_periods=1, long_periods=2)
    assert 2e5 < out["runner_instructions_per_tick"] < 1e7
    assert 0.0 < out["runner_physics_instructions_per_tick"] < out["runner_instructions_per_tick"]
    assert 0.0 < out["runner_physics_share"] < 1.0


@pytest.mark.parametrize("periods", [(2, 2), (0, 3), (3, 1)])
def test_the_instruction_benchmark_needs_fewer_short_than_long_periods(
    periods: tuple[int, int],
) -> None:
    from wiping.benchmarks import instructions
    from wiping.errors import ConfigError

    with pytest.raises(ConfigError) as err:
        instructions.run(*periods)
    assert str(err.value) == (
        "short_periods and long_periods must be integers with 1 <= short < long, got "
        f"{periods[0]} and {periods[1]}"
    )


def test_the_instruction_benchmark_without_valgrind_is_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))  # an empty folder: no valgrind on the PATH
    assert cli.main(["bench", "--only", "instructions"]) == 2
    assert capsys.readouterr().err == (
        "wiping: error: bench --only instructions needs valgrind's callgrind: install it "
        "(apt-get install valgrind)\n"
    )


def test_coverage_benchmark_reports_the_dirt_updates_share() -> None:
    from wiping.benchmarks import coverage

    out = coverage.run(periods=1)
    assert 0.0 < out["coverage_share_of_run"] < 1.0
    assert out["coverage_update_us_per_tick"] > 0.0


@needs_gl
def test_perception_benchmark_reports_the_camera_share() -> None:
    from wiping.benchmarks import perception

    out = perception.run(repeats=1, periods=1)
    for key in (
        "camera_share_of_run",
        "camera_overhead_of_run",
        "camera_frame_ms",
        "camera_render_ms",
        "camera_detect_ms",
        "camera_truth_ms",
        "run_wall_camera_s",
        "run_wall_oracle_s",
    ):
        assert math.isfinite(out[key]), key
    assert 0.0 < out["camera_share_of_run"] < 1.0
    assert out["camera_frames"] == 2 * 30  # one period of 2 s at 30 Hz


def test_runner_length_figures_are_reported_and_sane() -> None:
    """The run-length figures of ``wiping bench --long`` (here 1 and 2 periods of one law, each
    in its own process): every key present, positive and finite, the memory above the series."""
    from wiping.benchmarks import runner

    out = runner.length_figures(short=1, long=2, methods=("diff",))
    assert set(out) == {
        "runner_period_s_1",
        "runner_period_s_2",
        "runner_period_growth",
        "runner_period_cpu_s_1",
        "runner_period_cpu_s_2",
        "runner_period_cpu_growth",
        "runner_peak_rss_mb_2",
        "runner_series_mb_2",
        "runner_npz_mb_2",
    }
    for key, value in out.items():
        assert math.isfinite(value) and value > 0.0, key
    # 2 periods at 250 Hz: 1000 rows of about 50 float64 columns (plus two weight snapshots)
    assert 0.3 < out["runner_series_mb_2"] < 5.0
    assert out["runner_npz_mb_2"] >= 0.9 * out["runner_series_mb_2"]  # uncompressed
    assert out["runner_peak_rss_mb_2"] > 10 * out["runner_series_mb_2"]


def test_cell_benchmark_reports_both_physics_loops() -> None:
    """The cell figures, the compiled loop's and the Python loop's among them (the ratio is a
    figure of the machine, not asserted)."""
    from wiping.benchmarks import cell

    out = cell.run(chunks=2, chunk_ticks=25, burst=25)
    for key in ("mj_step_us", "loop_us", "loop_python_us", "ik_us", "linearize_us"):
        assert math.isfinite(out[key]) and out[key] > 0.0, key
    assert math.isfinite(out["compiled_loop_speedup"]) and out["compiled_loop_speedup"] > 0.0
    assert out["bare_in_contact_fraction"] == 1.0


def test_bench_set_changes_the_runner_scenario_and_needs_only_runner(
    capfd: pytest.CaptureFixture[str],
) -> None:
    """``--set`` reaches the timed runs (a bad key is the scenario's own one-line error) and is
    refused without ``--only runner``."""
    assert cli.main(["bench", "--set", "control.speed_governor=false"]) == 2
    assert capfd.readouterr().err == ("wiping: error: --set needs --only runner, got --only None\n")
    assert cli.main(["bench", "--only", "runner", "--set", "control.nope=1"]) == 2
    assert "control.nope" in capfd.readouterr().err


def test_runner_length_figures_take_the_sets() -> None:
    """``wiping bench --only runner --long --set tool.pad=sphere``: the child runs take the keys
    (the flat pad's runs, the default, record its element forces: more series bytes than the
    sphere's)."""
    from wiping.benchmarks import runner

    sphere = runner.measure_length(1, ("diff",), ("tool.pad=sphere",))
    flat = runner.measure_length(1, ("diff",))
    assert flat["series_mb"] > 1.1 * sphere["series_mb"]
    out = runner.length_figures(short=1, long=2, methods=("diff",), sets=("tool.pad=sphere",))
    # two sphere periods hold about twice one sphere period's bytes; two flat periods (what a
    # child that dropped the keys would run) about twice the flat pad's, a tenth more or more
    assert 1.8 * sphere["series_mb"] < out["runner_series_mb_2"] < 1.8 * flat["series_mb"]


def _script(name: str) -> object:
    """A script of the repository's ``benchmarks/`` folder, loaded as a module."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"wiping_bench_{name}", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_runner_breakdown_nests_its_stages_and_puts_the_methods_back() -> None:
    """The stages of one run's ticks nest as the data flow does (a stage's time is within the
    one that calls it), and the timed methods are the package's own again afterwards."""
    from wiping.runner.loop import ClosedLoop

    mod = _script("runner_breakdown")
    before = ClosedLoop.tick
    out = mod.breakdown("flat_acquire", periods=1)  # type: ignore[attr-defined]
    assert ClosedLoop.tick is before
    assert out["run"] == "velocity_resolved"  # flat_acquire's one run
    st = out["stages_us"]
    assert out["status"] == "ok" and out["recorded_ticks"] > 0
    assert st["tick"] >= st["act"] + st["sense"] + st["laws + DMP update"] + st["record"]
    assert st["tick"] >= st["DMP update"] > 0.0  # demonstration ticks update outside the laws
    assert st["act"] >= st["DMP step"] > 0.0
    assert out["run_us_per_tick"] >= st["tick"]
    assert out["tick_us_per_physics_step"] == pytest.approx(st["tick"] / 4, abs=0.01)


def test_runner_breakdown_names_the_methods_a_scenario_has() -> None:
    mod = _script("runner_breakdown")
    with pytest.raises(SystemExit, match=r"--method must be one of flat_acquire's: .*got 'nope'"):
        mod.breakdown("flat_acquire", method="nope", periods=1)  # type: ignore[attr-defined]
