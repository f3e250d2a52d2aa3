"""The results page and the README's headline table, generated from committed ``metrics.json``.

Nothing on ``docs/results.md`` or between the README's ``results`` markers is typed by hand: this
script renders both from the metrics that ``wiping run`` writes, committed under
``docs/results/metrics/<scenario>/<robot>/metrics.json`` (every bundled scenario on both KUKA
arms, ``iiwa14`` and ``lwr4``; wall-clock entries such as ``coverage_seconds`` stripped, so that
the files are deterministic), and from the recorded envelope, ``docs/envelope/claims.json``::

    python tools/results.py run       # run every bundled scenario on both arms, keep its metrics
    python tools/results.py render    # rewrite docs/results.md and the README's block from them
    python tools/results.py check     # exit 1 if either differs from what render would write
    python tools/results.py compare v0.2.0   # the headline figures then and now, a table

``make results`` is ``run`` then ``render``; ``--only NAME,...`` and ``--robots`` narrow ``run``,
``--jobs`` (default 2) sets how many scenarios run at once. ``run`` (``--pad flat``) runs them with
the defaults, whose pad is the flat sponge's 6 cm disc; ``run --pad sphere`` with the 25 mm sphere
(``--set tool.pad=sphere``) into ``docs/results/metrics_sphere/``, ``run --pad rectangle`` with
the flat pad's 12 × 5 cm face into ``docs/results/metrics_flat_rectangle/`` (``make results``
runs all three on both arms); the README's second block and the Results page's "The three
pads" section compare them. ``tests/test_results.py`` checks,
byte for byte, that the committed page and README block are what ``render`` makes of the
committed metrics, so a stale page fails CI.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
import sys
import tempfile
import tomllib
from collections.abc import Callable, Iterable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
METRICS = ROOT / "docs" / "results" / "metrics"
"""The runs with the defaults: the flat sponge's 6 cm disc (``run``, ``--pad flat``)."""
METRICS_SPHERE = ROOT / "docs" / "results" / "metrics_sphere"
"""The same runs with the 25 mm sphere (``run --pad sphere``: ``tool.pad = "sphere"``), on
:data:`FLAT_ROBOTS`."""
METRICS_RECTANGLE = ROOT / "docs" / "results" / "metrics_flat_rectangle"
"""The same with the flat pad's 12 × 5 cm face (``run --pad rectangle``)."""
PADS: dict[str, tuple[Path, tuple[str, ...]]] = {
    "flat": (METRICS, ()),
    "sphere": (METRICS_SPHERE, ("tool.pad=sphere",)),
    "rectangle": (METRICS_RECTANGLE, ("tool.face_shape=rectangle",)),
}
"""``--pad``: where each pad's metrics go, and the ``--set`` keys of its runs."""
FLAT_ROBOTS = ("iiwa14", "lwr4")
PAGE = ROOT / "docs" / "results.md"
README = ROOT / "README.md"
CLAIMS = ROOT / "docs" / "envelope" / "claims.json"
SCENARIOS = ROOT / "scenarios"
ROBOTS = ("iiwa14", "lwr4")
"""The two KUKA arms every bundled scenario's results are recorded on."""
ROBOT_NAMES = {"iiwa14": "iiwa 14", "lwr4": "LWR 4+"}
WALL_CLOCK_KEYS = frozenset({"coverage_seconds"})
"""Entries of a run's metrics that are wall-clock times, not results: never committed."""
BEGIN = "<!-- results:begin (made by `make results` from docs/results/metrics; do not edit) -->"
END = "<!-- results:end -->"
FLAT_BEGIN = "<!-- pads:begin (made by `make results` from docs/results/metrics*; do not edit) -->"
FLAT_END = "<!-- pads:end -->"
FLAT_README = (
    "tilted_compare",
    "steep_tilt",
    "cylinder_surface",
    "bowl_surface",
    "wavy_surface",
    "area_lissajous",
    "area_wavy",
)
"""The scenarios of the README's block of the three pads (every one is on the Results page)."""
Metrics = dict[str, Any]


# --------------------------------------------------------------------------------- running
def strip_wall_clock(obj: Any) -> Any:
    """``obj`` without the :data:`WALL_CLOCK_KEYS` entries, at any depth."""
    if isinstance(obj, dict):
        return {k: strip_wall_clock(v) for k, v in obj.items() if k not in WALL_CLOCK_KEYS}
    if isinstance(obj, list):
        return [strip_wall_clock(v) for v in obj]
    return obj


def bundled() -> dict[str, str]:
    """The bundled scenarios, ``{name: description}``, sorted by name."""
    out = {}
    for path in sorted(SCENARIOS.glob("*.toml")):
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        out[str(data.get("name", path.stem))] = str(data.get("description", ""))
    return out


def run_scenario(
    wiping: str, name: str, robot: str, out: Path, sets: Iterable[str] = ()
) -> tuple[Metrics | None, str]:
    """``wiping run NAME --set robot=R [--set KEY=VALUE ...] --no-figures`` into ``out``: its
    ``metrics.json`` (None if it wrote none) and what became of the run (``exit N``, or
    ``FAILED (exit N: <its last line>)``)."""
    cmd = [wiping, "run", name, "--set", f"robot={robot}", "--out", str(out), "--quiet"]
    for key in sets:
        cmd += ["--set", key]
    proc = subprocess.run([*cmd, "--no-figures"], capture_output=True, text=True)
    src = out / "metrics.json"
    if not src.exists():
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["no output"]
        return None, f"FAILED (exit {proc.returncode}: {tail[0]})"
    metrics: Metrics = json.loads(src.read_text())
    return metrics, f"exit {proc.returncode}"


def run_one(wiping: str, name: str, robot: str, tmp: Path, pad: str = "flat") -> str:
    """Run one scenario on one robot (with the ``pad``) and keep its stripped ``metrics.json``;
    a status line."""
    folder, keys = PADS[pad]
    metrics, status = run_scenario(wiping, name, robot, tmp / f"{name}@{robot}", keys)
    if metrics is not None:
        dest = folder / name / robot / "metrics.json"
        dest.parent.mkdir(parents=True, exist_ok=True)
        text = json.dumps(strip_wall_clock(metrics), indent=1, sort_keys=True, allow_nan=True)
        dest.write_text(text + "\n")
    return f"{name} on {robot}: {status}"


def run_all(
    names: Iterable[str], robots: Iterable[str], jobs: int, wiping: str, pad: str = "flat"
) -> int:
    """Run ``names`` × ``robots`` with ``jobs`` at a time; the number that wrote no metrics."""
    pairs = [(n, r) for n in names for r in robots]
    with (
        tempfile.TemporaryDirectory(prefix="wiping-results-") as tmp,
        ThreadPoolExecutor(max_workers=jobs) as pool,
    ):
        futures = [pool.submit(run_one, wiping, n, r, Path(tmp), pad) for n, r in pairs]
        failed = 0
        for fut in futures:
            line = fut.result()
            failed += "FAILED" in line
            print(line, file=sys.stderr, flush=True)
    return failed


# ------------------------------------------------------------------------------- reading
def load(name: str, robot: str, pad: str = "flat") -> Metrics | None:
    """The committed ``metrics.json`` of ``name`` on ``robot`` with the ``pad``, or None if there
    is none."""
    path = PADS[pad][0] / name / robot / "metrics.json"
    return json.loads(path.read_text()) if path.exists() else None


def num(x: Any, digits: int = 3) -> str:
    """``x`` to ``digits`` significant digits; ``–`` for None, NaN or a missing value."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if x != 0 and 1e-3 <= abs(x) < 10 ** (digits - 1):
        return f"{x:#.{digits}g}"  # trailing zeros kept: 2.00, not 2
    return f"{x:.{digits}g}"


def pct(x: Any) -> str:
    """A share in [0, 1] as a percentage with one decimal."""
    return "–" if x is None else f"{100.0 * x:.1f} %"


def rms(run: Metrics, period: int) -> float | None:
    """The force RMS of adaptation period ``period`` (1-based), or None if the run is shorter."""
    series = run.get("force_rms_per_period") or []
    return series[period - 1] if len(series) >= period else None


def from_period(run: Metrics, key: str, first: int, pick: Callable[..., Any]) -> Any:
    """``pick`` (``min`` or ``max``) of the per-period series ``key`` from period ``first`` on."""
    series = [x for x in (run.get(key) or [])[first - 1 :] if x is not None]
    return pick(series) if series else None


def speed_peak(run: Metrics) -> float | None:
    """The peak over the run's periods of its fastest joint's speed against that joint's rating
    (``joint_speed_peak_per_period``; above 1 the arm moved faster than the real one may)."""
    peak: float | None = from_period(run, "joint_speed_peak_per_period", 1, max)
    return peak


def executed_period(run: Metrics) -> tuple[float, float] | None:
    """The run's mean period as executed and as asked (``effective_period_s_per_period``,
    ``nominal_period_s_per_period``; the tempo governor makes the first longer), s."""
    eff, nom = run.get("effective_period_s_per_period"), run.get("nominal_period_s_per_period")
    if not eff or not nom:
        return None
    return sum(eff) / len(eff), sum(nom) / len(nom)


def period_cell(periods: Iterable[tuple[float, float] | None]) -> str:
    """The longest executed mean period of some runs, in bold with the asked one where the
    governor stretched it by more than 1 %."""
    found = [p for p in periods if p is not None]
    if not found:
        return "–"
    eff, nom = max(found)
    return f"**{eff:.2f}** ({nom:.2f} asked)" if eff > 1.01 * nom else f"{eff:.2f}"


def speed_cell(peak: float | None) -> str:
    """A speed peak, in bold with "over" where it exceeds the rating (to three decimals there,
    so that 1.003 does not read as 1.00)."""
    return f"**{peak:.3f} over**" if peak is not None and peak > 1.0 else num(peak)


def table(header: list[str], rows: Iterable[list[str]]) -> list[str]:
    """A Markdown table."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in rows]
    return out


def claim_texts() -> dict[str, str]:
    """Each Fig. 4 claim's criterion, from the docstring of :mod:`wiping.envelope.claims`."""
    from wiping.envelope import claims

    out: dict[str, str] = {}
    item = re.compile(r"^- ``([\w<>]+)``: (.*?)(?=^- |^\n|\Z)", re.M | re.S)
    for m in item.finditer(claims.__doc__ or ""):
        text = " ".join(m.group(2).split()).rstrip(";.")
        if m.group(1) == "no_growth_<law>":
            for law in (claims.VR, claims.DIRECT, claims.DIFF):
                out[f"no_growth_{law}"] = f"{law}: " + text.replace(", one claim per law", "")
        else:
            out[m.group(1)] = text
    return {k: v.replace("``", "`") for k, v in out.items()}


def runs_of(name: str) -> list[tuple[str, str, Metrics]]:
    """``(robot, run name, run metrics)`` of a scenario's committed results, robot by robot."""
    out = []
    for robot in ROBOTS:
        metrics = load(name, robot)
        for run_name, run in sorted((metrics or {}).get("runs", {}).items()):
            out.append((robot, run_name, run))
    return out


def config_of(name: str) -> Metrics:
    """The resolved scenario of a committed result (its iiwa14 one)."""
    metrics = load(name, ROBOTS[0]) or load(name, ROBOTS[1]) or {}
    return dict(metrics.get("config", {}))


def section_all(names: list[str]) -> list[str]:
    """Every scenario's every run on both arms: the force figures all of them have."""
    rows = []
    for name in names:
        for robot, run_name, run in runs_of(name):
            periods = len(run.get("force_rms_per_period") or [])
            rows.append(
                [
                    f"`{name}`",
                    f"`{run_name}`",
                    ROBOT_NAMES[robot],
                    str(run.get("status")),
                    str(periods),
                    num(rms(run, 1)),
                    num(run.get("force_rms_last_period")),
                    num(run.get("hysteresis")),
                    pct(run.get("contact_fraction")),
                    num(run.get("periods_to_1N")),
                    speed_cell(speed_peak(run)),
                    period_cell([executed_period(run)]),
                ]
            )
    header = ["scenario", "run", "robot", "status", "periods", "RMS₁ (N)", "RMS, last (N)"]
    extra = ["H (N)", "contact", "periods to 1 N", "joint speed peak", "period executed (s)"]
    return table([*header, *extra], rows)


def section_fig4() -> list[str]:
    """``tilted_compare``: each law's RMS at periods 1, 10, 20, 60 and H, and the claims."""
    from wiping.envelope.claims import Outcome, judge

    rows, verdicts = [], {}
    for robot in ROBOTS:
        metrics = load("tilted_compare", robot)
        if metrics is None:
            continue
        runs = metrics["runs"]
        for law in ("velocity_resolved", "direct", "diff"):
            r = runs[law]
            rows.append(
                [ROBOT_NAMES[robot], f"`{law}`", *(num(rms(r, k)) for k in (1, 10, 20, 60))]
                + [num(r.get("hysteresis")), num(r.get("periods_to_1N"))]
            )
        view = {
            m: {"status": r["status"], "reason": r.get("reason"), "rms": r["force_rms_per_period"]}
            | {"hysteresis": r["hysteresis"]}
            for m, r in runs.items()
        }
        periods = len(runs["diff"]["force_rms_per_period"])
        verdicts[robot] = judge(Outcome(view, periods))
    out = table(["robot", "law", "RMS₁", "RMS₁₀", "RMS₂₀", "RMS₆₀", "H", "periods to 1 N"], rows)
    texts = claim_texts()
    claim_rows = []
    for claim, text in texts.items():
        cells = []
        for robot in verdicts:
            v = verdicts[robot][claim]
            cells.append("holds" if v.holds else ("–" if v.holds is None else f"fails: {v.reason}"))
        claim_rows.append([f"`{claim}`", text, *cells])
    heads = [f"{ROBOT_NAMES[r]}" for r in verdicts]
    return [*out, "", *table(["claim", "criterion", *heads], claim_rows)]


def section_normal(names: list[str]) -> list[str]:
    """The scenarios with an estimated normal: the last period's normal figures, run by run."""
    rows = []
    for name in names:
        if config_of(name).get("orientation", {}).get("normal") != "estimated":
            continue
        for robot, run_name, run in runs_of(name):
            rows.append(
                [
                    f"`{name}`",
                    f"`{run_name}`",
                    ROBOT_NAMES[robot],
                    num(run.get("normal_force_rms_last_period")),
                    num(run.get("tool_axis_error_deg_last_period")),
                    num(run.get("normal_estimate_error_deg_last_period")),
                    pct(from_period(run, "contact_fraction_per_period", 3, min)),
                    num(from_period(run, "joint_speed_peak_per_period", 3, max)),
                ]
            )
    header = ["scenario", "run", "robot", "normal force RMS, last (N)", "tool axis, last (°)"]
    extra = ["estimate, last (°)", "contact from period 3 (lowest)", "joint speed peak from 3"]
    return table([*header, *extra], rows)


def section_coaching(names: list[str]) -> list[str]:
    """The coaching scenarios: how far the path moved, where, and what the force did."""
    rows = []
    for name in names:
        if config_of(name).get("coaching", {}).get("mode", "none") == "none":
            continue
        for robot, _run_name, run in runs_of(name):
            err = run.get("marker_detection_error_m") or {}
            seen = (
                f"{pct(run.get('marker_detection_rate'))}, "
                f"{num(1000 * err['mean'], 2)} / {num(1000 * err['max'], 2)} mm"
                if err
                else "–"
            )
            rows.append(
                [
                    f"`{name}`",
                    ROBOT_NAMES[robot],
                    f"{num(100 * run['path_change_m'])} / {num(100 * run['path_change_y_m'])}",
                    f"{num(run['path_change_phase_rad'])} / {num(run['path_change_y_phase_rad'])}",
                    f"{pct(run['path_change_share_outside'])}",
                    f"{num(1000 * run['drift_per_period_m'])}",
                    f"{num(run['coaching_force_z_min_n'])}–{num(run['coaching_force_z_max_n'])}",
                    f"{num(run['lateral_force_peak_before_n'])} → "
                    f"{num(run['lateral_force_peak_after_n'])}",
                    seen,
                ]
            )
    header = ["scenario", "robot", "path change x / y (cm)", "at φ x / y (rad)"]
    extra = ["outside ±0.8 rad (x)", "drift (mm/period)", "z force (N)", "lateral peak (N)"]
    return table([*header, *extra, "markers detected, error mean / max"], rows)


def section_area(names: list[str]) -> list[str]:
    """The area-wiping scenarios: how much dirt each law wiped off."""
    rows = []
    for name in names:
        if not config_of(name).get("coverage"):
            continue
        for robot, run_name, run in runs_of(name):
            t95 = run.get("time_to_95pct_s")
            rows.append(
                [
                    f"`{name}`",
                    f"`{run_name}`",
                    ROBOT_NAMES[robot],
                    pct(run.get("coverage_final")),
                    "never" if t95 is None else f"{num(t95)} s",
                    num(run.get("dirt_remaining")),
                    pct(run.get("contact_fraction_last_period")),
                    num(run.get("force_rms_last_period")),
                ]
            )
    header = ["scenario", "run", "robot", "coverage at the end", "time to 95 %", "dirt left"]
    return table([*header, "contact, last period", "RMS, last (N)"], rows)


def section_tempo(names: list[str]) -> list[str]:
    """The scenarios with the oscillator: how fast Ω̂ locked, and the shape error."""
    rows = []
    for name in names:
        if config_of(name).get("dmp", {}).get("phase_source") != "afo":
            continue
        for robot, run_name, run in runs_of(name):
            shape = run.get("shape_error_m_per_period") or [None]
            rows.append(
                [
                    f"`{name}`",
                    f"`{run_name}`",
                    ROBOT_NAMES[robot],
                    num(run.get("omega_lock_1pct_demo_periods")),
                    num(run.get("omega_lock_2pct_lead_periods")),
                    num(None if shape[-1] is None else 1000 * shape[-1]),
                    num(run.get("force_rms_last_period")),
                ]
            )
    header = ["scenario", "run", "robot", "Ω̂ within 1 % after (demo periods)"]
    extra = ["Ω̂ within 2 % after the lead's start (periods)", "shape error, last (mm)"]
    return table([*header, *extra, "RMS, last (N)"], rows)


def section_envelope() -> list[str]:
    """The recorded default envelope: where each Fig. 4 claim holds and fails, and the map."""
    data = json.loads(CLAIMS.read_text())
    texts = claim_texts()
    rows = []
    for claim, c in data["claims"].items():
        fails = "; ".join(f"`{f['condition']}`: {f['reason']}" for f in c["fails"]) or "–"
        rows.append([f"`{claim}`", texts.get(claim, ""), f"{c['holds']} / {c['of']}", fails])
    head = [
        f"Envelope `{data['envelope']}`: {data['conditions']} conditions, {data['periods']} "
        f"periods each, runs that diverged or were stopped at the joint-speed limit: "
        f"{len(data['diverged'])}.",
        "",
        *table(["claim", "criterion", "holds in", "fails in"], rows),
        "",
    ]
    claims = list(data["claims"])
    grid = [
        [f"`{cond}`", *("✓" if verdicts.get(c) else "✗" for c in claims)]
        for cond, verdicts in sorted(data["by_condition"].items())
    ]
    return head + table(["condition", *(f"`{c}`" for c in claims)], grid)


@dataclass(frozen=True)
class Headline:
    """One row of the README's table: a scenario, what of the paper it is, and its figure."""

    scenario: str
    paper: str
    what: str
    figure: Callable[[Metrics], str]


def _runs(m: Metrics) -> dict[str, Metrics]:
    return dict(m["runs"])


def _both(m: Metrics, key: str, first: str = "diff") -> str:
    r = _runs(m)
    return f"{num(r[first][key])} / {num(r[first + '_fixed'][key])}"


HEADLINES = (
    Headline("flat_acquire", "Figs. 1–2", "force RMS, last period (N)",
             lambda m: num(_runs(m)["velocity_resolved"]["force_rms_last_period"])),
    Headline("tilted_velocity_resolved", "Fig. 3", "hysteresis H (N)",
             lambda m: num(_runs(m)["velocity_resolved"]["hysteresis"])),
    Headline("tilted_compare", "Fig. 4", "RMS₂₀ VR / Direct / Diff (N)",
             lambda m: " / ".join(num(rms(_runs(m)[k], 20))
                                  for k in ("velocity_resolved", "direct", "diff"))),
    Headline("sinusoidal_force", "Fig. 5", "RMS, last period (N)",
             lambda m: num(_runs(m)["direct"]["force_rms_last_period"])),
    Headline("coaching_force", "Figs. 6–7", "path change in x (cm)",
             lambda m: num(100 * _runs(m)["diff"]["path_change_m"])),
    Headline("coaching_obstacle", "Fig. 6", "path change in y (cm)",
             lambda m: num(100 * _runs(m)["diff"]["path_change_y_m"])),
    Headline("coaching_gesture", "eq. (19)", "path change in x (cm), markers detected",
             lambda m: f"{num(100 * _runs(m)['diff']['path_change_m'])}, "
                       f"{pct(_runs(m)['diff']['marker_detection_rate'])}"),
    Headline("sinusoidal_surface", "–", "RMS, last period (N)",
             lambda m: num(_runs(m)["diff"]["force_rms_last_period"])),
    Headline("tempo_follow", "–", "Ω̂ within 1 % after (demo periods)",
             lambda m: num(_runs(m)["diff"]["omega_lock_1pct_demo_periods"])),
    Headline("steep_tilt", "–", "normal force RMS, last, following / fixed (N)",
             lambda m: _both(m, "normal_force_rms_last_period")),
    Headline("cylinder_surface", "–", "normal force RMS, last, following / fixed (N)",
             lambda m: _both(m, "normal_force_rms_last_period")),
    Headline("bowl_surface", "–", "normal force RMS, last, following / fixed (N)",
             lambda m: _both(m, "normal_force_rms_last_period")),
    Headline("wavy_surface", "–", "normal force RMS, last, following / fixed (N)",
             lambda m: _both(m, "normal_force_rms_last_period")),
    Headline("area_lissajous", "–", "dirt coverage, Diff / VR",
             lambda m: f"{pct(_runs(m)['diff']['coverage_final'])} / "
                       f"{pct(_runs(m)['velocity_resolved']['coverage_final'])}"),
    Headline("area_wavy", "–", "dirt coverage, Diff / VR",
             lambda m: f"{pct(_runs(m)['diff']['coverage_final'])} / "
                       f"{pct(_runs(m)['velocity_resolved']['coverage_final'])}"),
)  # fmt: skip
"""The README's headline table, one row per bundled scenario."""


def readme_block() -> str:
    """The README's generated block, markers included: each headline figure, then the peak
    joint speed against the rating over the scenario's runs, per arm."""
    rows = []
    for h in HEADLINES:
        cells, peaks, periods = [], [], []
        for robot in ROBOTS:
            m = load(h.scenario, robot)
            cells.append("–" if m is None else h.figure(m))
            runs = [] if m is None else list(_runs(m).values())
            found = [speed_peak(r) for r in runs]
            peaks.append(speed_cell(max((x for x in found if x is not None), default=None)))
            periods.append(period_cell(executed_period(r) for r in runs))
        rows.append([f"`{h.scenario}`", h.paper, h.what, *cells, *peaks, *periods])
    header = ["scenario", "paper", "figure", *(ROBOT_NAMES[r] for r in ROBOTS)]
    header += [f"joint speed peak, {ROBOT_NAMES[r]}" for r in ROBOTS]
    header += [f"period executed (s), {ROBOT_NAMES[r]}" for r in ROBOTS]
    return "\n".join([BEGIN, *table(header, rows), END])


def _last(run: Metrics, key: str) -> Any:
    """The last period's value of the per-period series ``key``, or None."""
    series = run.get(key) or []
    return series[-1] if series else None


def _axis(runs: dict[str, Metrics]) -> str:
    """The following run's tool-axis error in the last period, and to the plane under the face
    in parentheses; ``–`` for a scenario that does not follow the normal."""
    follow = runs.get("diff", {}) if "diff_fixed" in runs else {}
    axis = num(_last(follow, "tool_axis_error_deg_per_period"))
    face = _last(follow, "tool_axis_error_face_deg_per_period")
    return axis if face is None else f"{axis} ({num(face)})"


def scenario_peak(m: Metrics) -> float | None:
    """:func:`speed_peak` over every run of one scenario's metrics."""
    return max((x for r in _runs(m).values() if (x := speed_peak(r)) is not None), default=None)


def over_rating(m: Metrics | None) -> bool:
    """Whether a run of these metrics took a joint past its rated speed: not a result."""
    peak = None if m is None else scenario_peak(m)
    return peak is not None and peak > 1.0


def flat_rows(names: Iterable[str], robot: str = FLAT_ROBOTS[0]) -> list[list[str]]:
    """One row per scenario with metrics on ``robot``: its headline figure with the sphere, the
    disc (the defaults) and the rectangle; the disc's and the rectangle's contact area and tool axis
    in the last period; the disc's joint speed peak and period executed. A pad whose runs took a
    joint past its rating shows that peak (:func:`speed_cell`) instead of its figures, and ``–``
    in its other cells: such a run is not a result."""
    figures = {h.scenario: h for h in HEADLINES}
    rows = []
    for name in names:
        disc, rect = load(name, robot), load(name, robot, "rectangle")
        if disc is None or name not in figures:
            continue
        h, sphere = figures[name], load(name, robot, "sphere")
        cells = []
        for m in (sphere, disc, rect):
            if m is None:
                cells.append("–")
            else:
                cells.append(speed_cell(scenario_peak(m)) if over_rating(m) else h.figure(m))
        shown = [None if over_rating(m) else m for m in (disc, rect)]
        for m in shown:
            runs = {} if m is None else _runs(m)
            areas = (_last(r, "contact_area_fraction_per_period") for r in runs.values())
            cells.append(" / ".join(num(a, 2) for a in areas) or "–")
        cells += ["–" if m is None else _axis(_runs(m)) for m in shown]
        runs = _runs(disc)
        periods = period_cell(executed_period(r) for r in runs.values())
        rows.append([f"`{name}`", h.what, *cells, speed_cell(scenario_peak(disc)), periods])
    return rows


FLAT_HEADER = [
    "scenario",
    "figure",
    "sphere",
    "disc, 6 cm (default)",
    "rectangle, 12 × 5 cm",
    "in contact, last period: disc (per run)",
    "rectangle",
    "tool axis (°), last, following: disc",
    "rectangle",
    "joint speed peak, disc",
    "period executed (s), disc",
]


def flat_block() -> str:
    """The README's block of the three pads, markers included (:data:`FLAT_README`)."""
    return "\n".join([FLAT_BEGIN, *table(FLAT_HEADER, flat_rows(FLAT_README)), FLAT_END])


def compare(rev: str) -> str:
    """A Markdown table of every headline figure and joint speed peak, as committed at git
    revision ``rev`` against now (``python tools/results.py compare v0.2.0``)."""
    rows = []
    for h in HEADLINES:
        for robot in ROBOTS:
            rel = (METRICS / h.scenario / robot / "metrics.json").relative_to(ROOT)
            shown = subprocess.run(
                ["git", "show", f"{rev}:{rel.as_posix()}"], cwd=ROOT, capture_output=True
            )
            old = json.loads(shown.stdout) if shown.returncode == 0 else None
            new = load(h.scenario, robot)
            if old is None or new is None:
                continue
            was = max(x for r in _runs(old).values() if (x := speed_peak(r)) is not None)
            now = max(x for r in _runs(new).values() if (x := speed_peak(r)) is not None)
            period = period_cell(executed_period(r) for r in _runs(new).values())
            rows.append(
                [f"`{h.scenario}`", ROBOT_NAMES[robot], h.what, h.figure(old), h.figure(new),
                 speed_cell(was), speed_cell(now), period]
            )  # fmt: skip
    header = ["scenario", "robot", "figure", rev, "now", f"joint speed peak, {rev}", "now"]
    return "\n".join(table([*header, "period executed (s), now"], rows))


def page() -> str:
    """The whole of ``docs/results.md``."""
    names = list(bundled())
    return "\n".join(
        [
            "# Results",
            "",
            "*Generated by `make results` (`tools/results.py`) from the committed "
            "`docs/results/metrics/<scenario>/<robot>/metrics.json` and "
            "`docs/envelope/claims.json`: do not edit by hand. `tests/test_results.py` fails "
            "when this page is not what the renderer makes of the committed metrics.*",
            "",
            "Each bundled scenario as `wiping run NAME --set robot=ROBOT --quiet --no-figures` "
            "runs it, seed 0, with the versions of `constraints.txt`, on both KUKA arms "
            "(`iiwa14`, `lwr4`). The same scenario and seed give the same `metrics.json`, "
            "byte for byte; wall-clock entries (`coverage_seconds`) are left out. RMSₖ is the RMS "
            "of F − F0 in adaptation period k, F the simulator's contact force; H the force "
            "hysteresis (the last 5 periods pooled). What each scenario shows and the criterion "
            "its test checks: [What each scenario shows](scenarios.md).",
            "",
            "## Fig. 4: the three laws on the 5° tilt",
            "",
            "`tilted_compare`, 60 periods: each law's force RMS and hysteresis, then the Fig. 4 "
            "claims (`wiping.envelope.claims`, the criteria of the `tilted_compare` tests) "
            "judged on these runs.",
            "",
            *section_fig4(),
            "",
            "## Every scenario, every run",
            "",
            "The joint speed peak is the peak over the run's periods of the arm's fastest joint "
            "against its rated speed (`joint_speed_peak_per_period`, the largest over each "
            "tick's physics steps). Above 1 (**over**) the simulated arm would move faster than "
            "the real one may; with the defaults the joint-speed monitor stops such a run "
            "(status `joint_speed_limit`) and the tempo governor slows the DMP's phase so that "
            "none is. The period executed is the mean over the run's periods as executed, in "
            "bold with the period asked where the governor stretched it by more than 1 %.",
            "",
            *section_all(names),
            "",
            "## Surface-normal following",
            "",
            "The last period's normal force (F · n − F0, n the true normal under the pad), the "
            "tool axis's and the estimate's angle to the normal; `_fixed` is the same run "
            "without following. The joint speed peak is the arm's fastest joint against its "
            "rated speed (above 1: faster than the real arm could go).",
            "",
            *section_normal(names),
            "",
            "## Coaching",
            "",
            *section_coaching(names),
            "",
            "## The person's tempo",
            "",
            *section_tempo(names),
            "",
            "## Area wiping",
            "",
            *section_area(names),
            "",
            "## The three pads",
            "",
            "Every bundled scenario on both KUKA arms with the three pads: the 25 mm sphere "
            "(`--set tool.pad=sphere`, the default before 0.3; `docs/results/metrics_sphere/`, "
            "`tools/results.py run --pad sphere`), the flat sponge's 6 cm disc (the defaults, "
            "the runs above) and its 12 × 5 cm rectangle (`--set tool.face_shape=rectangle`; "
            "`docs/results/metrics_flat_rectangle/`, `--pad rectangle`): the headline figure, "
            "the share of the face in contact in the last period (each run of the scenario, in "
            "the order of its figure), the tool axis's error to the normal under the face's "
            "centre and, in parentheses, to the normal of the least-squares plane of the table "
            "under the face (`normal_face`). Where a pad's run took a joint past its rated speed "
            "(`joint_speed_peak_per_period` above 1) the table gives that peak (**over**) "
            "instead of the pad's figures: such a run is not a result (`docs/limitations.md`).",
            "",
            "### iiwa 14",
            "",
            *table(FLAT_HEADER, flat_rows(names, "iiwa14")),
            "",
            "### LWR 4+",
            "",
            *table(FLAT_HEADER, flat_rows(names, "lwr4")),
            "",
            "## Where the Fig. 4 claims hold: the recorded envelope",
            "",
            "From `docs/envelope/claims.json` (`wiping envelope --out docs/envelope`; see "
            "[Envelope](envelope.md)).",
            "",
            *section_envelope(),
            "",
        ]
    )


def rendered_readme(text: str) -> str:
    """``text`` (the README) with its generated blocks replaced by :func:`readme_block` and
    :func:`flat_block`."""
    start, end = text.index(BEGIN), text.index(END) + len(END)
    text = text[:start] + readme_block() + text[end:]
    start, end = text.index(FLAT_BEGIN), text.index(FLAT_END) + len(FLAT_END)
    return text[:start] + flat_block() + text[end:]


def stale() -> list[str]:
    """The generated files that differ from what :func:`page` and :func:`readme_block` give."""
    out = []
    if not PAGE.exists() or PAGE.read_text(encoding="utf-8") != page():
        out.append(str(PAGE.relative_to(ROOT)))
    text = README.read_text(encoding="utf-8")
    if rendered_readme(text) != text:
        out.append(str(README.relative_to(ROOT)))
    return out


def main(argv: list[str] | None = None) -> int:
    """The command line (module docstring)."""
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("action", choices=("run", "render", "check", "compare"))
    p.add_argument("rev", nargs="?", default="v0.2.0", help="compare: the git revision")
    p.add_argument("--robots", default=",".join(ROBOTS))
    p.add_argument("--only", default="", help="comma-separated scenario names (default: all)")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--pad", choices=tuple(PADS), default="flat", help="run: the pad (PADS)")
    p.add_argument("--wiping", default=str(Path(sys.executable).with_name("wiping")))
    args = p.parse_args(argv)
    if args.action == "run":
        names = args.only.split(",") if args.only else list(bundled())
        robots = args.robots.split(",")
        return 1 if run_all(names, robots, args.jobs, args.wiping, args.pad) else 0
    if args.action == "compare":
        print(compare(args.rev))
        return 0
    if args.action == "check":
        bad = stale()
        for path in bad:
            print(f"{path} is stale: run `make results-render`", file=sys.stderr)
        return 1 if bad else 0
    PAGE.write_text(page(), encoding="utf-8")
    README.write_text(rendered_readme(README.read_text(encoding="utf-8")), encoding="utf-8")
    print(f"wrote {PAGE.relative_to(ROOT)} and the README's results block", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
