"""``wiping envelope``: the file's checks, the design, the claims, the Dask engine (local and an
external scheduler on 127.0.0.1), resuming from the cache, and a worker that dies."""

from __future__ import annotations

import csv
import functools
import io
import json
import os
import signal
import socket
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import cloudpickle
import pytest

from wiping import ConfigError
from wiping.adaptation import DiffGains, DirectGains
from wiping.config.scenario import Scenario
from wiping.envelope import envelope_jobs, load_envelope, run_envelope
from wiping.envelope.claims import CLAIMS, Outcome, judge
from wiping.envelope.engine import Cache, Engine, Job, job_digest

ROOT = Path(__file__).resolve().parents[1]
TINY = """
name = "tiny"
scenario = "tilted_compare"
periods = 3
[factors]
surface.tilt_deg = [5.0, 0.0]
"""
"""Two conditions (the nominal 5° tilt and a flat table), three methods, three periods."""


def wiping(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "wiping", *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
        env={**os.environ, **(env or {})},
    )


def one_line_error(out: subprocess.CompletedProcess[str]) -> str:
    assert out.returncode == 2, (out.stdout, out.stderr)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert "Traceback" not in out.stderr
    return lines[0]


def envelope_file(tmp_path: Path, text: str = TINY, name: str = "tiny.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def without_wall_time(text: str) -> list[list[str]]:
    rows = list(csv.reader(io.StringIO(text)))
    i = rows[0].index("wall_s")
    return [r[:i] + r[i + 1 :] for r in rows]


# --- the file -------------------------------------------------------------------------------


def test_default_envelope_is_one_factor_at_a_time_plus_corners() -> None:
    env = load_envelope("default")
    keys = dict(env.factors)
    assert keys["robot"] == ("iiwa14", "lwr4")
    assert keys["task.period_s"] == (1.5, 2.0, 3.0)
    assert set(keys) == {
        "robot",
        "surface.tilt_deg",
        "force.target_n",
        "task.period_s",
        "sensor.noise_std_n",
        "tool.k_env_n_per_m",
        "tool.friction",
    }
    kinds = [c.kind for c in env.conditions]
    assert kinds[0] == "nominal" and kinds.count("factor") == 13 and "corner" in kinds
    nominal = env.conditions[0]
    assert nominal.values["task.period_s"] == 2.0 and nominal.values["robot"] == "iiwa14"
    for c in env.conditions:
        if c.kind == "factor":  # exactly one factor differs from the nominal
            assert sum(c.values[k] != nominal.values[k] for k in keys) == 1, c.name
    assert set(env.hard) <= {c.name for c in env.conditions}
    assert len(envelope_jobs(env)) == 3 * len(env.conditions)


def test_full_factorial_and_periods_override(tmp_path: Path) -> None:
    text = TINY.replace("periods = 3", 'periods = 3\ndesign = "full_factorial"')
    env = load_envelope(envelope_file(tmp_path, text + "force.target_n = [4.0, 6.0]\n"), periods=5)
    assert env.periods == 5
    assert [c.name for c in env.conditions] == [
        "surface.tilt_deg=5,force.target_n=4",
        "surface.tilt_deg=5,force.target_n=6",
        "surface.tilt_deg=0,force.target_n=4",
        "surface.tilt_deg=0,force.target_n=6",
    ]
    assert all(c.scenario.task.periods == 5 for c in env.conditions)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            TINY.replace("surface.tilt_deg", "surface.tilt_dg"),
            "factors: unknown key 'surface.tilt_dg'; did you mean 'surface.tilt_deg'?",
        ),
        (
            TINY.replace("[5.0, 0.0]", "[]"),
            "factor surface.tilt_deg has no levels (give at least one)",
        ),
        (
            TINY.replace("[5.0, 0.0]", "[5.0, 50.0]"),
            "factor surface.tilt_deg, level 50: surface.tilt_deg must be in [0, 25], got 50",
        ),
        (
            TINY.replace("[factors]", "desing = 1\n[factors]"),
            "unknown key 'desing'; did you mean 'design'?",
        ),
        (
            TINY + "[corners.fast]\ntask.period_s = 0.001\n",
            "corners.fast: task.period_s must be in [0.2, 20], got 0.001",
        ),
        (TINY + '[sweep]\nhard = ["fast"]\n', "sweep.hard names no condition 'fast'"),
    ],
)
def test_bad_envelope_files(tmp_path: Path, text: str, message: str) -> None:
    path = envelope_file(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_envelope(path)
    assert str(info.value).startswith(f"{path}: ") or str(info.value).startswith(message)
    assert message in str(info.value)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (("surface.tilt_deg", "surface.tilt_dg"), "unknown key 'surface.tilt_dg'; did you mean"),
        (("[5.0, 0.0]", "[]"), "factor surface.tilt_deg has no levels"),
        (("[5.0, 0.0]", "[5.0, 50.0]"), "surface.tilt_deg must be in [0, 25], got 50"),
    ],
)
def test_cli_bad_file_is_one_line_exit_2_before_any_run(
    tmp_path: Path, edit: tuple[str, str], message: str
) -> None:
    path = envelope_file(tmp_path, TINY.replace(*edit))
    line = one_line_error(wiping("envelope", str(path), "--out", str(tmp_path / "out")))
    assert line.startswith(f"wiping: error: {path}: ")
    assert message in line
    assert not (tmp_path / "out").exists()


def test_cli_unreachable_scheduler_is_one_line_exit_2(tmp_path: Path) -> None:
    port = free_port()
    out = wiping(
        "envelope",
        str(envelope_file(tmp_path)),
        "--out",
        str(tmp_path / "out"),
        "--scheduler",
        f"tcp://127.0.0.1:{port}",
        env={"DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "1s"},
    )
    line = one_line_error(out)
    assert line.startswith(
        f"wiping: error: cannot reach the Dask scheduler at tcp://127.0.0.1:{port}: "
    )
    assert not (tmp_path / "out" / "runs").exists()


def test_cli_unwritable_out_is_one_line_exit_2(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    line = one_line_error(
        wiping("envelope", str(envelope_file(tmp_path)), "--out", str(blocker / "out"))
    )
    assert line == f"wiping: error: --out {blocker / 'out'}: {blocker} is not a folder"


def test_cli_unknown_bundled_envelope() -> None:
    line = one_line_error(wiping("envelope", "nope"))
    assert line == "wiping: error: unknown envelope 'nope'; available: default"


# --- the claims -----------------------------------------------------------------------------


def _outcome(
    vr: list[float], di: list[float], df: list[float], h: tuple[float, float, float]
) -> Outcome:
    runs = {
        m: {"status": "ok", "reason": None, "rms": r, "hysteresis": hh}
        for m, r, hh in zip(("velocity_resolved", "direct", "diff"), (vr, di, df), h, strict=True)
    }
    return Outcome(runs, len(vr))


def test_claims_are_the_acceptance_criteria() -> None:
    k = 60
    good = _outcome(
        [1.1] * k, [4.8] + [0.3] * 19 + [0.09] * 40, [0.4] + [0.08] * 59, (2.4, 0.06, 0.05)
    )
    assert all(v.holds for v in judge(good).values())
    worse = _outcome(
        [1.1] * k,
        [4.8] + [0.3] * 19 + [0.09] * 40,
        [0.4] + [0.08] * 18 + [0.5] * 41,
        (2.4, 0.06, 0.05),
    )
    v = judge(worse)
    assert v["diff_best_at_20"].holds is False
    assert v["diff_best_at_20"].reason == (
        "rms_20 Diff 0.500 >= Direct 0.300 N; rms_20 Diff 0.500 >= 0.5 N"
    )
    assert v["no_growth_diff"].holds is True  # 0.5 <= 0.5 + 0.2
    flat = _outcome([0.06] * k, [0.1] * k, [0.07] * k, (0.04, 0.03, 0.05))
    v = judge(flat)
    assert v["hysteresis_ordering"].reason == ("H Diff 0.050 > Direct 0.030 N; H VR 0.040 <= 1 N")
    assert v["learned_below_feedback"].reason == "rms_60 Direct 0.100 >= VR 0.060 N"
    short = _outcome([1.0] * 3, [1.0] * 3, [1.0] * 3, (2.0, 0.1, 0.1))
    assert judge(short)["diff_best_at_20"].holds is None
    assert list(CLAIMS)[-1] == "hysteresis_ordering"
    diverged = dict(good.runs)
    diverged["direct"] = {**diverged["direct"], "status": "diverged", "reason": "force 120 N"}
    assert judge(Outcome(diverged, k))["diff_best_at_20"].reason == "direct diverged: force 120 N"


# --- the engine -----------------------------------------------------------------------------


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def engine() -> Iterator[Engine]:
    with Engine(workers=2) as eng:
        yield eng


def test_job_digest_is_what_the_run_reads_the_method_and_the_version() -> None:
    sc = Scenario()
    assert job_digest(sc, "diff") == job_digest(Scenario(), "diff")
    assert job_digest(sc, "diff") != job_digest(sc, "direct")
    assert job_digest(sc, "diff") != job_digest(replace(sc, seed=1), "diff")
    assert len(job_digest(sc, "diff")) == 64
    # the run of Diff does not read the name, the list of methods or the other laws' gains
    other = replace(
        sc,
        name="other",
        methods=["direct", "diff"],
        gains=replace(sc.gains, direct=DirectGains(kl=1e-3)),
    )
    assert job_digest(other, "diff") == job_digest(sc, "diff")
    assert job_digest(other, "direct") != job_digest(sc, "direct")
    assert job_digest(replace(sc, gains=replace(sc.gains, diff=DiffGains(kl=1e-3))), "diff") != (
        job_digest(sc, "diff")
    )


def test_interrupted_envelope_resumes_without_recomputing(tmp_path: Path, engine: Engine) -> None:
    env = load_envelope(envelope_file(tmp_path))
    whole, part = tmp_path / "whole", tmp_path / "part"
    run_envelope(env, whole, engine=engine, quiet=True, figures=False)

    finished: list[str] = []

    def interrupt(job: Job, result: dict[str, Any]) -> None:
        finished.append(job.digest)
        if len(finished) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_envelope(env, part, engine=engine, quiet=True, figures=False, on_done=interrupt)
    cached = sorted(p.name for p in (part / "runs").glob("*.json"))
    assert 2 <= len(cached) < 6 and not (part / "envelope.csv").exists()
    stamps = {p: (part / "runs" / p).stat().st_mtime_ns for p in cached}

    again: list[str] = []
    run_envelope(
        env,
        part,
        engine=engine,
        quiet=True,
        figures=False,
        on_done=lambda job, result: again.append(job.digest),
    )
    assert len(again) == 6 - len(cached)
    assert not set(again) & {p.removesuffix(".json") for p in cached}
    assert {p: (part / "runs" / p).stat().st_mtime_ns for p in cached} == stamps
    a, b = ((d / "envelope.csv").read_text() for d in (whole, part))
    assert without_wall_time(a) == without_wall_time(b)
    assert len(without_wall_time(a)) == 1 + 6
    assert (whole / "claims.json").read_text() == (part / "claims.json").read_text()


def _dies_once(marker: str, scenario: Scenario, method: str) -> dict[str, Any]:
    """A job that kills its worker the first time it runs for seed 1 (then succeeds)."""
    if scenario.seed == 1 and not os.path.exists(marker):
        Path(marker).write_text("died")
        os._exit(1)
    return {"status": "ok", "reason": None, "rms": [float(scenario.seed)], "wall_s": 0.0}


def test_a_dead_worker_costs_only_its_job_which_is_retried(tmp_path: Path) -> None:
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    marker = str(tmp_path / "marker")
    jobs = [Job(replace(Scenario(), seed=s), "diff", group=str(s)) for s in range(4)]
    with Engine(workers=2) as eng:
        out = eng.run(jobs, Cache(tmp_path), quiet=True, fn=functools.partial(_dies_once, marker))
    assert Path(marker).exists()  # a worker did die
    assert [out[j.digest]["rms"] for j in jobs] == [[0.0], [1.0], [2.0], [3.0]]
    assert all(out[j.digest]["status"] == "ok" for j in jobs)


def test_external_scheduler_and_worker(tmp_path: Path) -> None:
    """``dask scheduler`` and one ``dask worker`` on 127.0.0.1, a 2-condition, 3-period envelope
    through ``--scheduler``; the numbers are those of the local cluster."""
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    procs = []
    try:
        procs.append(
            _start(
                [
                    sys.executable,
                    "-m",
                    "distributed.cli.dask_scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    str(port),
                    "--no-dashboard",
                ],
                env,
                tmp_path / "s.log",
            )
        )
        procs.append(
            _start(
                [
                    sys.executable,
                    "-m",
                    "distributed.cli.dask_worker",
                    address,
                    "--nworkers",
                    "1",
                    "--nthreads",
                    "1",
                    "--host",
                    "127.0.0.1",
                    "--no-dashboard",
                ],
                env,
                tmp_path / "w.log",
            )
        )
        out = wiping(
            "envelope",
            str(envelope_file(tmp_path)),
            "--scheduler",
            address,
            "--out",
            str(tmp_path / "out"),
            "--quiet",
            "--no-figures",
        )
        assert out.returncode == 0, out.stderr
    finally:
        for p in reversed(procs):
            _stop(p)
    rows = list(csv.DictReader(io.StringIO((tmp_path / "out" / "envelope.csv").read_text())))
    assert [(r["condition"], r["method"]) for r in rows] == [
        (c, m)
        for c in ("nominal", "surface.tilt_deg=0")
        for m in ("velocity_resolved", "direct", "diff")
    ]
    assert all(r["status"] == "ok" for r in rows)
    # the same numbers as the local cluster's (the recorded default envelope has both conditions)
    recorded_rows = csv.DictReader(io.StringIO((ROOT / "docs/envelope/envelope.csv").read_text()))
    first = {(r["condition"], r["method"]): r["rms_1"] for r in recorded_rows}
    assert {(r["condition"], r["method"]): r["rms_1"] for r in rows} == {
        k: first[k] for k in ((r["condition"], r["method"]) for r in rows)
    }


def _start(cmd: list[str], env: dict[str, str], log: Path) -> subprocess.Popen[bytes]:
    with open(log, "wb") as f:
        return subprocess.Popen(
            cmd, env=env, cwd=ROOT, stdout=f, stderr=subprocess.STDOUT, start_new_session=True
        )


def _stop(p: subprocess.Popen[bytes]) -> None:
    if p.poll() is None:
        os.killpg(p.pid, signal.SIGTERM)
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=20)


def test_claims_json_counts_holds_out_of_evaluated(tmp_path: Path, engine: Engine) -> None:
    env = load_envelope(envelope_file(tmp_path))
    summary = run_envelope(env, tmp_path / "out", engine=engine, quiet=True)
    on_disk = json.loads((tmp_path / "out" / "claims.json").read_text())
    assert on_disk["conditions"] == 2 and on_disk["periods"] == 3
    assert on_disk["claims"]["diff_best_at_20"] == {
        "holds": 0,
        "of": 0,
        "share": None,
        "not_evaluated": 2,
        "fails": [],
    }
    hyst = summary["claims"]["hysteresis_ordering"]
    assert hyst["of"] == 2 and hyst["holds"] + len(hyst["fails"]) == 2
    assert (tmp_path / "out" / "rms20_by_factor.png").stat().st_size > 0
    assert (tmp_path / "out" / "claims_map.png").stat().st_size > 0


# --- the default envelope's recorded results (docs/envelope/, from `wiping envelope`) ----------
# The full default envelope is 63 runs of 60 periods (about 10 minutes on 2 free cores): it is run
# for docs/envelope.md and docs/results.md (`wiping envelope --out docs/envelope`), not in CI.
# These tests check the recorded results: that they belong to the current envelope, defaults and
# package version (each run's digest), and the acceptance figures.

RECORDED = ROOT / "docs" / "envelope" / "claims.json"


def recorded() -> dict[str, Any]:
    return json.loads(RECORDED.read_text())


def test_recorded_envelope_is_the_current_default_envelope() -> None:
    expected: dict[str, dict[str, str]] = {}
    for c, m, j in envelope_jobs(load_envelope("default")):
        expected.setdefault(c.name, {})[m] = j.digest
    assert recorded()["digests"] == expected, "re-run: wiping envelope --out docs/envelope"
    assert recorded()["periods"] == 60


def test_no_law_diverges_in_the_default_envelope() -> None:
    assert recorded()["diverged"] == []


@pytest.mark.parametrize("claim", list(CLAIMS))
def test_each_claim_holds_in_95_percent_of_the_default_envelope(claim: str) -> None:
    c = recorded()["claims"][claim]
    assert c["of"] == 21 and c["not_evaluated"] == 0
    assert c["holds"] >= 0.95 * c["of"], c["fails"]


def test_progress_counts_conditions_and_runs() -> None:
    from wiping.envelope.engine import _Tracker

    jobs = [Job(replace(Scenario(), seed=s), "diff", group=f"c{s // 2}") for s in range(4)]
    tracker = _Tracker(jobs, {jobs[0].digest}, "envelope", quiet=True)
    assert tracker.bar.eta and tracker.bar.note == "0/2 conditions, 1/4 runs"
    tracker.done(jobs[1])
    assert tracker.bar.note == "1/2 conditions, 2/4 runs"
    assert tracker.bar.fraction == pytest.approx(1 / 3)
