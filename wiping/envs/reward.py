"""The terms of a step's reward (:mod:`wiping.envs.env`): each tick's relative force error and
contact loss, the growth of the dirt layer's clean share, and the penalty of a divergence."""

from __future__ import annotations

from typing import TYPE_CHECKING

from wiping.runner import ClosedLoop, Parts
from wiping.runner.dirt import dirt_map
from wiping.scene.dirt import DirtMap, contact_data

if TYPE_CHECKING:
    from wiping.config.scenario import Scenario
    from wiping.runner.result import Series
    from wiping.scene.surface import SurfaceParams

CONTACT_THRESHOLD_N = 0.05
"""A tick is in contact when the true normal force exceeds this (as in the run metrics), N."""


def tick_reward(loop: ClosedLoop) -> tuple[float, float]:
    """The force term −((F − F0)/F0)² of the tick just recorded, and 1 if it had no contact."""
    data, i = loop.series.data, loop.series.n - 1
    f = float(data["force_true"][i] @ loop.obs.direction)
    f0 = float(data["force_ref"][i])
    rel = (f - f0) / f0
    return -rel * rel, float(f <= CONTACT_THRESHOLD_N)


def divergence_cost(
    divergence_penalty: float | None, contact_loss_penalty: float, steps_left: int
) -> float:
    """What a diverging step costs: ``divergence_penalty``, or by default the reward of losing
    contact for the ``steps_left`` steps of the nominal episode (at least one)."""
    if divergence_penalty is not None:
        return divergence_penalty
    return (1.0 + contact_loss_penalty) * max(steps_left, 1)


class DirtWiping:
    """The episode's dirt layer, wiped with the true contact of the ticks recorded since the
    last call (the pad's foot point and the normal force, as a run's layer after it).

    Args:
        dirt: the episode's dirt layer (:func:`~wiping.runner.dirt.dirt_map`).
        surface: the table's surface.
    """

    def __init__(self, dirt: DirtMap, surface: SurfaceParams) -> None:
        self.dirt = dirt
        self.surface = surface
        self.next_tick = 0
        """The first recorded tick the dirt layer has not yet been wiped with."""

    def wipe(self, series: Series) -> float:
        """Wipe the layer with the ticks of ``series`` it has not seen; the growth of the target
        region's clean share (dirt below 0.1) they gave."""
        dirt = self.dirt
        before = dirt.coverage
        data, n, i0 = series.data, series.n, self.next_tick
        if n > i0:
            contact, fn = contact_data(
                self.surface, data["pad_center"][i0:n], data["force_true"][i0:n]
            )
            for c, f in zip(contact, fn, strict=True):
                dirt.step(c, float(f))
        self.next_tick = n
        return dirt.coverage - before


def dirt_wiping(scenario: Scenario, parts: Parts) -> DirtWiping | None:
    """The episode's dirt layer for a scenario with a ``coverage`` section, else ``None``."""
    if scenario.coverage is None:
        return None
    return DirtWiping(dirt_map(scenario, parts.demo), scenario.surface)


__all__ = ["CONTACT_THRESHOLD_N", "DirtWiping", "dirt_wiping", "divergence_cost", "tick_reward"]
