"""Shared fixtures: bundled scenarios are run once per test session and cached."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


@pytest.fixture(scope="session")
def scenario_path() -> Callable[[str], Path]:
    def get(name: str) -> Path:
        return SCENARIOS / f"{name}.toml"

    return get
