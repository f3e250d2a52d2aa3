"""The impedance's reference over one task tick: the setpoint quantities in one vector.

The law (:mod:`wiping.control.impedance_law`) tracks a setpoint pose ``x_ref``, ``R_ref``, a twist
``ẋ_ref``, a joint reference ``q_ref``, ``q̇_ref`` for the posture term and the feed-forward
``τ_ff = M q̈_ref + B q̇_ref``. Within a tick the position setpoint moves linearly from the
previous setpoint to the new one (``Δx``, ``Δq`` per physics step; ``control.setpoint_mode =
"interpolate"``) or is held. All of these are slices of one vector, ``refv``
(:data:`wiping.control.layout.REFERENCE`, in the tick's workspace), together with the entries of
the linearised law that depend on them only, so that one sparse linear map of the two setpoints
of a :class:`~wiping.control.setpoint.SetpointPair` writes them all (:meth:`ImpedanceReference.
set_tick`); :meth:`~ImpedanceReference.set_reference`, :meth:`~ImpedanceReference.interpolate_to`
and :meth:`~ImpedanceReference.set_feedforward` write them one by one.
"""

from __future__ import annotations

import mujoco
import numpy as np

from wiping.control.orientation import ORIENT_L
from wiping.control.setpoint import SetpointLayout, SetpointPair
from wiping.control.workspace import Workspace
from wiping.errors import ConfigError


def two_terms(L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(index, coef)`` (each 2 × rows) with ``L v = coef[0] ∘ v[index[0]] + coef[1] ∘
    v[index[1]]`` for a matrix with at most two non-zeros per row."""
    index = np.zeros((2, L.shape[0]), dtype=np.intp)
    coef = np.zeros((2, L.shape[0]))
    for r, row in enumerate(L):
        (nz,) = np.nonzero(row)
        if nz.size > 2:
            raise ValueError(f"row {r} has {nz.size} non-zeros")
        index[: nz.size, r] = nz
        coef[: nz.size, r] = row[nz]
    return index, coef


class ImpedanceReference:
    """The reference of one impedance, in its workspace (module docstring).

    Args:
        model, data: the cell's model and data (``mj_mulM`` of the feed-forward).
        workspace: the tick's memory; ``refv`` and its fields are its buffers.
        kp: the translational stiffness ``K_x, K_y, K_z`` (``K Δx`` of the linearised law).
        joint_damping: the arm joints' passive damping ``B`` (``B q̇_ref``).
        feedforward: whether the law adds ``τ_ff``.
        tff: where ``τ_ff`` goes (the impedance's buffer).
        mqdd: where ``M q̈_ref`` goes (the workspace's ``mqdd``).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        workspace: Workspace,
        kp: np.ndarray,
        joint_damping: np.ndarray,
        feedforward: bool,
        tff: np.ndarray,
        mqdd: np.ndarray,
    ) -> None:
        self.model, self.data, self.workspace = model, data, workspace
        n = self.n = workspace.dims.n
        self._kp, self._joint_damping, self._feedforward = np.array(kp), joint_damping, feedforward
        self._tff, self._mqdd, self._mqdd_n = tff, mqdd, mqdd[:n]
        self.refv = workspace["refv"]
        g0 = 2 * n + 1
        # Uext = [W | U_J̇ | U_J], W = [q_ref, −q̇_ref, 1; Δq, 0, 0] (the linearised law's inputs)
        self.w2t = workspace["uext"].reshape(2, g0 + 12)[:, :g0]
        self.w2t[0, 2 * n] = 1.0
        self.kdx6 = workspace["kdx6"]  # [K Δx; 0]
        self._kdx = self.kdx6[:3]
        self.x_ref, self.dx = workspace["x_ref"], workspace["dx"]
        self.xd_ref, self.qd_ref = workspace["xd_ref"], workspace["qd_ref"]
        self.qdd, self.bqd = workspace["qdd"], workspace["bqd"]  # q̈_ref (nv), B q̇_ref
        self._r9 = workspace["r_ref"]
        self.R_ref = self._r9.reshape(3, 3)
        self.R_ref[...] = np.eye(3)
        self._mrot27 = workspace["mrot"]
        self.mrot = self._mrot27.reshape(3, 9)  # the orientation error map of R_ref
        self._xd_neg = workspace["ev2"][6:]
        self.q_ref, self._qd_neg, self.dq = self.w2t[0, :n], self.w2t[0, n : 2 * n], self.w2t[1, :n]
        self.interpolating = False
        """Whether the position setpoint moves over the tick (:meth:`interpolate_to`)."""
        self._tick_maps: dict[tuple[int, int, bool], tuple[np.ndarray, np.ndarray]] = {}
        self._tick_buf = np.zeros((2, self.refv.size))

    def set_reference(
        self,
        x_ref: np.ndarray,
        R_ref: np.ndarray,
        xd_ref: np.ndarray,
        q_ref: np.ndarray,
        qd_ref: np.ndarray,
    ) -> None:
        """Setpoint: TCP position (m), orientation (3 × 3), twist ``(v, ω)`` (world; m/s, rad/s),
        joint reference and its velocity for the posture term. Clears the interpolation."""
        self.x_ref[...] = x_ref
        self.R_ref[...] = R_ref
        ORIENT_L.dot(self._r9, out=self._mrot27)
        self.xd_ref[...] = xd_ref
        np.negative(xd_ref, out=self._xd_neg)
        self.q_ref[...] = q_ref
        self.qd_ref[...] = qd_ref
        np.negative(qd_ref, out=self._qd_neg)
        self.interpolating = False

    def set_feedforward(self, qdd_ref: np.ndarray, qd_ref: np.ndarray) -> None:
        """Reference joint acceleration and velocity of the arm: ``τ_ff = M q̈_ref + B q̇_ref``
        (``M`` of the current state via ``mj_mulM``, ``B`` the joints' passive damping), added
        to every following step of the law (if ``feedforward``)."""
        if not self._feedforward:
            return
        self.qdd[: self.n] = qdd_ref
        mujoco.mj_mulM(self.model, self.data, self._mqdd, self.qdd)
        np.multiply(self._joint_damping, qd_ref, out=self._tff)
        self._tff += self._mqdd_n

    def interpolate_to(self, x_end: np.ndarray, q_end: np.ndarray, steps: int) -> None:
        """Move ``x_ref`` and ``q_ref`` linearly toward ``x_end``, ``q_end``: each step of the
        law uses the current setpoint and then advances it by ``1/steps`` of the way, so the
        ``i``-th of ``steps`` steps (from 0) sees ``x_ref + i/steps (x_end − x_ref)`` (``x_end``
        is the setpoint at the state time ``steps`` steps later)."""
        inv = 1.0 / steps
        np.subtract(x_end, self.x_ref, out=self.dx)
        self.dx *= inv
        np.subtract(q_end, self.q_ref, out=self.dq)
        self.dq *= inv
        np.multiply(self._kp, self.dx, out=self._kdx)
        self.interpolating = True

    def set_tick(self, pair: SetpointPair, steps: int, interpolate: bool = True) -> None:
        """The reference of one tick from the two setpoints of ``pair`` (its ``previous`` and
        ``latest``, one vector :attr:`~wiping.control.setpoint.SetpointPair.stacked`): with
        ``start = previous`` (``interpolate``) or ``latest``, the same as::

            set_reference(start.x, latest.R, latest.twist, start.q, latest.qd)
            interpolate_to(latest.x, latest.q, steps)          # if interpolate
            set_feedforward(latest.qdd, latest.qd)

        as one linear map ``r = L [previous; latest]`` of a constant ``L`` (per layout, ``steps``
        and mode) that writes every reference quantity (``x_ref``, ``R_ref``, its orientation
        map, ``ẋ_ref``, ``q_ref``, ``q̇_ref``, ``Δx``, ``Δq``, ``K Δx``, ``q̈_ref``, ``B q̇_ref``),
        plus ``mj_mulM`` for ``M q̈_ref``. Every row of ``L`` has at most two non-zeros, so it is
        applied as ``r = c₁ ∘ v[j₁] + c₂ ∘ v[j₂]`` (one gather, a product and a sum: a few kB
        instead of a dense matrix)."""
        index, coef = self.tick_map(pair.layout, steps, interpolate)
        buf = self._tick_buf
        pair.stacked.take(index, out=buf, mode="clip")
        buf *= coef
        np.add(buf[0], buf[1], out=self.refv)
        if self._feedforward:
            mujoco.mj_mulM(self.model, self.data, self._mqdd, self.qdd)
            np.add(self.bqd, self._mqdd_n, out=self._tff)
        self.interpolating = interpolate

    def tick_map(
        self, layout: SetpointLayout, steps: int, interpolate: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(index, coef)`` (each (2, nref)) of :meth:`set_tick`'s map for this layout,
        ``steps`` and mode (made once, then cached)."""
        key = (layout.n, steps, interpolate)
        tm = self._tick_maps.get(key)
        if tm is None:
            tm = self._tick_maps[key] = two_terms(self._tick_matrix(layout, steps, interpolate))
        return tm

    def _tick_matrix(self, layout: SetpointLayout, steps: int, interpolate: bool) -> np.ndarray:
        """``L`` of :meth:`set_tick`: rows the entries of ``refv``, columns the entries of
        ``[previous row; latest row]`` of a :class:`~wiping.control.setpoint.SetpointPair`."""
        n = self.n
        if layout.n != n:
            raise ConfigError(f"the setpoints have {layout.n} joints, the impedance {n}")
        size, f = layout.size, layout.slices()
        L = np.zeros((self.refv.size, 2 * size))
        base = int(self.refv.__array_interface__["data"][0])

        def put(dest: np.ndarray, src: str, new: bool, scale: np.ndarray | float = 1.0) -> None:
            """``dest`` (a 1-D view of ``refv``) += ``scale`` × field ``src`` of a row."""
            start = (int(dest.__array_interface__["data"][0]) - base) // 8
            rows = start + dest.strides[0] // 8 * np.arange(dest.size)
            sl = f[src]
            L[rows, np.arange(sl.start, sl.stop) + (size if new else 0)] += scale

        inv = 1.0 / steps if interpolate else 0.0
        put(self.xd_ref, "twist", True)
        put(self._xd_neg, "twist", True, -1.0)
        put(self.q_ref, "q", not interpolate)
        put(self._qd_neg, "qd", True, -1.0)
        put(self.w2t[0, 2 * n :], "one", True)
        for new, sign in ((True, inv), (False, -inv)):
            put(self.dq, "q", new, sign)
            put(self._kdx, "x", new, sign * self._kp)
            put(self.dx, "x", new, sign)
        put(self.x_ref, "x", not interpolate)
        put(self.qd_ref, "qd", True)
        put(self.qdd[:n], "qdd", True)
        put(self.bqd, "qd", True, self._joint_damping)
        put(self._r9, "R", True)
        mrot = slice(*self.workspace.field_span("mrot"))
        R = f["R"]
        L[mrot, R.start + size : R.stop + size] = ORIENT_L
        return L

    def angular_velocity_from(self, R_prev: np.ndarray, dt: float, out: np.ndarray) -> None:
        """``ω ≈ ½ vee(R_ref R_prevᵀ − R_prev R_refᵀ) / dt`` (world): the twist that turned
        ``R_prev`` into the current ``R_ref`` in ``dt``."""
        np.dot(self.mrot, np.ravel(R_prev), out=out)
        out /= dt
