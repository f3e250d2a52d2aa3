"""The ``wiping`` command: ``list``, ``run``, ``envelope``, ``sweep`` and ``bench``
(``wiping --version`` prints the package's version).

Exit codes: 0 success, 1 a run diverged (the other runs still complete), 2 bad input
(one line on stderr, no traceback: also for the command line itself, such as an unknown
command or option, a missing argument or value), 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from wiping.benchmarks import AREAS
from wiping.errors import ConfigError, WipingError

# ``wiping.config.scenario`` (and so MuJoCo, which picks its OpenGL backend from MUJOCO_GL when it
# is
# imported) is imported inside the commands, after main() has set MUJOCO_GL: the headless
# default EGL serves --video and the camera of gesture coaching.


class _Parser(argparse.ArgumentParser):
    """argparse, but a command-line error is one line, like every other bad input."""

    def error(self, message: str) -> NoReturn:
        text = " ".join(message.split())
        self.exit(2, f"wiping: error: {text} (see '{self.prog} --help')\n")


def _folder(text: str) -> Path:
    """An ``--out`` folder: any path but the empty one (which would mean the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a folder, got ''")
    return Path(text)


def _parser() -> argparse.ArgumentParser:
    from wiping import __version__

    ap = _Parser(prog="wiping", description=__doc__.splitlines()[0])
    ap.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the bundled scenarios")
    run = sub.add_parser("run", help="run a scenario headless and write metrics, series, figures")
    run.add_argument("scenario", help="a bundled scenario name or a path to a TOML file")
    run.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    run.add_argument(
        "--out", type=_folder, default=None, help="output directory (default out/<name>)"
    )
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
    env = sub.add_parser(
        "envelope", help="the Fig. 4 claims over an envelope of conditions, on Dask"
    )
    env.add_argument(
        "envelope", nargs="?", default="default", help="a bundled envelope name or a TOML path"
    )
    env.add_argument(
        "--out", type=_folder, default=None, help="output directory (out/envelope/<name>)"
    )
    _add_engine_options(env)
    env.add_argument("--periods", type=int, default=None, help="adaptation periods per run")
    env.add_argument("--quiet", action="store_true")
    env.add_argument("--no-figures", action="store_true")
    sw = sub.add_parser(
        "sweep", help="the robust fair-gain sweep on the envelope's hard conditions, on Dask"
    )
    sw.add_argument("--periods", type=int, default=60)
    sw.add_argument("--out", type=_folder, default=Path("out/sweep"))
    sw.add_argument(
        "--envelope", default="default", help="the envelope whose [sweep] hard conditions to use"
    )
    _add_engine_options(sw)
    sw.add_argument("--quiet", action="store_true")
    _add_bench(sub.add_parser("bench", help="print benchmark figures as JSON"))
    return ap


def _add_bench(bench: argparse.ArgumentParser) -> None:
    """The options of ``wiping bench``."""
    bench.add_argument("--only", choices=AREAS, default=None)
    bench.add_argument(
        "--long",
        action="store_true",
        help="add the run-length figures (10 and 60 periods of tilted_compare: peak memory, "
        "series size, cost per period); about a minute more",
    )
    bench.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="change a scenario key of the timed runs (with --only runner)",
    )


def _add_engine_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="tcp://HOST:PORT of a Dask scheduler (default $DASK_SCHEDULER_ADDRESS, else a local "
        "cluster)",
    )
    p.add_argument(
        "--workers", type=int, default=None, help="local cluster processes (default: all cores)"
    )


def cmd_envelope(args: argparse.Namespace) -> int:
    from wiping.envelope import format_claims, load_envelope, run_envelope

    env = load_envelope(args.envelope, periods=args.periods)
    out = args.out or Path("out") / "envelope" / env.name
    summary = run_envelope(
        env,
        out,
        scheduler=args.scheduler,
        workers=args.workers,
        quiet=args.quiet,
        figures=not args.no_figures,
    )
    if not args.quiet:
        print(format_claims(summary))
        print(f"outputs in {out}")
    return 0 if not summary["diverged"] else 1


def cmd_list() -> int:
    from wiping.config.load import bundled_scenarios, read_scenario

    for name, path in bundled_scenarios().items():
        try:
            desc = str(read_scenario(path).get("description", "")).strip().splitlines()[0]
        except (ConfigError, IndexError):
            desc = ""
        print(f"{name:26s} {desc}")
    return 0


def cmd_bench(only: str | None, long: bool = False, sets: tuple[str, ...] = ()) -> int:
    from wiping.benchmarks import run_all

    print(json.dumps(run_all(only, long, sets), indent=2, sort_keys=True))
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from wiping.envelope import check_writable, load_envelope
    from wiping.envelope.sweep import check_sweep, hard_conditions, plot, sweep
    from wiping.util.atomic import dump_json

    check_sweep(args.periods, args.workers, "--")
    conditions = hard_conditions(load_envelope(args.envelope, periods=args.periods))
    check_writable(args.out)
    result = sweep(
        conditions,
        args.periods,
        cache_dir=args.out,
        scheduler=args.scheduler,
        workers=args.workers,
        quiet=args.quiet,
    )
    dump_json(args.out / "sweep.json", result)
    plot(result, args.out / "sweep.png")
    for method, info in result["laws"].items():
        print(f"{method:18s} critical {info['critical_gain']}  fair {info['fair_gain']}")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from wiping.app.experiment import run_cli
    from wiping.config.load import resolve_scenario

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
            return cmd_bench(args.only, args.long, tuple(args.set))
        if args.command == "sweep":
            return cmd_sweep(args)
        if args.command == "envelope":
            return cmd_envelope(args)
        return cmd_run(args)
    except WipingError as exc:
        print(f"wiping: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # e.g. a full disk while writing the outputs
        from wiping.app.outputs import describe_error

        print(f"wiping: error: {describe_error(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("wiping: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
