"""The dirt layer (``wiping.scene.dirt``): the wear law, the grid, the target region, its keys."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wiping import ConfigError
from wiping.config.load import load_scenario
from wiping.scene.dirt import BAND_SHARE, CoverageParams, DirtMap, Grid

R = 0.025
WORK = np.array([0.55, 0.0])


def line_path(half: float = 0.1, n: int = 400) -> np.ndarray:
    x = np.linspace(WORK[0] - half, WORK[0] + half, n)
    return np.stack([x, np.zeros(n)], axis=1)


def wipe_line(dirt: DirtMap, force: float, step: float = 0.0005, half: float = 0.1) -> None:
    for x in np.arange(WORK[0] - half, WORK[0] + half + step / 2, step):
        dirt.step(np.array([x, 0.0, 0.35]), force)


def test_one_pass_removes_the_preston_share_along_its_centre_line() -> None:
    """A cell on the centre line is under the pad for 2r of sliding: d = exp(−k F / (π r²) · 2r)."""
    p = CoverageParams()
    dirt = DirtMap(p, R, line_path(), WORK)
    wipe_line(dirt, 6.0)
    i = int(np.argmin(np.abs(dirt.grid.x - WORK[0])))
    j = int(np.argmin(np.abs(dirt.grid.y)))
    expected = math.exp(-p.wear_m_per_n * 6.0 / (math.pi * R * R) * 2 * R)
    assert dirt.dirt[j, i] == pytest.approx(expected, rel=0.05)
    far = np.abs(dirt.grid.y - 0.0) > R + dirt.grid.cell
    assert np.all(dirt.dirt[far, :] == 1.0)  # beyond the pad nothing is wiped


def test_nothing_is_removed_below_the_minimum_force() -> None:
    dirt = DirtMap(CoverageParams(min_force_n=2.0), R, line_path(), WORK)
    wipe_line(dirt, 1.99)
    assert np.all(dirt.dirt == 1.0)
    assert dirt.coverage == 0.0


def test_non_finite_ticks_wipe_nothing() -> None:
    """A diverged run's last samples (NaN, huge) leave the layer as it was."""
    dirt = DirtMap(CoverageParams(min_force_n=0.0), R, line_path(), WORK)
    dirt.step(np.array([0.55, 0.0, 0.35]), 6.0)
    dirt.step(np.array([np.nan, 0.0, 0.35]), 6.0)
    dirt.step(np.array([0.56, 0.0, 0.35]), np.nan)
    dirt.step(np.array([1e300, 0.0, 0.35]), 6.0)
    dirt.step(np.array([1e300, 1e300, 0.35]), 6.0)
    dirt.step(np.array([0.57, 0.0, 0.35]), -3.0)  # pulling: nothing
    assert np.all(dirt.dirt == 1.0)


def test_the_clean_count_is_kept_incrementally_and_deterministically() -> None:
    runs = []
    for _ in range(2):
        dirt = DirtMap(CoverageParams(), R, line_path(), WORK)
        for _ in range(3):
            wipe_line(dirt, 6.0, step=0.0013)
        assert dirt.coverage == pytest.approx(dirt.target_coverage(), abs=1e-12)
        runs.append(dirt.dirt.copy())
    np.testing.assert_array_equal(runs[0], runs[1])
    assert 0.9 < dirt.coverage <= 1.0


def test_the_band_is_the_cells_near_the_path_and_the_rectangle_is_the_rectangle() -> None:
    band = DirtMap(CoverageParams(), R, line_path(), WORK)
    g = band.grid
    near = np.abs(g.y) <= BAND_SHARE * R
    inside = (g.x >= WORK[0] - 0.1) & (g.x <= WORK[0] + 0.1)
    np.testing.assert_array_equal(band.target[near][:, inside], True)
    assert not band.target[~near].any()
    rect = DirtMap(
        CoverageParams(region="rectangle", rectangle_m=(-0.05, 0.05, -0.02, 0.02)),
        R,
        line_path(),
        WORK,
    )
    assert rect.n_target == 20 * 8


def test_the_grid_window_covers_the_disk() -> None:
    g = Grid((0.0, 0.1, 0.0, 0.1), 0.005)
    assert (g.nx, g.ny) == (20, 20)
    i0, i1, j0, j1 = g.window(np.array([0.05, 0.05]), 0.012)
    assert g.x[i0] < 0.05 - 0.012 + 0.005 and g.x[i1 - 1] > 0.05 + 0.012 - 0.005
    assert (j0, j1) == (i0, i1)


@pytest.mark.parametrize(
    ("sets", "message"),
    [
        (["coverage.cell_m=0.0005"], "coverage.cell_m must be in [0.001, 0.04], got 0.0005"),
        (
            ["coverage.cell_m=0.03"],
            "coverage.cell_m must be in [0.001, 0.025] (at most tool.pad_radius_m), got 0.03",
        ),
        (["coverage.min_force_n=-1"], "coverage.min_force_n must be in [0, 50], got -1"),
        (["coverage.wear_m_per_n=0"], "coverage.wear_m_per_n must be in (0, 1], got 0"),
        (
            ["coverage.rectangle_m=[0.1, -0.1, 0, 0.1]"],
            "coverage.rectangle_m must be (u_min, u_max, v_min, v_max) with min < max, got "
            "(0.1, -0.1, 0.0, 0.1)",
        ),
        (
            ["coverage.rectangle_m=[-0.4, 0.1, 0, 0.1]"],
            "coverage.rectangle_m must be in [-0.25, 0.25], got -0.4",
        ),
    ],
)
def test_bad_coverage_input_gets_one_line_naming_the_key(sets: list[str], message: str) -> None:
    with pytest.raises(ConfigError) as exc:
        load_scenario("flat_acquire", sets)
    assert str(exc.value) == message
