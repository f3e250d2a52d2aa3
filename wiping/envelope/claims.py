"""The Fig. 4 claims, as checked by ``tests/test_scenarios.py`` on ``tilted_compare``.

One function per acceptance test (``test_tilted_compare_*``, ``test_tilted_hysteresis_ordering``;
the parametrized ``no_law_grows`` is one claim per law), with exactly the test's criteria. With
rms_k the force RMS of period k (1-based) and K the number of periods (60 in the test):

- ``diff_best_at_20``: rms_20(Diff) < rms_20(Direct), rms_20(Diff) < rms_20(VR) and
  rms_20(Diff) < 0.5 N;
- ``learned_below_feedback``: Direct ran all K periods and rms_K(Direct) < rms_K(VR);
- ``direct_learns_diff_faster``: rms_20(Direct) < 0.5 rms_1(Direct) and
  rms_10(Diff) < 0.5 rms_10(Direct);
- ``no_growth_<law>``: rms_K ≤ rms_20 + 0.2 N, one claim per law;
- ``hysteresis_ordering``: H(Diff) ≤ H(Direct) < H(VR) and H(VR) > 1 N.

Every claim also needs the runs it reads to have ended ``ok`` (the tests assert that first). A claim
that reads period 20 is not evaluated (``None``) in runs shorter than 20 periods.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

VR, DIRECT, DIFF = "velocity_resolved", "direct", "diff"


@dataclass(frozen=True)
class Verdict:
    """A claim in one condition: ``holds`` True/False, or None (not evaluated), and why not."""

    holds: bool | None
    reason: str = ""


@dataclass(frozen=True)
class Outcome:
    """What the claims read from one condition: per method its ``status``, ``reason``, ``rms``
    (per period) and ``hysteresis``; ``periods`` is K."""

    runs: Mapping[str, Mapping[str, Any]]
    periods: int

    def missing(self, methods: Sequence[str]) -> Verdict | None:
        """A failing (or unevaluated) verdict if one of ``methods`` did not run or end ok."""
        for m in methods:
            r = self.runs.get(m)
            if r is None:
                return Verdict(None, f"{m} not run")
            if r["status"] != "ok":
                return Verdict(False, f"{m} {r['status']}: {r.get('reason') or ''}".strip())
        return None

    def rms(self, method: str) -> list[float]:
        return list(self.runs[method]["rms"])


def _short(periods: int, need: int) -> Verdict | None:
    return Verdict(None, f"needs {need} periods, ran {periods}") if periods < need else None


def _fails(parts: Sequence[tuple[bool, str]]) -> Verdict:
    bad = [text for ok, text in parts if not ok]
    return Verdict(not bad, "; ".join(bad))


def diff_best_at_20(o: Outcome) -> Verdict:
    """``test_tilted_compare_diff_beats_both_at_period_20``."""
    pre = o.missing((VR, DIRECT, DIFF)) or _short(o.periods, 20)
    if pre is not None:
        return pre
    vr, di, df = o.rms(VR)[19], o.rms(DIRECT)[19], o.rms(DIFF)[19]
    return _fails(
        [
            (df < di, f"rms_20 Diff {df:.3f} >= Direct {di:.3f} N"),
            (df < vr, f"rms_20 Diff {df:.3f} >= VR {vr:.3f} N"),
            (df < 0.5, f"rms_20 Diff {df:.3f} >= 0.5 N"),
        ]
    )


def learned_below_feedback(o: Outcome) -> Verdict:
    """``test_tilted_compare_learned_laws_end_below_feedback`` (60 → K periods)."""
    pre = o.missing((VR, DIRECT))
    if pre is not None:
        return pre
    vr, di = o.rms(VR), o.rms(DIRECT)
    if len(di) != o.periods or len(vr) != o.periods:
        return Verdict(False, f"ran {len(di)} of {o.periods} periods")
    k = o.periods
    return _fails([(di[-1] < vr[-1], f"rms_{k} Direct {di[-1]:.3f} >= VR {vr[-1]:.3f} N")])


def direct_learns_diff_faster(o: Outcome) -> Verdict:
    """``test_tilted_compare_direct_learns_and_diff_is_faster``."""
    pre = o.missing((DIRECT, DIFF)) or _short(o.periods, 20)
    if pre is not None:
        return pre
    di, df = o.rms(DIRECT), o.rms(DIFF)
    return _fails(
        [
            (di[19] < 0.5 * di[0], f"rms_20 Direct {di[19]:.3f} >= 0.5 rms_1 {di[0]:.3f} N"),
            (df[9] < 0.5 * di[9], f"rms_10 Diff {df[9]:.3f} >= 0.5 rms_10 Direct {di[9]:.3f} N"),
        ]
    )


def no_growth(method: str) -> Callable[[Outcome], Verdict]:
    """``test_tilted_compare_no_law_grows[method]`` (60 → K periods)."""

    def claim(o: Outcome) -> Verdict:
        pre = o.missing((method,)) or _short(o.periods, 20)
        if pre is not None:
            return pre
        r = o.rms(method)
        k = len(r)
        return _fails([(r[-1] <= r[19] + 0.2, f"rms_{k} {r[-1]:.3f} > rms_20 {r[19]:.3f} + 0.2 N")])

    claim.__name__ = f"no_growth_{method}"
    claim.__doc__ = f"``test_tilted_compare_no_law_grows[{method}]``."
    return claim


def hysteresis_ordering(o: Outcome) -> Verdict:
    """``test_tilted_hysteresis_ordering``."""
    pre = o.missing((VR, DIRECT, DIFF))
    if pre is not None:
        return pre
    h = {m: o.runs[m]["hysteresis"] for m in (VR, DIRECT, DIFF)}
    if any(v is None for v in h.values()):
        return Verdict(False, "hysteresis undefined (a stroke bin without samples)")
    hv, hi, hf = h[VR], h[DIRECT], h[DIFF]
    return _fails(
        [
            (hf <= hi, f"H Diff {hf:.3f} > Direct {hi:.3f} N"),
            (hi < hv, f"H Direct {hi:.3f} >= VR {hv:.3f} N"),
            (hv > 1.0, f"H VR {hv:.3f} <= 1 N"),
        ]
    )


CLAIMS: dict[str, Callable[[Outcome], Verdict]] = {
    "diff_best_at_20": diff_best_at_20,
    "learned_below_feedback": learned_below_feedback,
    "direct_learns_diff_faster": direct_learns_diff_faster,
    f"no_growth_{VR}": no_growth(VR),
    f"no_growth_{DIRECT}": no_growth(DIRECT),
    f"no_growth_{DIFF}": no_growth(DIFF),
    "hysteresis_ordering": hysteresis_ordering,
}
"""Every claim, by name, in the order of the tests."""


def judge(o: Outcome) -> dict[str, Verdict]:
    """Every claim of :data:`CLAIMS` in one condition."""
    return {name: claim(o) for name, claim in CLAIMS.items()}
