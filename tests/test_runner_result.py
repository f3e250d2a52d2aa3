"""The recorded series: rows grow past the nominal length without changing what was recorded."""

from __future__ import annotations

import numpy as np

from wiping.runner.result import SERIES_1D, SERIES_3D, Series
from wiping.scene.surface import SurfaceParams


def test_series_make_room_doubles_and_keeps_the_rows() -> None:
    s = Series(2)
    for i in range(5):
        s.make_room()
        s.data["t"][i] = i
        s.data["tool_pos"][i] = (i, 0.0, 0.0)
        s.data["period"][i] = i // 2
        s.n += 1
    assert s.data["t"].shape == (8,) and s.data["tool_pos"].shape == (8, 3)
    out = s.finish(SurfaceParams())
    np.testing.assert_array_equal(out["t"], np.arange(5.0))
    np.testing.assert_array_equal(out["period"], [0, 0, 1, 1, 2])
    assert out["period"].dtype == np.int64
    assert set(SERIES_1D) | set(SERIES_3D) | {"period"} <= set(out)
    assert "omega" in SERIES_1D and "dmp_pos" in SERIES_3D


def test_the_row_layout_holds_every_3d_series_and_starts_with_the_cells_state() -> None:
    from wiping.runner.result import ROW_3D, STATE_SIZE

    assert set(SERIES_3D) <= set(ROW_3D)
    # state_into writes seven 3-vectors at the head of the row, tool_omega among them
    assert ROW_3D.index("force_true") == STATE_SIZE // 3 - 1
    assert ROW_3D.index("tool_omega") < STATE_SIZE // 3
