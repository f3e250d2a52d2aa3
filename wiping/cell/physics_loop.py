"""The physics-rate part of a task tick in compiled code, with the Python methods as the reference.

:meth:`WipingCell.step_task <wiping.cell.WipingCell.step_task>` runs the IK and the setpoint in
Python. What follows, with the default linearised torque law and dynamic projector, is::

    set_tick                          CartesianImpedance.set_tick: the tick's reference, M q̈_ref
    mj_step1
    update_dynamics                   CartesianImpedance.update_dynamics: Λ, D, Nᵀ, D_n
                                      (every control.dynamics_every ticks)
    linearize                         CartesianImpedance.linearize: J, J̇, the law's matrix P
    for each of the tick's s physics steps i:
        mj_step1                      (i > 0)
        τ_i = Pᵀ [q; q̇; b; u_i]       CartesianImpedance.compute_linearized
        mj_step2
        F/T sample i                  FTSensor.record
    the tick's F/T estimate           FTSensor.process: weight compensation, noise, low-pass
    the stability check               WipingCell._check
    the kinematics of the new state   WipingCell._refresh (what the recording reads)

a fixed sequence of MuJoCo calls and small products (23 × 7, 16 × 6, ...) on preallocated
buffers: a few microseconds of arithmetic, which the Python calls around it (a dozen MuJoCo calls
through the bindings and some thirty NumPy calls per tick, each with its argument handling) cost
several times over. :class:`PhysicsLoop` runs it in C (the extension
``wiping.cell._physics_loop``, built with the package from ``_physics_loop.c``), one call per
tick, on the buffers the Python methods use, which they hand over by name
(:meth:`~wiping.control.impedance.CartesianImpedance.linearized_buffers`,
:meth:`~wiping.control.sensor.FTSensor.kernel_buffers`) and which are checked for type, layout
and shape (:data:`ADDRESSES`). The noise is still drawn by the sensor's generator, in the same
batches. The check in C only decides whether the cell's own check must run (a MuJoCo warning, a
non-finite velocity, a force near or above the limit); that one words the reason.

The C code knows nothing of MuJoCo's structures: it calls the functions of :data:`FUNCTIONS`
(``mj_step1``, ``mj_jacSite``, ``mj_solveM``, ``mj_mulM``, ...; signatures unchanged through
MuJoCo 3 and 4; the diagonal of ``M`` it takes as ``M e_i``, exactly, not from
``mj_fullM``, whose arguments changed) of the
``libmujoco`` the ``mujoco`` package loaded, at addresses resolved by :mod:`ctypes`, on the
bindings' ``mjModel``/``mjData`` addresses. A MuJoCo error inside them is raised as
:class:`mujoco.FatalError` with MuJoCo's message, as the bindings raise it, and a Python callback's
own exception (``mjcb_*``) as itself. For that the module puts its handler in MuJoCo's legacy
global ``mju_user_error`` once, keeping the one it replaces: MuJoCo consults it only outside the
bindings' calls (they set a thread-local handler of their own), and outside the C loop it hands an
error on to the replaced handler, or prints it and exits as MuJoCo does without one. (A global log
handler installed with ``mju_setLogHandler`` would take the errors first.) The built extension
carries the names of what it is handed (:func:`layout`): a build of another ``_physics_loop.c``
is not used.

The two paths compute the same numbers but for the order of the sums in the products (NumPy's
BLAS and the C loops add the terms in different orders) and the elimination that inverts the 6 × 6
``J M⁻¹ Jᵀ`` (LAPACK's LU in NumPy, Gauss-Jordan with partial pivoting here): the state after
1.7 s of ticks, the last second wiping in contact, agrees to 4e-12 of its range, for three
controller and sensor configurations (``tests/test_physics_loop.py``), and all 1404 figures of
``wiping run tilted_compare`` (60 periods, three laws) to 5.8e-12 relative.

A cell's ``physics_loop`` argument (:class:`~wiping.cell.WipingCell`), or else
``WIPING_PHYSICS_LOOP`` in the environment, chooses: ``"python"`` the Python methods,
``"compiled"`` the C loop (an error if it cannot be used), ``"auto"`` (the default) the C loop
where it can be used: the extension is built, ``libmujoco`` is found, the torque law is the
linearised one (``control.torque_law = "linearized"``, the default), the projector the dynamic one
(``control.projector``, the default), the buffers are gathered by index and MuJoCo clamps ``ctrl``
itself (the error says which is missing).
"""

from __future__ import annotations

import ctypes
import functools
import logging
import math
import os
from pathlib import Path

import mujoco
import numpy as np

from wiping.control.impedance import CartesianImpedance
from wiping.control.sensor import NOISE_BATCH, FTSensor
from wiping.control.setpoint import SetpointPair
from wiping.errors import ConfigError

try:
    from wiping.cell import _physics_loop
except ImportError:  # pragma: no cover - the package was installed without its C extension
    _physics_loop = None  # type: ignore[assignment]

_log = logging.getLogger(__name__)

ENV = "WIPING_PHYSICS_LOOP"
CHOICES: tuple[str, ...] = ("auto", "compiled", "python")


def choice(wanted: str | None = None) -> str:
    """``wanted`` if given, else the loop asked for by :data:`ENV` (``"auto"`` when unset).

    Raises:
        ConfigError: ``wanted`` or the variable is not one of :data:`CHOICES`.
    """
    if wanted is not None:
        if wanted not in CHOICES:
            raise ConfigError(f"physics_loop must be one of {', '.join(CHOICES)}, got {wanted!r}")
        return wanted
    value = os.environ.get(ENV, "auto").strip().lower() or "auto"
    if value not in CHOICES:
        raise ConfigError(f"{ENV} must be one of {', '.join(CHOICES)}, got {value!r}")
    return value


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


FUNCTIONS: tuple[str, ...] = (
    "mj_step1", "mj_step2", "mj_jacSite", "mj_jacDot", "mj_solveM", "mj_mulM", "mj_kinematics",
    "mj_comPos", "mj_comVel",
)  # fmt: skip
"""The MuJoCo functions the C loop calls (their signatures unchanged through MuJoCo 3 and 4)."""
ADDRESSES: tuple[str, ...] = (
    *FUNCTIONS, "mju_user_error", "model", "data",
    "jdj", "big", "qn", "coef", "mrot", "xmat", "x_ref", "xpos", "ev2", "g", "uext", "kdx6", "f",
    "pt", "rows", "span_law", "index_law", "ctrl",
    "x_minv", "a6", "lam", "d_scale", "d6", "y", "n_t", "mfull", "kndn", "stacked", "tick_index",
    "tick_coef", "refv", "mqdd", "qdd", "bqd", "tff",
    "rec", "span_rec", "index_rec", "mest", "z", "noise", "filter", "out", "raw", "xmat9",
    "wrench",
    "warnings", "qvel",
)  # fmt: skip
"""What the C loop is handed, by address, in its order (``_physics_loop.c``'s ``A_*``)."""
SIZES: tuple[str, ...] = (
    "n", "nv", "site", "body", "steps", "n_in", "n_rec", "ns", "noisy", "noise_rows", "nwarning",
    "warning_stride", "nref", "feedforward",
)  # fmt: skip
"""Its integers, in order (``S_*``)."""
SCALARS: tuple[str, ...] = ("h", "force_limit_sq", "reg", "dn_scale")
"""Its floats, in order (``D_*``)."""


def layout() -> str:
    """The names of :data:`ADDRESSES`, :data:`SIZES` and :data:`SCALARS` as the C code's
    ``LAYOUT`` spells them: a build whose ``LAYOUT`` differs is of another ``_physics_loop.c``."""
    return ";".join(",".join(names) for names in (ADDRESSES, SIZES, SCALARS))


def _address(a: np.ndarray) -> int:
    return int(a.__array_interface__["data"][0])


def _shapes(n: int, nv: int, steps: int, ns: int, nref: int) -> dict[str, tuple[int, ...]]:
    """The shape every float64 buffer must have (``rows``, ``rec`` and ``z``: at least)."""
    g0 = 2 * n + 1
    return {
        "x_minv": (6, nv), "a6": (6, 6), "lam": (6, 6), "d_scale": (6,), "d6": (6,), "y": (6, nv),
        "n_t": (n, n), "mfull": (nv, nv), "kndn": (2, n, 1), "tick_coef": (2, nref),
        "refv": (nref,), "mqdd": (nv,), "qdd": (nv,), "bqd": (n,), "tff": (n,),
        "jdj": (12, nv), "big": (g0 + 12 + n, n), "qn": (2 * n, 6 + n), "coef": (12, 2),
        "mrot": (3, 9), "xmat": (9,), "x_ref": (3,), "xpos": (3,), "ev2": (12,), "g": (6, 12),
        "uext": (2, g0 + 12), "kdx6": (6,), "f": (6,), "pt": (3 * n + 2, n),
        "rows": (steps, 3 * n + 2), "ctrl": (n,), "rec": (steps, 16), "mest": (16, 6),
        "z": (ns + steps, 6), "filter": (ns + 1, ns + steps), "out": (ns + 1, 6), "raw": (6,),
        "xmat9": (9,), "wrench": (6,), "qvel": (nv,), "noise": (NOISE_BATCH, 6),
    }  # fmt: skip


def _check_buffers(
    buffers: dict[str, np.ndarray], n: int, nv: int, steps: int, ns: int, nref: int
) -> None:
    """Every buffer as the C loop reads it: float64, C-contiguous, of its shape (at least
    ``steps`` rows where the number of steps sets it); the gathers' indices inside their spans.

    Raises:
        ValueError: naming the first buffer that is not.
    """
    at_least = ("rows", "rec", "z")
    for name, shape in _shapes(n, nv, steps, ns, nref).items():
        a = buffers[name]
        ok = a.dtype == np.float64 and a.flags.c_contiguous and a.ndim == len(shape)
        if ok and name in at_least:
            ok = a.shape[0] >= shape[0] and a.shape[1:] == shape[1:]
        elif ok:
            ok = a.shape == shape
        if not ok:
            raise ValueError(f"{name} must be a C-contiguous float64 array of shape {shape}")
    for index, span in (
        ("index_law", "span_law"),
        ("index_rec", "span_rec"),
        ("tick_index", "stacked"),
    ):
        i, sp = buffers[index], buffers[span]
        if i.dtype != np.intp or not i.flags.c_contiguous or sp.strides != (8,):
            raise ValueError(f"{index} must be a contiguous index into a contiguous span")
        if i.size and not (int(i.min()) >= 0 and int(i.max()) < sp.size):
            raise ValueError(f"{index} points outside {span}")
    if buffers["index_law"].size != 3 * n or buffers["index_rec"].size != 15:
        raise ValueError("the gathers must read (q, q̇, qfrc_bias) and (f, τ, R)")
    if buffers["tick_index"].shape != (2, nref):
        raise ValueError(f"tick_index must have the shape (2, {nref})")


class PhysicsLoop:
    """The compiled physics steps of one cell's ticks of ``steps`` physics steps (module
    docstring); :func:`compiled_loop` makes it, or falls back to Python where it cannot be used."""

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
        self.steps = steps
        self._parts = (model, data, impedance, sensor)
        self._setpoints = setpoints
        self._interpolate = interpolate
        self._force_limit_sq = force_limit_n**2
        self._bind()

    def _bind(self) -> None:
        """Make the C loop on the current buffers of the impedance and the sensor.

        Raises:
            ValueError: the loop cannot be used (:func:`why_not`'s reason) or a buffer is not as
                the C code reads it.
        """
        model, data, imp, sensor = self._parts
        steps = self.steps
        reason = why_not(imp, sensor, steps)
        law, rec = imp.linearized_buffers(steps), sensor.kernel_buffers(steps)
        dyn, lib = imp.dynamics_buffers(), _mujoco_library()
        if reason is not None or law is None or rec is None or dyn is None or lib is None:
            raise ValueError(reason)
        tick = imp.tick_buffers(self._setpoints, steps, self._interpolate)
        warnings = data.warning.number  # a strided view of mjData's int counters
        buffers = {**law, **dyn, **tick, **rec, "qvel": data.qvel}
        n, nv, ns, nref = imp.n, model.nv, sensor.filter_states, tick["refv"].size
        _check_buffers(buffers, n, nv, steps, ns, nref)
        if warnings.dtype != np.int32 or warnings.ndim != 1:
            raise ValueError("data.warning.number must be a 1-D int32 view")
        fn = ctypes.c_void_p
        functions = {name: ctypes.cast(getattr(lib, name), fn).value for name in FUNCTIONS}
        addresses = {
            **functions,
            "mju_user_error": ctypes.addressof(fn.in_dll(lib, "mju_user_error")),
            "model": model._address,
            "data": data._address,
            **{name: _address(a) for name, a in buffers.items()},
            "warnings": _address(warnings),
        }
        sizes = {
            "n": n, "nv": nv, "site": imp.site_id, "body": imp.site_body, "steps": steps,
            "n_in": 3 * n, "n_rec": 15, "ns": ns, "noisy": int(sensor.noisy),
            "noise_rows": buffers["noise"].shape[0], "nwarning": warnings.size,
            "warning_stride": warnings.strides[0], "nref": nref,
            "feedforward": int(imp.feedforward),
        }  # fmt: skip
        scalars = {
            "h": float(model.opt.timestep), "force_limit_sq": self._force_limit_sq,
            "reg": imp.regularization, "dn_scale": imp.nullspace_damping_scale,
        }  # fmt: skip
        self._loop = _physics_loop.Loop(
            tuple(int(addresses[k] or 0) for k in ADDRESSES),
            tuple(int(sizes[k]) for k in SIZES),
            tuple(float(scalars[k]) for k in SCALARS),
            mujoco.FatalError,
            (model, data, lib, warnings, *buffers.values()),
        )
        self._run = self._loop.run
        self._buffers = (buffers["rows"], buffers["rec"], buffers["z"])

    def run(self, dynamics: bool) -> bool:
        """The tick after its IK and :meth:`~wiping.control.setpoint.SetpointPair.advance`: the
        impedance reference, ``mj_step1``, the refresh of ``Λ``, ``D``, ``Nᵀ`` (if
        ``dynamics``), the linearisation, the :attr:`steps` physics steps, the F/T processing and
        the kinematics refresh (module docstring). If the impedance or the sensor has reallocated
        its buffers since the last tick (a ``linearize`` or ``resize`` for another number of
        steps), the loop is first made anew on the new ones. Returns whether the cell's
        stability check could fail (a MuJoCo warning, a non-finite velocity or a force near or
        above the limit): the cell then runs it.

        Raises:
            mujoco.FatalError: MuJoCo raised an error in a step (its message).
        """
        rows, rec, z = self._buffers
        _, _, imp, sensor = self._parts
        if imp._rows is not rows or sensor._rec is not rec or sensor._Z is not z:
            self._bind()
        return bool(self._run(sensor.noise_row(self.steps), dynamics))


def compiled_loop(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    impedance: CartesianImpedance,
    sensor: FTSensor,
    setpoints: SetpointPair,
    steps: int,
    interpolate: bool = True,
    wanted: str | None = None,
    force_limit_n: float = math.inf,
) -> PhysicsLoop | None:
    """The compiled loop for this cell, or ``None`` for the Python loop: as ``wanted``
    (one of :data:`CHOICES`), by default as :data:`ENV` says.

    Raises:
        ConfigError: ``wanted`` or :data:`ENV` is not a choice, or it is ``"compiled"`` and the
            compiled loop cannot be used (the message says why).
    """
    wanted = choice(wanted)
    if wanted == "python":
        return None
    try:
        return PhysicsLoop(
            model, data, impedance, sensor, setpoints, steps, interpolate, force_limit_n
        )
    except ValueError as exc:  # why_not's reason, or a buffer the C loop cannot take as it is
        reason = str(exc)
    if wanted == "compiled":
        raise ConfigError(f"the compiled physics loop cannot be used: {reason}")
    _log.info("the Python physics loop runs: %s", reason)
    return None


def why_not(impedance: CartesianImpedance, sensor: FTSensor, steps: int) -> str | None:
    """Why the compiled loop cannot run ticks of ``steps`` physics steps with this impedance and
    sensor (``None``: it can)."""
    if _physics_loop is None:
        return "the extension wiping.cell._physics_loop is not built (reinstall the package)"
    if getattr(_physics_loop, "LAYOUT", None) != layout():
        return "the built extension is of another _physics_loop.c (rebuild: pip install -e .)"
    lib = _mujoco_library()
    if lib is None:
        return "libmujoco was not found in the mujoco package"
    missing = [f for f in (*FUNCTIONS, "mju_user_error") if not hasattr(lib, f)]
    if missing:
        return f"libmujoco {mujoco.__version__} lacks {', '.join(missing)}"
    if impedance.linearized_buffers(steps) is None:
        return "the impedance's state is not gathered by index or MuJoCo does not clamp ctrl"
    if impedance.dynamics_buffers() is None:
        return 'the projector is "pseudoinverse" (the loop implements the "dynamic" one)'
    if sensor.kernel_buffers(steps) is None:
        return "the F/T reading is not gathered by index"
    return None


__all__ = ["CHOICES", "ENV", "PhysicsLoop", "choice", "compiled_loop", "why_not"]
