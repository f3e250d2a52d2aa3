"""The runner benchmark over several configurations, alternating, so that a noisy machine's load
falls on all of them alike.

``wiping bench --only runner`` times one configuration (the best of two short runs). On a shared
machine one configuration's figure moves by a factor of two from one call to the next, so a ratio
of two calls says little. This script alternates the configurations for ``--rounds`` rounds in
one process and prints, as JSON, each one's ``runner_realtime_factor``: the best round, the median
of its five best rounds and every round's figure::

    python benchmarks/runner_rounds.py --rounds 15

The configurations (``--set`` keys of ``wiping bench --only runner``): the defaults (the flat
sponge's disc, the tempo governor and the joint-speed monitor on), the defaults without the
governor, the sphere pad, and the sphere without the governor (the configuration 0.2 was
measured in). ``--config NAME=KEY=VALUE[,KEY=VALUE...]`` adds a configuration (repeatable) and
``--only NAME,...`` keeps those named::

    python benchmarks/runner_rounds.py --rounds 15 --only defaults,physics_500 \\
        --config physics_500=control.physics_hz=500
"""

from __future__ import annotations

import argparse
import json
import statistics

from wiping.benchmarks import runner

CONFIGS: dict[str, tuple[str, ...]] = {
    "defaults": (),
    "no_governor": ("control.speed_governor=false",),
    "sphere": ("tool.pad=sphere",),
    "sphere_no_governor": ("tool.pad=sphere", "control.speed_governor=false"),
}


def rounds(
    n: int, configs: dict[str, tuple[str, ...]] | None = None
) -> dict[str, dict[str, object]]:
    """``n`` rounds of every configuration of ``configs`` (default :data:`CONFIGS`), in turn."""
    configs = CONFIGS if configs is None else configs
    figures: dict[str, list[float]] = {name: [] for name in configs}
    for _ in range(n):
        for name, sets in configs.items():
            figures[name].append(runner.run(sets=sets)["runner_realtime_factor"])
    out: dict[str, dict[str, object]] = {}
    for name, values in figures.items():
        top = sorted(values)[-5:]
        out[name] = {
            "best": round(max(values), 1),
            "median_of_best_5": round(statistics.median(top), 1),
            "rounds": [round(v, 1) for v in values],
        }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--config", action="append", default=[], metavar="NAME=KEY=VALUE[,...]")
    ap.add_argument("--only", default="", metavar="NAME,...")
    args = ap.parse_args()
    configs = dict(CONFIGS)
    for item in args.config:
        name, sep, sets = item.partition("=")
        if not sep or not name or "=" not in sets:
            ap.error(f"--config must be NAME=KEY=VALUE[,KEY=VALUE...], got {item!r}")
        configs[name] = tuple(sets.split(","))
    if args.only:
        names = args.only.split(",")
        unknown = [x for x in names if x not in configs]
        if unknown:
            ap.error(f"--only: unknown configuration {unknown[0]!r}; known: {', '.join(configs)}")
        configs = {x: configs[x] for x in names}
    print(json.dumps(rounds(args.rounds, configs), indent=2))


if __name__ == "__main__":
    main()
