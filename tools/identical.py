"""Check that a change leaves every bundled scenario's outputs identical, to the byte.

A refactoring must not move a number. This script runs every bundled scenario on each of the
given robots (``wiping run NAME --set robot=R --quiet --no-figures``), and reduces each run's
outputs to a digest: the SHA-256 of ``metrics.json`` (as written, with the one wall-clock entry,
``coverage_seconds``, left out) and, per array of each ``<run>.npz``, its dtype, shape and the
SHA-256 of its bytes. ``record`` writes the digests as JSON, ``compare`` runs again and lists
every entry that differs (exit 1) or says that all are identical (exit 0)::

    python tools/identical.py record /tmp/before.json            # on the version before
    python tools/identical.py compare /tmp/before.json           # on the version after

``--robots`` (default ``iiwa14,lwr4``), ``--only NAME,...`` and ``--jobs N`` (parallel runs,
default the number of cores) narrow or widen it; ``--set KEY=VALUE`` (repeatable, as ``wiping run
--set``) runs every scenario so (``--set tool.pad=sphere``: with the sphere pad); ``--wiping
PATH`` picks the ``wiping`` command to run (default: the one beside this Python). Digests are
exact: they hold only on the same machine, dependency versions and compiled loop.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

WALL_CLOCK_KEYS = ("coverage_seconds",)
"""Entries of a run in ``metrics.json`` that are wall-clock times, not results."""


def _strip_wall_clock(obj: object) -> object:
    if isinstance(obj, dict):
        return {k: _strip_wall_clock(v) for k, v in obj.items() if k not in WALL_CLOCK_KEYS}
    if isinstance(obj, list):
        return [_strip_wall_clock(v) for v in obj]
    return obj


def digest_folder(folder: Path) -> dict[str, str]:
    """The digest of one output folder: ``{entry: sha256}``."""
    out: dict[str, str] = {}
    metrics = json.loads((folder / "metrics.json").read_text())
    canon = json.dumps(_strip_wall_clock(metrics), sort_keys=True, allow_nan=True)
    out["metrics.json"] = hashlib.sha256(canon.encode()).hexdigest()
    for npz in sorted(folder.glob("*.npz")):
        with zipfile.ZipFile(npz) as zf:
            names = sorted(n.removesuffix(".npy") for n in zf.namelist())
        with np.load(npz, allow_pickle=False) as data:
            for name in names:
                a = np.ascontiguousarray(data[name])
                h = hashlib.sha256(f"{a.dtype.str}{a.shape}".encode())
                h.update(a.tobytes())
                out[f"{npz.name}:{name}"] = h.hexdigest()
    return out


def bundled(wiping: str) -> list[str]:
    """The bundled scenarios' names, as ``wiping list`` prints them."""
    text = subprocess.run([wiping, "list"], check=True, capture_output=True, text=True).stdout
    return [line.split()[0] for line in text.splitlines() if line.strip()]


def run_one(
    wiping: str, name: str, robot: str, root: Path, sets: tuple[str, ...] = ()
) -> tuple[str, dict[str, str]]:
    """Run one scenario on one robot (with the ``--set`` keys ``sets``); its digest (or the
    failure, as one entry)."""
    key = f"{name}@{robot}"
    out = root / key
    cmd = [wiping, "run", name, "--set", f"robot={robot}", "--out", str(out), "--quiet"]
    for item in sets:
        cmd += ["--set", item]
    proc = subprocess.run([*cmd, "--no-figures"], capture_output=True, text=True)
    if not (out / "metrics.json").exists():
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["no output"]
        return key, {"error": f"exit {proc.returncode}: {tail[0]}"}
    return key, digest_folder(out)


def collect(args: argparse.Namespace) -> dict[str, dict[str, str]]:
    names = args.only.split(",") if args.only else bundled(args.wiping)
    robots = args.robots.split(",")
    jobs = [(n, r) for n in names for r in robots]
    with (
        tempfile.TemporaryDirectory(prefix="wiping-identical-") as tmp,
        ThreadPoolExecutor(max_workers=args.jobs) as pool,
    ):
        sets = tuple(args.set)
        futures = [pool.submit(run_one, args.wiping, n, r, Path(tmp), sets) for n, r in jobs]
        results = {}
        for fut in futures:
            key, digest = fut.result()
            results[key] = digest
            if not args.quiet:
                print(f"ran {key}: {len(digest)} entries", file=sys.stderr, flush=True)
    return results


def compare(before: dict[str, dict[str, str]], after: dict[str, dict[str, str]]) -> list[str]:
    """Every difference, one line each."""
    diffs = []
    for key in sorted(set(before) | set(after)):
        b, a = before.get(key), after.get(key)
        if b is None or a is None:
            diffs.append(f"{key}: only in {'after' if b is None else 'before'}")
            continue
        for entry in sorted(set(b) | set(a)):
            if b.get(entry) != a.get(entry):
                diffs.append(f"{key}: {entry} differs")
    return diffs


def main(argv: list[str] | None = None) -> int:
    default_wiping = str(Path(sys.executable).with_name("wiping"))
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("action", choices=("record", "compare"))
    p.add_argument("digests", type=Path, help="the JSON file of digests")
    p.add_argument("--robots", default="iiwa14,lwr4")
    p.add_argument("--only", default="", help="comma-separated scenario names (default: all)")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--wiping", default=default_wiping, help="the wiping command to run")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--quiet", action="store_true")
    args = p.parse_args(argv)
    results = collect(args)
    if args.action == "record":
        args.digests.write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")
        errors = [k for k, d in results.items() if "error" in d]
        print(f"recorded {len(results)} runs into {args.digests}; {len(errors)} failed to run")
        return 0
    before = json.loads(args.digests.read_text())
    if args.only:
        before = {k: v for k, v in before.items() if k in results}
    diffs = compare(before, results)
    for line in diffs:
        print(line)
    n = sum(len(d) for d in results.values())
    print(
        f"{len(results)} runs, {n} entries: "
        + ("identical" if not diffs else f"{len(diffs)} differ")
    )
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
