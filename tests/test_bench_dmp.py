"""Smoke test of the DMP benchmark's tick with the tilt DOFs (no timing assertion: the shared
machine's load decides the figures; ``wiping bench --only dmp`` reports them)."""

from __future__ import annotations

from wiping.benchmarks import dmp


def test_tick_reports_both_dmps_and_their_ratio() -> None:
    out = dmp._tick(batch=5, repeats=3, warmup=5)
    assert set(out) == {
        "dmp_step_3dof_update_us",
        "dmp_step_5dof_us",
        "dmp_step_3dof_update_us_min",
        "dmp_step_5dof_us_min",
        "dmp_5dof_over_3dof",
    }
    assert (
        out["dmp_5dof_over_3dof"]
        == out["dmp_step_5dof_us_min"] / out["dmp_step_3dof_update_us_min"]
    )
    assert all(v > 0 for v in out.values())
