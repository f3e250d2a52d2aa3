"""Runs on Dask distributed: one job per (scenario, method), cached, retried, with a progress bar.

A job is one :func:`wiping.runner.run_method` call. It depends only on its scenario (seeded), so
it gives the same numbers on any worker, in any order and for any worker count. The client — not
the workers — writes every finished job to ``DIR/runs/<digest>.json`` (atomically), where the
digest is a SHA-256 of what the run reads of the resolved scenario, the method and the package
version (:func:`job_digest`); jobs whose file exists are not submitted again, so an interrupted
envelope or sweep resumes where it stopped, and workers need no shared file system.

Where the jobs run (:class:`Engine`):

- by default a :class:`distributed.LocalCluster` on this machine: ``workers`` processes (default:
  the cores this process may use) with one thread each, bound to 127.0.0.1, no dashboard;
- with ``scheduler="tcp://HOST:PORT"`` (or ``$DASK_SCHEDULER_ADDRESS``) an existing cluster
  (``dask scheduler`` / ``dask worker``, dask-jobqueue on SLURM or PBS, the Dask Helm chart or
  operator on Kubernetes); its workers must be able to import this package.

A job that raises is retried :data:`RETRIES` times; a worker that dies loses only the job it was
running, which the scheduler gives to another worker (up to Dask's
``distributed.scheduler.allowed-failures`` deaths). A job that still fails is reported as
``status = "failed"`` and not cached, so the next run tries it again.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

from wiping import __version__
from wiping.app.progress import Progress
from wiping.config.io import to_mapping
from wiping.config.scenario import METHODS, Scenario
from wiping.errors import ConfigError, WipingError
from wiping.util.atomic import dump_json, dumps_json, to_json_value

RETRIES = 2
"""How often a job that raised is resubmitted before it counts as failed."""
CONNECT_TIMEOUT_S = 10.0
"""How long to try to reach an existing scheduler, unless Dask's own
``$DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT`` says otherwise."""

Result = dict[str, Any]


class SchedulerError(WipingError):
    """The Dask scheduler cannot be reached (or a local cluster cannot be started)."""


def run_mapping(scenario: Scenario, method: str) -> dict[str, Any]:
    """What one run of ``method`` reads of the resolved ``scenario``: everything except its
    ``name``, ``description`` and ``methods`` and the gains of the other force laws."""
    data = to_mapping(scenario)
    for key in ("name", "description", "methods"):
        data.pop(key, None)
    data["gains"] = {k: v for k, v in data["gains"].items() if k == method or k not in METHODS}
    ret: dict[str, Any] = data
    return ret


def job_digest(scenario: Scenario, method: str) -> str:
    """SHA-256 (hex) of :func:`run_mapping`, the method and the package version: a job's
    identity, and the name of its cache file."""
    payload = {"run": run_mapping(scenario, method), "method": method, "version": __version__}
    return hashlib.sha256(dumps_json(payload).encode()).hexdigest()


@dataclass(frozen=True)
class Job:
    """One run: ``method`` on ``scenario`` (the scenario's ``methods`` are ignored).

    Attributes:
        scenario: the resolved scenario.
        method: the force law.
        group: what the job belongs to, for the progress bar (an envelope condition).
    """

    scenario: Scenario
    method: str
    group: str = ""

    @property
    def digest(self) -> str:
        return job_digest(self.scenario, self.method)

    @property
    def cost(self) -> float:
        """Simulated time of the run (task ticks, the loop's unit of work), for the ETA."""
        task = self.scenario.task
        return (task.periods + 1) * task.period_s * self.scenario.control.task_hz


def run_job(scenario: Scenario, method: str) -> Result:
    """The worker side: run one law, return the metrics the envelope and the sweep use.

    Returns ``status``, ``reason``, ``rms`` (force RMS per period), ``hysteresis``,
    ``contact_fraction``, ``periods_to_1N`` and ``wall_s`` (the run's wall time).
    """
    from wiping.app.experiment import run_method

    t0 = time.perf_counter()
    r = run_method(scenario, method)
    m = r.metrics
    return {
        "status": r.status,
        "reason": r.reason,
        "rms": list(m["force_rms_per_period"]),
        "hysteresis": m["hysteresis"],
        "contact_fraction": m["contact_fraction"],
        "periods_to_1N": m["periods_to_1N"],
        "wall_s": time.perf_counter() - t0,
    }


class Cache:
    """Finished jobs under ``directory/runs/<digest>.json`` (see the module docstring)."""

    def __init__(self, directory: Path) -> None:
        self.dir = Path(directory) / "runs"

    def path(self, digest: str) -> Path:
        return self.dir / f"{digest}.json"

    def get(self, digest: str) -> Result | None:
        """The cached result, or ``None`` (also for a file that cannot be read)."""
        try:
            data = json.loads(self.path(digest).read_text())
        except (OSError, ValueError):
            return None
        result = data.get("result") if isinstance(data, dict) else None
        return result if isinstance(result, dict) else None

    def put(self, job: Job, result: Result) -> Result:
        """Store ``result`` with its job (atomically); returns it as it reads back."""
        record = {
            "version": __version__,
            "method": job.method,
            "scenario": to_mapping(job.scenario),
            "result": result,
        }
        dump_json(self.path(job.digest), record)
        ret: dict[str, Any] = json.loads(dumps_json(to_json_value(result)))
        return ret


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover (not Linux)
        return os.cpu_count() or 1


def scheduler_address(scheduler: str | None) -> str | None:
    """``scheduler``, else ``$DASK_SCHEDULER_ADDRESS``, else ``None`` (a local cluster)."""
    return scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS") or None


class Engine:
    """A Dask client for the duration of a ``with`` block (see the module docstring).

    Args:
        scheduler: ``tcp://HOST:PORT`` of an existing scheduler; ``None`` reads
            ``$DASK_SCHEDULER_ADDRESS`` and otherwise starts a local cluster.
        workers: processes of the local cluster (default :func:`default_workers`); ignored with a
            scheduler.
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None) -> None:
        if workers is not None and (
            isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
        ):
            raise ConfigError(f"--workers must be an integer >= 1, got {workers!r}")
        self.address = scheduler_address(scheduler)
        self.workers = workers or default_workers()
        self._stack = contextlib.ExitStack()
        self.client: Any = None

    def __enter__(self) -> Engine:
        from distributed import Client, LocalCluster

        self._stack.enter_context(_quiet_dask())
        try:
            if self.address is None:
                cluster = LocalCluster(
                    n_workers=self.workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    host="127.0.0.1",
                    silence_logs=logging.ERROR,
                    # the scheduler's HTTP routes (health, metrics) on a free port, not 8787
                    scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
                )
                self._stack.enter_context(cluster)
                self.client = self._stack.enter_context(Client(cluster))
            else:
                timeout = os.environ.get(
                    "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT", f"{CONNECT_TIMEOUT_S}s"
                )
                self.client = self._stack.enter_context(Client(self.address, timeout=timeout))
        except (OSError, TimeoutError) as exc:
            self._stack.close()
            where = self.address or "a local cluster"
            text = " ".join(str(exc).split()) or type(exc).__name__
            raise SchedulerError(f"cannot reach the Dask scheduler at {where}: {text}") from None
        except BaseException:
            self._stack.close()
            raise
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self._stack.close()

    def run(
        self,
        jobs: Sequence[Job],
        cache: Cache,
        *,
        label: str = "runs",
        quiet: bool = False,
        on_done: Callable[[Job, Result], None] | None = None,
        fn: Callable[[Scenario, str], Result] = run_job,
    ) -> dict[str, Result]:
        """Every job's result by digest: cached ones read, the others computed on the cluster.

        Args:
            jobs: the jobs (duplicates, by digest, run once).
            cache: where finished jobs are read and written.
            label: the progress bar's label.
            quiet: no progress bar.
            on_done: called in the client with each job that finishes here (not the cached).
            fn: the worker function (:func:`run_job`; tests substitute their own).
        """
        unique = {j.digest: j for j in jobs}
        results: dict[str, Result] = {}
        for digest in unique:
            hit = cache.get(digest)
            if hit is not None:
                results[digest] = hit
        todo = [j for d, j in unique.items() if d not in results]
        tracker = _Tracker(list(unique.values()), set(results), label, quiet)
        with tracker.bar:
            if todo:
                self._compute(todo, cache, results, tracker, on_done, fn)
        return results

    def _compute(
        self,
        todo: Sequence[Job],
        cache: Cache,
        results: dict[str, Result],
        tracker: _Tracker,
        on_done: Callable[[Job, Result], None] | None,
        fn: Callable[[Scenario, str], Result],
    ) -> None:
        from distributed import as_completed

        # One key per submission: a key that a cancelled earlier submission still holds on the
        # scheduler (an interrupted run resumed at once on the same cluster) would hand the new
        # future that cancellation.
        batch = uuid.uuid4().hex[:12]
        futures = {
            self.client.submit(
                fn, j.scenario, j.method, key=f"wiping-run-{j.digest}-{batch}", retries=RETRIES
            ): j
            for j in todo
        }
        try:
            for fut in as_completed(list(futures)):
                job = futures[fut]
                try:
                    result = cache.put(job, fut.result())
                except Exception as exc:  # the job failed on every try, or its worker died
                    text = " ".join(str(exc).split())
                    result = {"status": "failed", "reason": f"{type(exc).__name__}: {text}"}
                results[job.digest] = result
                tracker.done(job)
                if on_done is not None:
                    on_done(job, result)
        except BaseException:
            self.client.cancel(list(futures))
            raise


class _Tracker:
    """Progress of a set of jobs: groups (conditions) done/total, runs, and an ETA from the
    simulated time still to run."""

    def __init__(self, jobs: Sequence[Job], cached: set[str], label: str, quiet: bool) -> None:
        self.left: dict[str, int] = {}
        for j in jobs:
            if j.digest not in cached:
                self.left[j.group] = self.left.get(j.group, 0) + 1
        self.groups = len({j.group for j in jobs})
        self.runs, self.runs_done = len(jobs), len(cached)
        todo_cost = sum(j.cost for j in jobs if j.digest not in cached)
        self.bar = Progress(todo_cost, label, quiet=quiet, eta=True)
        self._update_note()

    def done(self, job: Job) -> None:
        self.runs_done += 1
        self.left[job.group] -= 1
        self._update_note()
        self.bar.update(job.cost)

    def _update_note(self) -> None:
        groups_done = self.groups - sum(1 for n in self.left.values() if n > 0)
        self.bar.note = f"{groups_done}/{self.groups} conditions, {self.runs_done}/{self.runs} runs"


@contextlib.contextmanager
def _quiet_dask() -> Iterator[None]:
    """Dask's own log lines (connection retries, worker start-up and shutdown) stay off stderr;
    errors still reach the caller as exceptions."""
    names = ("distributed", "distributed.core", "distributed.comm", "tornado", "asyncio")
    loggers = [logging.getLogger(n) for n in names]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for lg, lv in zip(loggers, levels, strict=True):
            lg.setLevel(lv)
