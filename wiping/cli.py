"""The ``wiping`` command: ``list``, ``run``, ``sweep`` and ``bench``.

Exit codes: 0 success, 1 a run diverged (the other runs still complete), 2 bad input
(one line on stderr, no traceback).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from wiping.errors import ConfigError, WipingError

# ``wiping.scenario`` (and so MuJoCo, which picks its OpenGL backend from MUJOCO_GL when it is
# imported) is imported inside the commands, after main() has set MUJOCO_GL: the headless
# default EGL serves --video and the camera of gesture coaching.


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="wiping", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the bundled scenarios")
    run = sub.add_parser("run", help="run a scenario headless and write metrics, series, figures")
    run.add_argument("scenario", help="a bundled scenario name or a path to a TOML file")
    run.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    run.add_argument("--out", type=Path, default=None, help="output directory (default out/<name>)")
    run.add_argument("--rerun", choices=("save", "spawn", "serve"), default=None)
    run.add_argument(
        "--rerun-host", default=None, metavar="IP", help="serve: address to bind (127.0.0.1)"
    )
    run.add_argument(
        "--rerun-port", default=None, metavar="PORT", help="serve: gRPC port; spawn: viewer port"
    )
    run.add_argument(
        "--rerun-web-port", default=None, metavar="PORT", help="serve: web viewer port (9090)"
    )
    run.add_argument("--video", type=Path, default=None, metavar="FILE.mp4")
    run.add_argument(
        "--viewer", action="store_true", help="MuJoCo passive viewer; push with the mouse"
    )
    run.add_argument("--quiet", action="store_true")
    run.add_argument("--no-figures", action="store_true")
    sw = sub.add_parser("sweep", help="the fair-gain sweep on the tilted table (a few minutes)")
    sw.add_argument("--periods", type=int, default=60)
    sw.add_argument("--out", type=Path, default=Path("out/sweep"))
    sw.add_argument("--workers", type=int, default=2)
    bench = sub.add_parser("bench", help="print benchmark figures as JSON")
    bench.add_argument("--only", choices=("cell", "dmp", "runner", "perception"), default=None)
    return ap


def cmd_list() -> int:
    from wiping.config_io import load_toml
    from wiping.scenario import bundled_scenarios

    for name, path in bundled_scenarios().items():
        try:
            desc = str(load_toml(path).get("description", "")).strip().splitlines()[0]
        except (ConfigError, IndexError):
            desc = ""
        print(f"{name:26s} {desc}")
    return 0


def cmd_bench(only: str | None) -> int:
    from wiping.benchmarks import run_all

    print(json.dumps(run_all(only), indent=2, sort_keys=True))
    return 0


def cmd_sweep(periods: int, out: Path, workers: int) -> int:
    from wiping.atomic import dump_json
    from wiping.experiment import load_scenario
    from wiping.scenario import resolve_scenario
    from wiping.sweep import plot, sweep

    result = sweep(load_scenario(resolve_scenario("tilted_compare")), periods, workers=workers)
    out.mkdir(parents=True, exist_ok=True)
    dump_json(out / "sweep.json", result)
    plot(result, out / "sweep.png")
    for method, info in result["laws"].items():
        print(f"{method:18s} critical {info['critical_gain']}  fair {info['fair_gain']}")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from wiping.experiment import run_cli
    from wiping.scenario import resolve_scenario

    return run_cli(
        resolve_scenario(args.scenario),
        sets=args.sets,
        out=args.out,
        rerun=args.rerun,
        rerun_host=args.rerun_host,
        rerun_port=args.rerun_port,
        rerun_web_port=args.rerun_web_port,
        video=args.video,
        viewer=args.viewer,
        quiet=args.quiet,
        figures=not args.no_figures,
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``wiping`` command."""
    args = _parser().parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen rendering: --video, the camera
    try:
        if args.command == "list":
            return cmd_list()
        if args.command == "bench":
            return cmd_bench(args.only)
        if args.command == "sweep":
            return cmd_sweep(args.periods, args.out, args.workers)
        return cmd_run(args)
    except WipingError as exc:
        print(f"wiping: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # e.g. --out that cannot be created or written
        where = f": {exc.filename}" if exc.filename else ""
        print(f"wiping: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("wiping: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
