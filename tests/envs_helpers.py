"""What the tests of the Gymnasium environment share: a one-period scenario, a zero action, and a
rollout (the tests that use them skip without the optional extra 'rl')."""

from __future__ import annotations

from typing import Any

import numpy as np

SHORT = ["task.periods=1"]
ZERO = np.zeros(1, dtype=np.float32)


def rollout(e: Any, action: np.ndarray, steps: int | None = None) -> list[tuple]:
    """Step ``e`` with ``action`` until the episode ends or ``steps`` steps are taken."""
    out = []
    while steps is None or len(out) < steps:
        obs, r, term, trunc, info = e.step(action)
        out.append((obs, r, term, trunc, info))
        if term or trunc:
            break
    return out
