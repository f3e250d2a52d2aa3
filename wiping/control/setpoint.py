"""From the IK's joint reference to the impedance's setpoint of one task tick (pure functions).

The IK (:class:`~wiping.control.ik.TaskIK`) runs once per task tick of length ``T`` and gives the
reference configuration ``q_ref(k+1)`` at the *end* of the tick and ``q̇_ref = Δq / T``. The
impedance (:class:`~wiping.control.impedance.CartesianImpedance`) needs, for the tick, a pose of
its site, a twist to damp against, the joint reference for its posture term and the feed-forward's
joint acceleration. With the forward kinematics of the reference, ``x_ref(k+1)`` and
``R_ref(k+1)``::

    v_ref  = (x_ref(k+1) − x_ref(k)) / T        (or the target velocity, when the task gives one)
    ω_ref  = ½ vee(R_ref(k+1) R_ref(k)ᵀ − R_ref(k) R_ref(k+1)ᵀ) / T
    q̈_ref  = (q̇_ref(k+1) − q̇_ref(k)) / T

A :class:`Setpoint` holds these numbers for the end of one tick; :func:`next_setpoint` derives the
next one from the previous one and a new joint reference. :class:`SetpointPair` computes the same
numbers into two setpoints it owns (the previous and the latest), preallocated as the two rows of
one array in the layout of :class:`SetpointLayout` — the cell's form, with no allocation per tick
and few NumPy calls: one gather reads the IK's reference, one difference gives ``q̈_ref`` and
``v_ref`` together. Nothing here writes into another object's buffers: the impedance reads the
pair (:meth:`~wiping.control.impedance.CartesianImpedance.set_tick`) into its own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wiping.control.gather import gather_index
from wiping.control.ik import JointReference


@dataclass(frozen=True)
class Setpoint:
    """The impedance's reference at the end of one task tick (world frame, SI units).

    Attributes:
        x: position of the impedance's site, m.
        R: its orientation (3 × 3).
        q: the arm's joint reference, rad.
        qd: the arm's joint reference velocity over the tick, rad/s.
        twist: ``(v, ω)``, the velocity the damping term tracks over the tick, m/s and rad/s.
        qdd: the joint reference acceleration of the feed-forward term, rad/s².
    """

    x: np.ndarray
    R: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    twist: np.ndarray
    qdd: np.ndarray

    @classmethod
    def at_rest(cls, x: np.ndarray, R: np.ndarray, q: np.ndarray) -> Setpoint:
        """A setpoint holding pose ``(x, R)`` and configuration ``q`` with zero velocities."""
        n = np.shape(q)[0]
        return cls(
            x=np.array(x, dtype=float),
            R=np.array(R, dtype=float),
            q=np.array(q, dtype=float),
            qd=np.zeros(n),
            twist=np.zeros(6),
            qdd=np.zeros(n),
        )


def next_setpoint(
    prev: Setpoint,
    ref: JointReference,
    x: np.ndarray,
    R: np.ndarray,
    dt: float,
    velocity: np.ndarray | None = None,
) -> Setpoint:
    """The setpoint at the end of a tick of length ``dt`` (module docstring).

    Args:
        prev: the setpoint at the end of the previous tick.
        ref: the IK's joint reference at the end of this tick.
        x: forward kinematics of ``ref.q``: the site position, m.
        R: forward kinematics of ``ref.q``: the site orientation (3 × 3).
        dt: the tick length ``T``, s.
        velocity: the target's translational velocity, m/s, to damp against instead of the
            finite difference of the reference positions (``None``: the finite difference).
    """
    rate = 1.0 / dt
    twist = np.zeros(6)
    if velocity is None:
        np.subtract(x, prev.x, out=twist[:3])
        twist[:3] *= rate
    else:
        twist[:3] = velocity
    twist[3:] = _VEE_HALF @ (np.asarray(R) @ np.asarray(prev.R).T).reshape(9)
    twist[3:] /= dt
    qdd = ref.qd - prev.qd
    qdd *= rate
    return Setpoint(x=np.array(x), R=np.array(R), q=ref.q, qd=ref.qd, twist=twist, qdd=qdd)


def _vee_half() -> np.ndarray:
    """``V`` (3 × 9) with ``V vec(E) = ½ vee(E − Eᵀ)`` (``vec`` row-major)."""
    V = np.zeros((3, 9))
    for i, (a, b) in enumerate(((2, 1), (0, 2), (1, 0))):
        V[i, 3 * a + b] = 0.5
        V[i, 3 * b + a] = -0.5
    return V


_VEE_HALF = _vee_half()


@dataclass(frozen=True)
class SetpointLayout:
    """Where a setpoint's numbers sit in one row of a :class:`SetpointPair` (``n`` joints)::

        [ q (n) | q̇ (n) | x (3) | vec(R) (9) | q̈ (n) | v (3) | ω (3) | 1 ]

    ``[q̇, x]`` and ``[q̈, v]`` are adjacent in the same order, so that one difference of the
    former gives the latter; ``(v, ω)`` is the twist; the last entry is the constant 1 (affine
    maps of a row are one product).
    """

    n: int

    @property
    def size(self) -> int:
        """Length of a row."""
        return 3 * self.n + 19

    def slices(self) -> dict[str, slice]:
        """The fields' slices: ``q``, ``qd``, ``x``, ``R``, ``qdd``, ``twist``, ``one`` and the
        blocks ``source`` (``q, q̇, x, R``: what the IK gives), ``rate_in`` (``q̇, x``) and
        ``rate_out`` (``q̈, v``)."""
        n = self.n
        return {
            "q": slice(0, n),
            "qd": slice(n, 2 * n),
            "x": slice(2 * n, 2 * n + 3),
            "R": slice(2 * n + 3, 2 * n + 12),
            "qdd": slice(2 * n + 12, 3 * n + 12),
            "twist": slice(3 * n + 12, 3 * n + 18),
            "one": slice(3 * n + 18, 3 * n + 19),
            "source": slice(0, 2 * n + 12),
            "rate_in": slice(n, 2 * n + 3),
            "rate_out": slice(2 * n + 12, 3 * n + 15),
        }


class SetpointPair:
    """The setpoints of the last two ticks (the cell's preallocated form of
    :func:`next_setpoint`).

    Row 0 of :attr:`rows` is :attr:`previous`, row 1 :attr:`latest` (:class:`Setpoint` s whose
    arrays are views of those rows, layout :class:`SetpointLayout`); :attr:`stacked` is both rows
    as one vector. :meth:`advance` moves the latest setpoint to row 0 and computes the next one
    into row 1 from the sources given to :meth:`connect` (the IK's ``q_ref``, ``q̇_ref`` and the
    site pose of ``q_ref``, read, never written): ``q̈ = (q̇ − q̇_prev)/T`` and
    ``v = (x − x_prev)/T`` in one difference (or ``v`` = the target velocity), and
    ``ω = V vec(R R_prevᵀ) / T`` with ``V vec(E) = ½ vee(E − Eᵀ)``. The numbers are those of
    :func:`next_setpoint`; the two setpoints change at every :meth:`advance`.

    Args:
        n: the arm's joint count.
        dt: the tick length ``T``, s.
    """

    def __init__(self, n: int, dt: float) -> None:
        self.layout = SetpointLayout(n)
        sl = self.layout.slices()
        self.rows = np.zeros((2, self.layout.size))
        self.rows[:, sl["one"]] = 1.0
        self.stacked = self.rows.reshape(-1)
        self.previous, self.latest = (
            Setpoint(
                x=r[sl["x"]],
                R=r[sl["R"]].reshape(3, 3),
                q=r[sl["q"]],
                qd=r[sl["qd"]],
                twist=r[sl["twist"]],
                qdd=r[sl["qdd"]],
            )
            for r in self.rows
        )
        self._prev_row, self._row = self.rows[0], self.rows[1]
        new = self.rows[1]
        self._source = new[sl["source"]]
        self._source_parts = (new[sl["q"]], new[sl["qd"]], new[sl["x"]], new[sl["R"]])
        self._rate_in_new, self._rate_in_prev = new[sl["rate_in"]], self.rows[0, sl["rate_in"]]
        self._rate_out = new[sl["rate_out"]]
        self._v, self._w = self.latest.twist[:3], self.latest.twist[3:]
        self._R_prev_T = self.previous.R.T
        self._R_new = self.latest.R
        self._rate = 1.0 / dt
        self._rate0 = np.array(self._rate)  # 0-d: no conversion of a Python float per call
        self._V = _VEE_HALF * self._rate
        self._E = np.zeros((3, 3))
        self._E9 = self._E.reshape(9)
        self._sources: tuple[np.ndarray, ...] = ()
        self._gather: tuple[np.ndarray, np.ndarray] | None = None

    def connect(
        self, data: object, q: np.ndarray, qd: np.ndarray, x: np.ndarray, R: np.ndarray
    ) -> None:
        """The arrays :meth:`advance` reads: ``q_ref``, ``q̇_ref``, the site position and 3 × 3
        orientation of ``q_ref``, all views of one :class:`mujoco.MjData` ``data`` (then one
        gather reads them all, see :mod:`wiping.control.gather`) or of any arrays."""
        self._sources = (q, qd, x, R.reshape(9))
        self._gather = gather_index(data, self._sources) if hasattr(data, "nbuffer") else None

    def reset(self, x: np.ndarray, R: np.ndarray, q: np.ndarray) -> None:
        """Both setpoints at rest at pose ``(x, R)`` and configuration ``q``."""
        for sp in (self.previous, self.latest):
            np.copyto(sp.x, x)
            np.copyto(sp.R, R)
            np.copyto(sp.q, q)
            for a in (sp.qd, sp.twist, sp.qdd):
                a[...] = 0.0

    def advance(self, velocity: np.ndarray | None = None) -> Setpoint:
        """The setpoint at the end of the next tick, from the connected sources (and the target
        velocity, m/s, or ``None``: the finite difference); returns :attr:`latest`."""
        self._prev_row[...] = self._row
        g = self._gather
        if g is None:
            q, qd, x, R = self._source_parts
            q[...], qd[...], x[...], R[...] = self._sources
        else:
            g[0].take(g[1], out=self._source, mode="clip")
        out = self._rate_out
        np.subtract(self._rate_in_new, self._rate_in_prev, out=out)
        out *= self._rate0
        if velocity is not None:
            self._v[...] = velocity
        self._R_new.dot(self._R_prev_T, out=self._E)
        self._V.dot(self._E9, out=self._w)
        return self.latest


__all__ = ["Setpoint", "SetpointLayout", "SetpointPair", "next_setpoint"]
