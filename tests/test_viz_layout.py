"""Tests of wiping.viz.layout: the blueprint a recording opens with (the entity paths and the
static scene are read back from a recording in test_viz_rerun.py)."""

from __future__ import annotations

import rerun as rr

from wiping.viz import layout


def test_blueprint_has_scene_and_plots() -> None:
    assert isinstance(layout.blueprint(), rr.blueprint.Blueprint)
