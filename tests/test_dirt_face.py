"""The flat pad on the dirt layer (``wiping.scene.dirt.FaceFootprint``, ``DirtMap.step_face``):
the wiped region is the face's contact patch, turned by the face's heading."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping.errors import ConfigError
from wiping.runner.dirt import replay, replay_series
from wiping.scene.dirt import CoverageParams, DirtMap, FaceFootprint, contact_data
from wiping.scene.face import DISC_RADIUS_M, FACE_HALF_X_M, FACE_HALF_Y_M, element_xy
from wiping.scene.surface import SurfaceParams

WORK = np.array([0.55, 0.0])
WIDE = 0.08
"""A pad radius for the grid's extent only: wide enough for the face turned by 90°."""
FULL = (1 << len(element_xy())) - 1


def line_path(half: float = 0.1, n: int = 400) -> np.ndarray:
    x = np.linspace(WORK[0] - half, WORK[0] + half, n)
    return np.stack([x, np.zeros(n)], axis=1)


def wipe_x(dirt: DirtMap, mask: int, yaw: float = 0.0, force: float = 6.0) -> None:
    face = FaceFootprint(element_xy())
    for x in np.arange(0.45, 0.65, 0.0005):
        dirt.step_face(face, np.array([x, 0.0, 0.35]), force, yaw, mask)


def test_the_footprint_splits_the_face_among_its_elements() -> None:
    face = FaceFootprint(element_xy())
    assert face.areas.sum() == pytest.approx(4 * FACE_HALF_X_M * FACE_HALF_Y_M)
    xy = element_xy()
    np.testing.assert_array_equal(face.elements(xy[:, 0], xy[:, 1]), np.arange(len(xy)))
    assert face.elements(np.array([FACE_HALF_X_M + 1e-4]), np.array([0.0]))[0] == -1
    again = FaceFootprint.from_params(face.params())
    np.testing.assert_array_equal(again.lookup, face.lookup)
    np.testing.assert_allclose(again.areas, face.areas)


def test_the_disc_footprint_splits_the_disc_among_its_elements() -> None:
    xy = element_xy("disc")
    face = FaceFootprint(xy, "disc")
    assert face.areas.sum() == pytest.approx(math.pi * DISC_RADIUS_M**2)
    assert np.all(face.areas > 0.0)
    np.testing.assert_array_equal(face.elements(xy[:, 0], xy[:, 1]), np.arange(len(xy)))
    off = DISC_RADIUS_M / math.sqrt(2.0) + 1e-4
    assert face.elements(np.array([off]), np.array([off]))[0] == -1  # the square's corner
    again = FaceFootprint.from_params(face.params())
    assert again.shape == "disc"
    np.testing.assert_array_equal(again.areas, face.areas)
    old = np.array([DISC_RADIUS_M, DISC_RADIUS_M, -1.0, 19.0])  # the 19-element disc's runs
    with pytest.raises(ConfigError) as err:
        FaceFootprint.from_params(old)
    assert str(err.value) == (
        "face_params describe a disc of 19 elements, radius 0.03 m; this version's disc has 7, "
        "radius 0.03 m (run it again)"
    )


def test_a_full_patch_wipes_the_face_width_at_the_preston_share() -> None:
    p = CoverageParams()
    dirt = DirtMap(p, WIDE, line_path(), WORK)
    wipe_x(dirt, FULL)
    g = dirt.grid
    i = int(np.argmin(np.abs(g.x - WORK[0])))
    inside = np.abs(g.y) < FACE_HALF_Y_M - g.cell
    outside = np.abs(g.y) > FACE_HALF_Y_M + g.cell
    # a cell is under the face for its 12 cm of sliding at p = F / (12 x 5 cm)
    expected = math.exp(-p.wear_m_per_n * 6.0 / (4 * FACE_HALF_X_M * FACE_HALF_Y_M) * 0.12)
    np.testing.assert_allclose(dirt.dirt[inside, i], expected, rtol=0.05)
    assert np.all(dirt.dirt[outside, :] == 1.0)


def test_an_edge_patch_wipes_only_its_edge_and_the_heading_turns_it() -> None:
    xy = element_xy()
    front = sum(1 << i for i in np.flatnonzero(xy[:, 1] > 0.0))  # the face's +y row only
    dirt = DirtMap(CoverageParams(), WIDE, line_path(), WORK)
    wipe_x(dirt, front)
    g = dirt.grid
    wiped = (dirt.dirt < 1.0).any(axis=1)
    # face y is the tool's -y: with heading 0, the face's +y row lies at world y < 0
    assert wiped[g.y < -0.02].any() and not wiped[g.y > 0.0].any()
    turned = DirtMap(CoverageParams(), WIDE, line_path(), WORK)
    wipe_x(turned, FULL, yaw=math.pi / 2)  # the face's 12 cm across the line
    band = (turned.dirt < 1.0).any(axis=1)
    assert band[np.abs(g.y) < FACE_HALF_X_M - g.cell].all()
    assert not band[np.abs(g.y) > FACE_HALF_X_M + g.cell].any()


def test_replay_wipes_the_recorded_patch_and_again_from_the_series() -> None:
    n = 400
    x = np.linspace(0.45, 0.65, n)
    series = {
        "t": np.arange(n) * 0.004,
        "period": np.repeat([1, 2], n // 2),
        "pad_center": np.stack([x, np.zeros(n), np.full(n, 0.355)], axis=1),
        "force_true": np.tile([0.0, 0.0, 6.0], (n, 1)),
        "face_yaw": np.zeros(n),
        "contact_patch": np.where(np.arange(n) < 300, float(FULL), 0.0),
    }
    contact, fn = contact_data(SurfaceParams(), series["pad_center"], series["force_true"])
    face = FaceFootprint(element_xy())
    args = (face, series["face_yaw"], series["contact_patch"])
    ticks = np.array([0, n - 1])
    out = replay(DirtMap(CoverageParams(), 0.025, line_path(), WORK), *(
        series["t"], series["period"], contact, fn, ticks, args
    ))  # fmt: skip
    direct = DirtMap(CoverageParams(), 0.025, line_path(), WORK)
    for c, f, m in zip(contact, fn, series["contact_patch"], strict=True):
        direct.step_face(face, c, float(f), 0.0, int(m))
    np.testing.assert_array_equal(out.arrays["dirt_final"], direct.dirt)
    beyond = direct.grid.x > x[300] + FACE_HALF_X_M + direct.grid.cell
    assert np.all(direct.dirt[:, beyond] == 1.0)  # no patch after tick 300: nothing wiped
    stored = {**series, **out.arrays, "dirt_face": face.params()}
    stored.update(contact_point=contact, normal_force=fn)
    np.testing.assert_array_equal(replay_series(stored, ticks), out.arrays["dirt_frames"])
