"""The tick's memory (wiping.control.workspace): one array per declared buffer, the reference's
fields as slices of refv, fixed sizes when shared, resizable when a component's own."""

from __future__ import annotations

import numpy as np
import pytest

from wiping.control import layout
from wiping.control.workspace import Dims, Workspace
from wiping.errors import ConfigError


def test_buffers_are_allocated_once_with_their_declared_shape_and_type() -> None:
    ws = Workspace(Dims(n=7, nv=8, steps=4, ns=1))
    assert "big" not in ws
    big = ws["big"]
    assert "big" in ws and ws["big"] is big
    assert big.shape == (7 * 2 + 1 + 12 + 7, 7) and big.dtype == np.float64
    assert ws["index_law"].dtype == np.intp and ws["index_law"].shape == (21,)
    assert ws["rows"].shape == (4, 23) and ws["z"].shape == (5, 6)
    assert ws["filter"].shape == (2, 5)
    owned = ws.owned()
    assert list(owned) == [b.name for b in layout.BUFFERS if b.kind != "port"]


def test_the_fields_of_the_reference_are_slices_of_refv() -> None:
    ws = Workspace(Dims(n=7, nv=8))
    refv = ws["refv"]
    start = 0
    for name, expr, _ in layout.REFERENCE:
        field = ws[name]
        size = layout.size(expr, ws.dims.values())
        assert np.shares_memory(field, refv) and field.size == size
        assert ws.field_span(name) == (start, start + size)
        start += size
    assert start == refv.size
    ws["x_ref"][:] = (1.0, 2.0, 3.0)
    lo, _ = ws.field_span("x_ref")
    np.testing.assert_array_equal(refv[lo : lo + 3], (1.0, 2.0, 3.0))


def test_ports_are_not_allocated() -> None:
    with pytest.raises(KeyError, match="no buffer 'ctrl' to allocate"):
        Workspace(Dims(n=7, nv=8))["ctrl"]


def test_a_shared_workspace_refuses_to_reallocate_a_private_one_does() -> None:
    shared = Workspace(Dims(n=7, nv=8, steps=4))
    with pytest.raises(ConfigError) as err:
        shared.reallocate("rows", 2)
    assert str(err.value) == "the tick's buffers are its cell's, for 4 physics steps a tick; got 2"
    own = Workspace.private(Dims(n=7, nv=8, steps=4))
    first = own["rows"]
    again = own.reallocate("rows", 2)
    assert again.shape == (2, 23) and own["rows"] is again and again is not first
