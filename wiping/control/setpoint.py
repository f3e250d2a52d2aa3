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
numbers into two preallocated setpoints that it owns and alternates (no allocation per tick; the
cell's form). Nothing here writes into another object's buffers: the cell hands the values to
the impedance, which copies them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wiping.control.ik import JointReference
from wiping.control.impedance import orientation_error_map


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
    twist[3:] = orientation_error_map(R) @ np.ravel(prev.R)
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


class SetpointPair:
    """The setpoints of consecutive ticks in two preallocated :class:`Setpoint` s.

    :meth:`advance` writes the next setpoint into the older of the two (the same numbers as
    :func:`next_setpoint`, with ``ω_ref = V vec(R_ref(k+1) R_ref(k)ᵀ) / T`` and
    ``V vec(E) = ½ vee(E − Eᵀ)``) and returns it; :attr:`previous` is the other one. A setpoint
    it returned stays valid until the second :meth:`advance` after it.

    Args:
        n: the arm's joint count.
        dt: the tick length ``T``, s.
    """

    def __init__(self, n: int, dt: float) -> None:
        self._sp = [Setpoint.at_rest(np.zeros(3), np.eye(3), np.zeros(n)) for _ in range(2)]
        self._cur = 0
        self._rate = 1.0 / dt
        self._V = _VEE_HALF * self._rate
        self._E = np.zeros((3, 3))
        self._E9 = self._E.reshape(9)
        self._views = [(sp.twist[:3], sp.twist[3:]) for sp in self._sp]

    @property
    def previous(self) -> Setpoint:
        """The setpoint of the last :meth:`advance` (or :meth:`reset`)."""
        return self._sp[self._cur]

    def reset(self, x: np.ndarray, R: np.ndarray, q: np.ndarray) -> None:
        """Both setpoints at rest at pose ``(x, R)`` and configuration ``q``."""
        for sp in self._sp:
            np.copyto(sp.x, x)
            np.copyto(sp.R, R)
            np.copyto(sp.q, q)
            for a in (sp.qd, sp.twist, sp.qdd):
                a[:] = 0.0

    def advance(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        x: np.ndarray,
        R: np.ndarray,
        velocity: np.ndarray | None = None,
    ) -> Setpoint:
        """The setpoint at the end of the next tick (:func:`next_setpoint`'s arguments: the IK's
        ``q_ref``, ``q̇_ref``, the site pose ``x``, ``R`` of ``q_ref``, the target velocity)."""
        prev = self._sp[self._cur]
        self._cur = nxt = 1 - self._cur
        new = self._sp[nxt]
        v, w = self._views[nxt]
        rate = self._rate
        if velocity is None:
            np.subtract(x, prev.x, out=v)
            v *= rate
        else:
            np.copyto(v, velocity)
        np.dot(R, prev.R.T, out=self._E)
        np.dot(self._V, self._E9, out=w)
        np.subtract(qd, prev.qd, out=new.qdd)
        np.multiply(new.qdd, rate, out=new.qdd)
        np.copyto(new.x, x)
        np.copyto(new.R, R)
        np.copyto(new.q, q)
        np.copyto(new.qd, qd)
        return new


__all__ = ["Setpoint", "SetpointPair", "next_setpoint"]
