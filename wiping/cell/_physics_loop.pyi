"""Type stub of the C extension built from ``_physics_loop.c`` (see :mod:`.physics_loop`)."""

N_ADDRESSES: int
N_SIZES: int
N_SCALARS: int

class Loop:
    def __init__(
        self,
        addresses: tuple[int, ...],
        sizes: tuple[int, ...],
        scalars: tuple[float, ...],
        fatal: type[BaseException],
        keep: tuple[object, ...],
        /,
    ) -> None: ...
    def run(self, noise_row: int, dynamics: bool, /) -> int: ...

def contact_patch(
    efc_force: object,
    geom: object,
    efc_address: object,
    dim: object,
    pos: object,
    pair: object,
    elliptic: bool,
    xpos: object,
    xmat: object,
    forces: object,
    cop: object,
    share: float,
    min_force: float,
    /,
) -> tuple[float, int]: ...
