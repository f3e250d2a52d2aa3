"""The stages of a run, in order.

1. :func:`settle` (not recorded): the arm moves from ``home`` to the start pose — above the
   table, or in contact at the depth that gives about F0 — and holds it.
2. :func:`warm_up` (not recorded, batch-fitted DMPs only): one period along the fitted DMP with no
   law active, so that the arm and the DMP (which starts off its limit cycle) reach steady wiping.
3. :func:`demonstrate` (``task.demo = "online"``: ``task.demo_periods`` periods): the robot
   follows the demonstration while the DMP's x and y learn it through eqs. (6)–(9) (and an
   adaptive frequency oscillator finds its Ω); at the end they repeat what they learned, and the
   oscillator keeps its series as the stroke's template.
4. :func:`adapt` (periods 1..``task.periods``): the laws take their DOFs over
   (:meth:`~wiping.adaptation.base.AdaptationLaw.start`), then the robot follows the DMP, whose
   normal DOF the force law adapts and whose stroke DOF the coaching law reshapes (or the person,
   who may lead the tool for some periods, :mod:`wiping.person.tempo`; and, with an estimated
   normal,
   whose tilt DOFs the tilt laws learn).

The recorded stages run by periods of the DMP's phase (:meth:`ClosedLoop.period`): with a
constant Ω that is ``ticks_per_period`` ticks a period, with an oscillator as long as its phase
takes to turn.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from wiping.dmp.phase import AdaptiveFrequencyOscillator
from wiping.runner.assembly import Parts
from wiping.runner.loop import ClosedLoop

TWO_PI = 2.0 * math.pi
SETTLE_S = 1.5
"""Duration of the settle stage (s): ramp to the start pose, then hold."""
SETTLE_RAMP_SHARE = 0.6
"""Share of the settle stage spent ramping (the rest holds the start pose)."""

Progress = Callable[[float], None]
"""Called with the completed fraction (0..1) of the recorded ticks, about 100 times per run."""


def settle(parts: Parts) -> None:
    """Reset the cell and move the tool from ``home`` to the DMP's (or the demonstration's)
    first point (:meth:`~wiping.cell.WipingCell.move_to`, a smoothstep ramp), then hold it."""
    cell, dmp = parts.cell, parts.dmp
    cell.reset()
    first = dmp.y[:3].copy()  # the tilt DOFs (if any) start at 0: the target is (x, y, z)
    if parts.demo_ticks:
        first[:2] = parts.demo.sample(0.0)[0][:2]
    ramp = round(SETTLE_RAMP_SHARE * SETTLE_S / cell.task_dt)
    cell.move_to(first, ramp * cell.task_dt)
    for _ in range(round(SETTLE_S / cell.task_dt) - ramp):
        cell.set_target(first)
        cell.step_task()


def warm_up(parts: Parts, govern: Callable[[float], float] | None = None) -> None:
    """One period of phase along the fitted DMP with no law active (module docstring).

    The arm waits at rest on the DMP's first point, where the DMP's own velocity is the stroke's:
    so that the target does not jump to it in one tick, the phase speed ramps up linearly over the
    first quarter period (2R ticks, Ω_k = Ω (k + ½) / 2R, which advance the phase by Ω dt R) and
    the warm-up then runs at Ω until the phase has turned once, ending at phase 0 as before. In
    phase time the DMP is autonomous, so it stays on its limit cycle while Ω ramps. ``govern``
    (:meth:`ClosedLoop.govern <wiping.runner.loop.ClosedLoop.govern>`) gives the tempo governor's
    scale of the phase rate at a phase (none: 1): the warm-up also fills its table.
    """
    cell, dmp = parts.cell, parts.dmp
    omega, dt = dmp.omega, cell.task_dt
    ramp = 2 * (parts.ticks_per_period // 8)
    k, end = 0, dmp.phase_unwrapped + TWO_PI - 0.5 * omega * dt  # one turn, to half a tick
    while k < ramp or dmp.phase_unwrapped < end:
        dmp.omega = omega * min((k + 0.5) / ramp, 1.0) if k < ramp else omega
        s = 1.0 if govern is None else govern(dmp.phase)
        dmp.step(dt, rate=s)
        yd = dmp.yd * s
        if parts.frame is None:
            cell.set_target(dmp.y, yd)
        else:
            parts.frame.set_cell_target(cell, dmp.y, yd)
        cell.step_task()
        k += 1


def tick(loop: ClosedLoop, in_demo: bool = False) -> None:
    """One recorded tick as the stages run it: a stalled phase raises
    :class:`~wiping.errors.DivergenceError`, else :meth:`ClosedLoop.tick`."""
    loop.check_stall()
    loop.tick(in_demo)


def _ticks(loop: ClosedLoop, last_period: int, in_demo: bool, progress: Progress | None) -> None:
    """Tick until the DMP's phase enters period ``last_period + 1``."""
    total = loop.parts.n_ticks
    every = max(total // 100, 1)
    while loop.period() <= last_period:
        if progress is not None and loop.tick_index % every == 0:
            progress(min(loop.tick_index / total, 1.0))
        tick(loop, in_demo)


def demonstrate(loop: ClosedLoop, progress: Progress | None = None) -> None:
    """The online demonstration (module docstring); x and y repeat afterwards, an oscillator
    keeps its series as the template it locks to, and the person notes how their phase leads
    the DMP's (:meth:`wiping.person.tempo.PersonTempo.end_demonstration`)."""
    _ticks(loop, 0, True, progress)
    dmp = loop.parts.dmp
    dmp.set_mode([0, 1], "repeat")
    src = dmp.phase_source
    if isinstance(src, AdaptiveFrequencyOscillator):
        src.freeze_series()
    loop.parts.person.end_demonstration(loop.t, dmp.phase_unwrapped)


def start_adaptation(loop: ClosedLoop) -> None:
    """The start of :func:`adapt`: every law takes its DOF over, and the DMP's weights are kept
    as the period-0 snapshot."""
    parts = loop.parts
    for law in [*parts.laws, *parts.tilt_laws]:
        law.start(parts.dmp)
    loop.series.snapshot(0, parts.dmp.weights, parts.dmp.P)


def adaptation_done(loop: ClosedLoop) -> bool:
    """Whether the DMP's phase has left the last adaptation period, ``task.periods``."""
    return loop.period() > loop.parts.scenario.task.periods


def adapt(loop: ClosedLoop, progress: Progress | None = None) -> None:
    """The adaptation periods: :func:`start_adaptation`, then the loop runs (:func:`tick`) until
    :func:`adaptation_done`."""
    start_adaptation(loop)
    _ticks(loop, loop.parts.scenario.task.periods, False, progress)
