"""The benchmark modules behind ``wiping bench`` run and report their figures (no timing is
asserted: the figures depend on the machine's load; the README has the measured ones)."""

from __future__ import annotations

import math

from wiping.benchmarks import AREAS

from helpers import needs_gl


def test_every_area_is_listed() -> None:
    assert AREAS == ("cell", "dmp", "runner", "envelope", "perception")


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
