"""The memory of a cell's physics ticks: one array per buffer of :mod:`wiping.control.layout`.

A :class:`Workspace` is made for the sizes of one cell (:class:`Dims`) and allocates each
buffer the first time it is asked for (zeros, of its declared shape and type); the fields of the
reference vector are slices of ``refv``. The impedance and the sensor of the cell compute in it,
and both ticks of :mod:`wiping.cell.loop` run on it, so that the Python and the compiled tick
see the same memory and either may run any tick. A component made without a workspace gets one
of its own (:meth:`Workspace.private`), which it may resize; a shared one has fixed sizes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wiping.control import layout
from wiping.errors import ConfigError

_BY_NAME = {b.name: b for b in layout.BUFFERS}


@dataclass(frozen=True)
class Dims:
    """The sizes of :data:`wiping.control.layout.DIMENSIONS` for one cell.

    Attributes:
        n: the arm's joints.
        nv: the model's degrees of freedom.
        steps: physics steps per task tick.
        ns: the F/T filter's states.
    """

    n: int
    nv: int
    steps: int = 1
    ns: int = 0

    def values(self) -> dict[str, int]:
        """Every dimension by name, ``nref`` and ``noise_rows`` included."""
        return {
            "n": self.n,
            "nv": self.nv,
            "steps": self.steps,
            "ns": self.ns,
            "nref": layout.reference_size(self.n, self.nv),
            "noise_rows": layout.NOISE_BATCH,
        }

    def shape(self, name: str) -> tuple[int, ...]:
        """The shape of buffer ``name`` at these sizes."""
        dims = self.values()
        return tuple(layout.size(expr, dims) for expr in _BY_NAME[name].shape)


class Workspace:
    """The buffers of one cell's ticks, by name (module docstring).

    Args:
        dims: the cell's sizes.
        shared: whether several components (and a loop) use it: then no buffer is ever
            allocated anew (:meth:`reallocate` refuses), so that every view of it stays valid.
    """

    def __init__(self, dims: Dims, *, shared: bool = True) -> None:
        self.dims = dims
        self.shared = shared
        self._arrays: dict[str, np.ndarray] = {}

    @classmethod
    def private(cls, dims: Dims) -> Workspace:
        """A workspace for one component alone (it may :meth:`reallocate` its buffers)."""
        return cls(dims, shared=False)

    def __getitem__(self, name: str) -> np.ndarray:
        """Buffer ``name`` (allocated on first use)."""
        a = self._arrays.get(name)
        if a is None:
            a = self._arrays[name] = self._allocate(name)
        return a

    def __contains__(self, name: str) -> bool:
        """Whether buffer ``name`` has been allocated."""
        return name in self._arrays

    def _allocate(self, name: str, steps: int | None = None) -> np.ndarray:
        b = _BY_NAME.get(name)
        if b is None or b.kind == "port":
            raise KeyError(f"no buffer {name!r} to allocate in the tick's layout")
        if b.kind == "field":
            start, stop = self.field_span(name)
            return self["refv"][start:stop]
        dims = self.dims if steps is None else Dims(self.dims.n, self.dims.nv, steps, self.dims.ns)
        return np.zeros(dims.shape(name), dtype=np.dtype(b.dtype))

    def field_span(self, name: str) -> tuple[int, int]:
        dims, start = self.dims.values(), 0
        for field, expr, _ in layout.REFERENCE:
            stop = start + layout.size(expr, dims)
            if field == name:
                return start, stop
            start = stop
        raise KeyError(name)  # pragma: no cover - a field is in REFERENCE

    def reallocate(self, name: str, steps: int) -> np.ndarray:
        """Buffer ``name`` anew, zeros, for ticks of ``steps`` physics steps (a private
        workspace only).

        Raises:
            ConfigError: the workspace is shared (its sizes are its cell's).
        """
        if self.shared:
            raise ConfigError(
                f"the tick's buffers are its cell's, for {self.dims.steps} physics steps a "
                f"tick; got {steps}"
            )
        a = self._arrays[name] = self._allocate(name, steps)
        return a

    def owned(self) -> dict[str, np.ndarray]:
        """Every buffer that is not a port, by name, in the layout's order (allocating those not
        used yet)."""
        return {b.name: self[b.name] for b in layout.BUFFERS if b.kind != "port"}
