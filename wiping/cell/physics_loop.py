"""The physics-rate part of a task tick in compiled code: :class:`PhysicsLoop`.

After the IK and the setpoint of a tick (:meth:`WipingCell.step_task
<wiping.cell.WipingCell.step_task>`), with the default linearised torque law and dynamic
projector, a tick is::

    set_tick                          ImpedanceReference.set_tick: the tick's reference, M q̈_ref
    mj_step1
    update_dynamics                   CartesianImpedance.update_dynamics: Λ, D, Nᵀ, D_n
                                      (every control.dynamics_every ticks)
    linearize                         CartesianImpedance.linearize: J, J̇, the law's matrix P
    for each of the tick's s physics steps i:
        mj_step1                      (i > 0)
        τ_i = Pᵀ [q; q̇; b; u_i]       CartesianImpedance.compute_linearized
        mj_step2
        F/T sample i                  FTSensor.record
        the watch of step i           the joints' speeds, the torques (wiping.cell.monitor)
    the tick's F/T estimate           FTSensor.process: weight compensation, noise, low-pass
    the stability check               WipingCell._check (a pre-check)
    the kinematics of the new state   what the recording reads

a fixed sequence of MuJoCo calls and small products (23 × 7, 16 × 6, ...): a few microseconds
of arithmetic, which the Python calls around it (a dozen MuJoCo calls through the bindings and
some thirty NumPy calls per tick) cost several times over. :class:`~wiping.cell.loop.PythonLoop`
runs the same tick with the Python methods, the reference; this runs it in C (the extension
``wiping.cell._physics_loop``, built with the package from ``_physics_loop.c``), one call per
tick, on the same memory: the buffers of the tick's :class:`~wiping.control.workspace.Workspace`,
which the impedance and the sensor compute in, and the ports of ``mjData`` they read. Every
buffer is declared once, in :mod:`wiping.control.layout`, which also generates the C code's
enums; here each is checked for type, layout and shape before its address is handed over. The
noise is still drawn by the sensor's generator, in the same batches. The check in C only decides
whether the cell's own check must run (a MuJoCo warning, a non-finite velocity, a force near or
above the limit); that one words the reason.

The C code knows nothing of MuJoCo's structures: it calls the functions of
:data:`~wiping.control.layout.FUNCTIONS` (signatures unchanged through MuJoCo 3 and 4; the
diagonal of ``M`` it takes as ``M e_i``, exactly, not from ``mj_fullM``, whose arguments changed)
of the ``libmujoco`` the ``mujoco`` package loaded, at addresses resolved by :mod:`ctypes`, on the
bindings' ``mjModel``/``mjData`` addresses. A MuJoCo error inside them is raised as
:class:`mujoco.FatalError` with MuJoCo's message, as the bindings raise it, and a Python callback's
own exception (``mjcb_*``) as itself. For that the module puts its handler in MuJoCo's legacy
global ``mju_user_error`` once, keeping the one it replaces: MuJoCo consults it only outside the
bindings' calls (they set a thread-local handler of their own), and outside the C loop it hands an
error on to the replaced handler, or prints it and exits as MuJoCo does without one. The built
extension carries the declaration it was built from (``LAYOUT``): a build of another is not used.

The two ticks compute the same numbers but for the order of the sums in the products (NumPy's
BLAS and the C loops add the terms in different orders) and the elimination that inverts the 6 × 6
``J M⁻¹ Jᵀ`` (LAPACK's LU in NumPy, Gauss-Jordan with partial pivoting here): the state after
1.7 s of ticks, the last second wiping in contact, agrees to 4e-12 of its range, for three
controller and sensor configurations (``tests/test_physics_loop.py``), and all 1404 figures of
``wiping run tilted_compare`` (60 periods, three laws) to 5.8e-12 relative.
"""

from __future__ import annotations

import ctypes
import functools
import math
from pathlib import Path

import mujoco
import numpy as np

from wiping.control import layout
from wiping.control.impedance import CartesianImpedance
from wiping.control.sensor import FTSensor
from wiping.control.setpoint import SetpointPair
from wiping.control.workspace import Workspace

try:
    from wiping.cell import _physics_loop
except ImportError:  # pragma: no cover - the package was installed without its C extension
    _physics_loop = None  # type: ignore[assignment]


@functools.cache
def _mujoco_library() -> ctypes.CDLL | None:
    """The ``libmujoco`` shared library of the ``mujoco`` package (already loaded by it)."""
    folder = Path(mujoco.__file__).parent
    for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll"):
        for path in sorted(folder.glob(pattern)):
            try:
                return ctypes.CDLL(str(path))
            except OSError:  # pragma: no cover - a file of that name that does not load
                continue
    return None  # pragma: no cover - a layout of the mujoco package not seen yet


def _buffer_address(a: np.ndarray) -> int:
    return int(a.__array_interface__["data"][0])


def check_buffers(buffers: dict[str, np.ndarray], workspace: Workspace) -> None:
    """Every buffer as the C loop reads it: of its declared type, C-contiguous and of its
    declared shape at the workspace's sizes (a port of unstated length: 1-D, contiguous, or for
    ``warnings`` a strided int32 view); the gathers' indices inside their spans.

    Raises:
        ValueError: naming the first buffer that is not.
    """
    for b in layout.BUFFERS:
        a = buffers[b.name]
        if a.dtype != np.dtype(b.dtype):
            raise ValueError(f"{b.name} must be of type {b.dtype}, got {a.dtype}")
        if b.shape == ("-1",):
            ok = a.ndim == 1 and (b.name == "warnings" or a.strides == (a.itemsize,))
        else:
            ok = a.flags.c_contiguous and a.shape == workspace.dims.shape(b.name)
        if not ok:
            raise ValueError(
                f"{b.name} must be a C-contiguous {b.dtype} array of shape {b.shape} at "
                f"{workspace.dims}, got {a.shape}"
            )
    for index, span in (
        ("index_law", "span_law"),
        ("index_rec", "span_rec"),
        ("tick_index", "stacked"),
    ):
        i, sp = buffers[index], buffers[span]
        if i.size and not (int(i.min()) >= 0 and int(i.max()) < sp.size):
            raise ValueError(f"{index} points outside {span}")


class PhysicsLoop:
    """The compiled tick of one cell (module docstring), on the workspace its impedance and
    sensor share; :func:`compiled_loop` makes it where it can be used.

    Raises:
        ValueError: it cannot be used (:func:`why_not`'s reason) or a buffer is not as the C code
            reads it.
    """

    refreshes_kinematics = True
    """The tick ends with the kinematics of the new state computed (what the recording reads)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        impedance: CartesianImpedance,
        sensor: FTSensor,
        setpoints: SetpointPair,
        steps: int,
        interpolate: bool = True,
        force_limit_n: float = math.inf,
    ) -> None:
        reason = why_not(impedance, sensor, steps)
        lib = _mujoco_library()
        if reason is not None or lib is None:
            raise ValueError(reason)
        self.steps = steps
        self._sensor = sensor
        ws = impedance.workspace
        index, coef = impedance.reference.tick_map(setpoints.layout, steps, interpolate)
        ws["tick_index"][...] = index
        ws["tick_coef"][...] = coef
        ports = {"qvel": data.qvel, "warnings": data.warning.number, "stacked": setpoints.stacked}
        buffers = {**ws.owned(), **impedance.ports(), **sensor.ports(), **ports}
        check_buffers(buffers, ws)
        fn = ctypes.c_void_p
        handles = {
            **{name: ctypes.cast(getattr(lib, name), fn).value for name in layout.FUNCTIONS},
            "mju_user_error": ctypes.addressof(fn.in_dll(lib, "mju_user_error")),
            "model": model._address,
            "data": data._address,
        }
        addresses = {**handles, **{name: _buffer_address(a) for name, a in buffers.items()}}
        dims = ws.dims.values()
        warnings = buffers["warnings"]
        sizes = {
            **dims, "site": impedance.site_id, "body": impedance.site_body, "n_in": 3 * dims["n"],
            "n_rec": 15, "noisy": int(sensor.noisy), "nwarning": warnings.size,
            "warning_stride": warnings.strides[0], "feedforward": int(impedance.feedforward),
        }  # fmt: skip
        scalars = {
            "h": float(model.opt.timestep), "force_limit_sq": force_limit_n**2,
            "reg": impedance.regularization, "dn_scale": impedance.nullspace_damping_scale,
        }  # fmt: skip
        self._loop = _physics_loop.Loop(
            tuple(int(addresses[k] or 0) for k in layout.addresses()),
            tuple(int(sizes[k]) for k in layout.SIZES),
            tuple(float(scalars[k]) for k in layout.SCALARS),
            mujoco.FatalError,
            (model, data, lib, *buffers.values()),
        )
        self._run = self._loop.run

    def run(self, dynamics: bool) -> bool:
        """The tick after its IK and :meth:`~wiping.control.setpoint.SetpointPair.advance`: the
        impedance reference, ``mj_step1``, the refresh of ``Λ``, ``D``, ``Nᵀ`` (if
        ``dynamics``), the linearisation, the :attr:`steps` physics steps, the F/T processing and
        the kinematics refresh (module docstring). Returns whether the cell's stability check
        could fail (a MuJoCo warning, a non-finite velocity or a force near or above the limit):
        the cell then runs it.

        Raises:
            mujoco.FatalError: MuJoCo raised an error in a step (its message).
        """
        return bool(self._run(self._sensor.noise_row(self.steps), dynamics))


def compiled_loop(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    impedance: CartesianImpedance,
    sensor: FTSensor,
    setpoints: SetpointPair,
    steps: int,
    interpolate: bool = True,
    force_limit_n: float = math.inf,
) -> tuple[PhysicsLoop | None, str]:
    """The compiled loop for this cell, or ``None`` with the reason it cannot be used."""
    try:
        loop = PhysicsLoop(
            model, data, impedance, sensor, setpoints, steps, interpolate, force_limit_n
        )
    except ValueError as exc:  # why_not's reason, or a buffer the C loop cannot take as it is
        return None, str(exc)
    return loop, ""


def why_not(impedance: CartesianImpedance, sensor: FTSensor, steps: int) -> str | None:
    """Why the compiled loop cannot run ticks of ``steps`` physics steps with this impedance and
    sensor (``None``: it can)."""
    if _physics_loop is None:
        return "the extension wiping.cell._physics_loop is not built (reinstall the package)"
    if getattr(_physics_loop, "LAYOUT", None) != layout.layout():
        return "the built extension is of another _physics_loop.c (rebuild: pip install -e .)"
    lib = _mujoco_library()
    if lib is None:
        return "libmujoco was not found in the mujoco package"
    missing = [f for f in (*layout.FUNCTIONS, "mju_user_error") if not hasattr(lib, f)]
    if missing:
        return f"libmujoco {mujoco.__version__} lacks {', '.join(missing)}"
    if not (impedance.gathered and impedance.mujoco_clamps):
        return "the impedance's state is not gathered by index or MuJoCo does not clamp ctrl"
    if not impedance.dynamic_projector:
        return 'the projector is "pseudoinverse" (the loop implements the "dynamic" one)'
    if not sensor.gathered:
        return "the F/T reading is not gathered by index"
    if sensor.workspace is not impedance.workspace or not impedance.workspace.shared:
        return "the impedance and the sensor do not share the tick's workspace"
    if impedance.workspace.dims.steps != steps:
        return f"the workspace is for ticks of {impedance.workspace.dims.steps} steps, not {steps}"
    return None


__all__ = ["PhysicsLoop", "check_buffers", "compiled_loop", "why_not"]
