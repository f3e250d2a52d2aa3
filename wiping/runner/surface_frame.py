"""Where the DMP's DOFs act when the surface normal is estimated (``orientation.normal``).

With ``normal = "estimated"`` the DMP has five DOFs with one phase: the stroke x, y (world, as
demonstrated), the normal DOF z and the tilt (r_x, r_y) of eq. (23), whose learned normal n(r)
(eq. 23a) places the tool tip, by ``orientation.placement``, along n(r) (``"normal"``, the
default) or on the vertical through the demonstrated (x, y) (``"column"``, the curved tables')::

    p = (x, y, h0 + (z − h0) / n_z)                                              (25c)
    ṗ = (ẋ, ẏ, ż / n_z − (z − h0) ṅ_z / n_z²)
    p = (x, y, h0) + (z − h0) n(r)                                               (25)
    ṗ = (ẋ, ẏ, 0) + ż n(r) + (z − h0) ṅ(r, ṙ)

h0 being the table height at the work point. Both move the tip along n(r) with unit gain per
unit of z; (25c) keeps the demonstrated stroke's extent on a curved or tilted table, (25) draws
its ends inward. With n = e_z both are the plain target (x, y, z).
With ``orientation.follow`` the orientation target is R(r) applied to the tool's nominal
orientation, so the tool axis points along −n(r).

Each tick :meth:`SurfaceFrame.sense` updates the normal estimate (:class:`~wiping.adaptation.
normal.NormalEstimator`) from the inertia-compensated F/T force and the contact point's velocity::

    v_c = v_tcp + ω × (c − tcp),   a_c = (v_c(k) − v_c(k−1)) / dt,   F_c = F + m a_c,f        (26)
    q̇ = (F_a(k) − F_a(k−1)) / (k_env dt),   F_a = −F_c · a,   v_pad = v_tcp − q̇ a      (27)

The force laws keep the sensor's force (fed to Diff, the compensated force drove it unstable).
Why (25) on the tilt and (25c) on the curved tables, what each buys, and what (26) and (27) buy
(measured on ``steep_tilt``): ``docs/method.md``, section 13, "Where the DOFs act" and "The
sensing behind the estimate".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wiping.adaptation.base import Observation
from wiping.adaptation.normal import (
    NormalEstimator,
    OrientationParams,
    contact_velocity,
    normal_from_tilt,
    normal_rate,
    tilt_quat,
)
from wiping.cell import WipingCell
from wiping.cell.patch import cop_from_wrench, tilt_from_cop
from wiping.util.vec3 import cross

TILT_DOFS = (3, 4)
"""The DMP DOFs of the tilt (r_x, r_y) when the normal is estimated."""


@dataclass(frozen=True)
class FaceModel:
    """What eqs. (28)–(30) need of the flat pad.

    Attributes:
        lever_m: L, the face centre's distance from the sensor along the axis at zero
            compression, m.
        tilt_stiffness: (k_x, k_y) of the face bearing on the table, N m/rad
            (:meth:`~wiping.scene.face.FaceLayout.tilt_stiffness`: the mount in series with the
            elements).
        edges_m: (e_x, e_y), the distances of the face's edges from its centre, m.
        inertia: I_O, the payload's inertia about the sensor's origin in its frame, kg m²
            (:func:`~wiping.scene.payload.tool_inertia_in_ft_frame`).
    """

    lever_m: float
    tilt_stiffness: tuple[float, float]
    edges_m: tuple[float, float]
    inertia: np.ndarray


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a ⊗ b of quaternions (w, x, y, z)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


class SurfaceFrame:
    """Eqs. (25c), (25) and the normal estimate of one run (module docstring).

    Args:
        params: the ``orientation`` section.
        anchor_z: h0, the table height at the work point, m.
        home_quat: the tool tip's nominal orientation (w, x, y, z), pointing down.
        pad_radius: r, m.
        dt: the task step, s.
        tool_mass: m of eq. (26), kg (0: no inertia compensation).
        com_offset: c − tcp along the tool axis, m (negative: toward the flange).
        sensor_filter_hz: the F/T filter's cut-off (``None``: no filter).
        k_env: the sponge's stiffness, N/m, for its compression rate in eq. (27) (``inf``:
            a rigid pad).
        face: with the flat pad, what eqs. (28)–(30) need of it (:class:`FaceModel`);
            ``None``: the sphere.
    """

    def __init__(
        self,
        params: OrientationParams,
        anchor_z: float,
        home_quat: np.ndarray,
        pad_radius: float,
        dt: float,
        tool_mass: float = 0.0,
        com_offset: float = 0.0,
        sensor_filter_hz: float | None = None,
        k_env: float = math.inf,
        face: FaceModel | None = None,
    ) -> None:
        self.params = params
        self.anchor_z = anchor_z
        self.home_quat = np.array(home_quat, dtype=float)
        self.pad_radius = pad_radius
        self.estimator = NormalEstimator(params, dt)
        self.dt = dt
        self.tool_mass = tool_mass
        self.com_offset = com_offset
        f_s = sensor_filter_hz
        self._alpha = 1.0 if f_s is None else 1.0 - math.exp(-2.0 * math.pi * f_s * dt)
        self._v_com: np.ndarray | None = None
        self._acc = np.zeros(3)
        self._v_tcp = np.zeros(3)
        self._acc_tcp = np.zeros(3)
        """With the flat pad, a of (28): the tcp's acceleration, filtered as (26)'s, m/s²."""
        self._omega = np.zeros(3)
        self._omega_dot = np.zeros(3)
        """With the flat pad, ω̇ of (28): the tool's angular acceleration, filtered alike, rad/s²."""
        self.k_env = k_env
        self._f_axis: float | None = None
        self.compensated = np.zeros(3)
        """F_c of eq. (26) at the last :meth:`sense` (the estimate's input), N."""
        self.learned_normal = np.array([0.0, 0.0, 1.0])
        """n(r) of the DMP's tilt at the last :meth:`target`."""
        self.face = face
        self._com_z = 0.0 if face is None else face.lever_m + com_offset
        """With the flat pad, c_m = (0, 0, c_z) of (28): the tool's centre of mass in the site
        frame, m."""
        self.cop_sensed = np.zeros(2)
        """With the flat pad, the centre of pressure the sensor gives (eq. (28)), face frame, m."""

    def sense(self, cell: WipingCell, obs: Observation) -> None:
        """Update n̂ from the inertia-compensated force (26) and the measured sliding velocity;
        set ``obs.direction`` (a copy of n̂) and ``obs.in_contact`` (``obs.force`` is kept)."""
        omega, v_tcp = cell.tcp_twist()
        axis = cell.tool_axis()
        if self.tool_mass > 0.0:  # (26)
            v_com = v_tcp + cross(omega, self.com_offset * axis)
            if self._v_com is not None:
                acc = (v_com - self._v_com) / self.dt
                self._acc += self._alpha * (acc - self._acc)
                if self.face is not None:  # the tcp's and the tool's rotation, for (28)
                    acc = (v_tcp - self._v_tcp) / self.dt
                    self._acc_tcp += self._alpha * (acc - self._acc_tcp)
                    acc = (omega - self._omega) / self.dt
                    self._omega_dot += self._alpha * (acc - self._omega_dot)
            self._v_com, self._v_tcp, self._omega = v_com, v_tcp, omega
        force = self.compensated
        np.add(obs.force, self.tool_mass * self._acc, out=force)
        f_axis = -float(force @ axis)  # the force compressing the sponge (27)
        qd = 0.0 if self._f_axis is None else (f_axis - self._f_axis) / (self.k_env * self.dt)
        self._f_axis = f_axis
        est = self.estimator
        v_pad = v_tcp - qd * axis
        if self.face is None:
            v = contact_velocity(v_pad, omega, -self.pad_radius * axis, est.normal, self.pad_radius)
            obs.direction = est.update(force, v).copy()
        else:
            v, m_cop = self._face_contact(cell, v_pad, omega, f_axis)
            obs.direction = est.update(force, v, m_cop).copy()
        obs.in_contact = est.in_contact

    def contact_wrench(self, cell: WipingCell) -> tuple[np.ndarray, np.ndarray]:
        """With the flat pad, the wrench (f, τ) the contacts exert on the payload about the
        sensor's origin, site frame (N, N m): the sensor's compensated for the payload's inertia
        (:mod:`wiping.scene.payload`), with ω̇ the tool's angular acceleration and
        a_O = a − ω̇ × r_tcp the sensor origin's (a the tcp's, r_tcp = (0, 0, L) its lever; both
        from the arm's kinematics at the last :meth:`sense`, filtered as (26)'s), m the payload's
        mass, c = (0, 0, c_z) its centre of mass and I_O its inertia about the origin::

            f = f_s + m (a_O + ω̇ × c),    τ = τ_s + I_O ω̇ + m c × a_O                   (28)

        Uncompensated, the stroke's acceleration moved the sensed CoP by m a (L − c_z) / F_n
        (5.7 mm RMS on ``steep_tilt``), and on the curved tables, where the following tool turns
        at up to 3 rad/s², the rotation by about I ω̇ / F_n (5 N mm per rad/s², against the
        contacts' CoP; ``docs/method.md``, section 16)."""
        assert self.face is not None
        face = self.face
        sensor = cell.sensor
        rot = sensor.xmat
        m, cz, lever = self.tool_mass, self._com_z, face.lever_m
        wd = rot.T @ self._omega_dot
        a_o = rot.T @ self._acc_tcp
        a_o[0] -= lever * wd.item(1)  # − ω̇ × (0, 0, L)
        a_o[1] += lever * wd.item(0)
        force = sensor.force_site + m * (a_o + cz * np.array([wd.item(1), -wd.item(0), 0.0]))
        torque = sensor.torque_site + face.inertia @ wd
        torque[0] -= m * cz * a_o.item(1)  # + c × a_O
        torque[1] += m * cz * a_o.item(0)
        return force, torque

    def _face_contact(
        self, cell: WipingCell, v_pad: np.ndarray, omega: np.ndarray, f_axis: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """The flat pad: the velocity of the sensed centre of pressure (eq. (28), from
        :meth:`contact_wrench`), the face centre moving at ``v_pad``, and the normal the CoP
        gives (eq. (29))."""
        assert self.face is not None
        face = self.face
        rot = cell.sensor.xmat
        force, torque = self.contact_wrench(cell)
        compression = max(f_axis, 0.0) / self.k_env
        cx, cy, fn = cop_from_wrench(force, torque, face.lever_m - compression)
        self.cop_sensed[0], self.cop_sensed[1] = cx, cy
        x_f, y_f, z_f = rot[:, 0], -rot[:, 1], -rot[:, 2]
        v = v_pad + cross(omega, cx * x_f + cy * y_f)
        dx, dy = tilt_from_cop(cx, cy, fn, face.tilt_stiffness, face.edges_m)
        m_cop = z_f - dx * x_f - dy * y_f  # (29)
        m_cop /= math.sqrt(float(m_cop @ m_cop))
        return v, m_cop

    def target(
        self, y: np.ndarray, yd: np.ndarray, pos: np.ndarray, vel: np.ndarray
    ) -> np.ndarray | None:
        """Eq. (25c) or (25): the DMP's output ``y``, ``yd`` (5 DOFs) to the tool tip's target
        position and velocity (written into ``pos``, ``vel``); returns the orientation target
        (w, x, y, z) with ``follow``, else ``None`` (tool pointing down)."""
        rx, ry = float(y[3]), float(y[4])
        n = normal_from_tilt(rx, ry, out=self.learned_normal)
        d = float(y[2]) - self.anchor_z
        pos[0], pos[1], pos[2] = y[0], y[1], self.anchor_z
        if self.params.placement == "column":  # (25c)
            pos[2] += d / float(n[2])
        else:  # (25)
            pos += d * n
        self._velocity(y, yd, n, vel)
        if not self.params.follow:
            return None
        return quat_mul(tilt_quat(rx, ry), self.home_quat)

    def phase_velocity(self, y: np.ndarray, z: np.ndarray, out: np.ndarray) -> None:
        """ξ = d(task)/dφ of the target at the DMP's state ``y``, ``z = dy/dφ`` (5 DOFs), into
        ``out`` (6): the position part is eq. (25)'s ṗ with ẏ replaced by z, the orientation
        part (ż_rx, ż_ry, 0) with ``follow`` (the tilt is a rotation vector: its rate is the
        angular velocity to first order), else 0 (the tool is held pointing down)."""
        self._velocity(y, z, normal_from_tilt(float(y[3]), float(y[4])), out[:3])
        if self.params.follow:
            out[3], out[4], out[5] = z[3], z[4], 0.0
        else:
            out[3:] = 0.0

    def _velocity(self, y: np.ndarray, v: np.ndarray, n: np.ndarray, out: np.ndarray) -> None:
        """ṗ of eq. (25) or (25c) for the DMP's rate ``v`` (ẏ per second, or z per radian of
        phase) at its state ``y``, with ``n`` = n(r) there, into ``out`` (3)."""
        rx, ry = float(y[3]), float(y[4])
        nd = normal_rate(rx, ry, float(v[3]), float(v[4]))
        d = float(y[2]) - self.anchor_z
        out[0], out[1], out[2] = v[0], v[1], 0.0
        if self.params.placement == "column":  # (25c)
            nz = float(n[2])
            out[2] = float(v[2]) / nz - d * float(nd[2]) / (nz * nz)
        else:  # (25)
            out += float(v[2]) * n + d * nd

    def set_cell_target(self, cell: WipingCell, y: np.ndarray, yd: np.ndarray) -> None:
        """:meth:`target` handed to the cell."""
        pos, vel = np.zeros(3), np.zeros(3)
        quat = self.target(y, yd, pos, vel)
        cell.set_target(pos, vel, quat)
