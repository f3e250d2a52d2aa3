"""Where the DMP's DOFs act when the surface normal is estimated (``orientation.normal``).

With ``normal = "estimated"`` the DMP has five DOFs with one phase: the stroke x, y (world, as
demonstrated), the normal DOF z and the tilt (r_x, r_y) of eq. (23). The tilt gives the *learned*
normal n(φ) = n(r) of eq. (23a), a smooth periodic function of the phase, and the target of the
tool tip is::

    p = (x, y, h0) + (z − h0) n(r)                                               (25)
    ṗ = (ẋ, ẏ, 0) + ż n(r) + (z − h0) ṅ(r, ṙ)

h0 is the table height at the work point (the one calibration the runner has: the start height is
measured from it). So the stroke stays the demonstrated one in x, y and the normal DOF is an
offset along the learned normal from the level through the work point: the force law's DOF moves
along the direction it controls (the force law reads the force along the *estimated* normal n̂,
the DMP moves along the learned one, which converges to it). With n = e_z (a level table, or
before anything is learned) eq. (25) is the plain target (x, y, z). On a plane tilted by θ the
contact point lies where the line through (x, y, h0) along n meets it, (z − h0) n_⊥ from the
demonstrated x, y: the stroke as seen on the table is the demonstrated one scaled by cos² θ in
world x (cos θ along the slope; 0.88 and 0.94 on 20°).

(The alternative that keeps the demonstrated x, p = (x, y, h0 + (z − h0)/n_z), also has unit
gain along n on a plane, but it puts the far end of the stroke 2.5 cm further out on the 20°
tilt, where the iiwa's elbow is near its speed limit, and measured on ``steep_tilt`` (with the
board's earlier half length of 0.30 m) it doubled the normal-force RMS20 with following: 0.19
against 0.09 N on the iiwa, 0.37 against 0.19 N on the LWR 4+.)

With ``orientation.follow`` the orientation target is R(r) applied to the tool's nominal
orientation (pointing down): the tool axis points along −n(r). The impedance's rotational
stiffness keeps it there against the friction moment.

Each tick :meth:`SurfaceFrame.sense` updates the normal estimate (:class:`~wiping.adaptation.
normal.NormalEstimator`) from the filtered F/T force and the contact point's velocity, and makes
n̂ the observation's force direction. The contact point's velocity comes from the joint
kinematics of the rigid ``tcp`` site (the pad centre is the pad radius r behind it along the
tool axis a, the contact point r along −n̂ from the centre) and the sponge's compression rate,
which the sensor shows as the rate of the force along the axis::

    q̇ = (F_a(k) − F_a(k−1)) / (k_env dt),   F_a = −F_c · a,   v_pad = v_tcp − q̇ a      (27)

(positive q̇: the sponge compresses and the pad moves toward the flange). While the pad presses
on the table its contact point slides in the tangent plane; the tcp does not: when the arm lifts
or presses, the sponge takes the difference, and without (27) that normal motion (a third of the
speed while the pad is lifted off, measured) would pass for a sliding direction tilted toward
the normal and bend the estimate by up to 10° before the contact is lost.

**Inertia compensation.** The F/T estimate is the contact force minus m a of the tool below the
sensor (``docs/simulation.md``, section 5). A tool that turns to follow the table accelerates its
centre of mass c (on the tool axis, ``com_offset`` from the ``tcp``) by α × (c − tcp) as well:
with the tilt following, these forces (a newton and more) would enter the normal estimate and,
through it, the tool's orientation again. The estimate therefore uses the compensated force::

    v_c = v_tcp + ω × (c − tcp),   a_c = (v_c(k) − v_c(k−1)) / dt,   F_c = F + m a_c,f        (26)

a_c,f being a_c through the sensor's own first-order filter (the same cut-off, at the task
rate), so that it lines up with the filtered force. m and c are the model's, as for the sensor's
weight compensation. Measured on ``steep_tilt`` (periods 2–4, following): the sensor's lateral
error against the true contact force falls from 0.36 / 0.18 N (x / y RMS) to 0.10 / 0.07 N.
The force laws keep the sensor's force, as in every scenario: fed to Diff, the compensation (a
differentiated, delayed velocity inside the force loop) drove it unstable at once (111 N at
t = 0.14 s on ``steep_tilt``).
"""

from __future__ import annotations

import math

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

TILT_DOFS = (3, 4)
"""The DMP DOFs of the tilt (r_x, r_y) when the normal is estimated."""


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
    """Eq. (25) and the normal estimate of one run (module docstring).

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
        self.k_env = k_env
        self._f_axis: float | None = None
        self.compensated = np.zeros(3)
        """F_c of eq. (26) at the last :meth:`sense` (the estimate's input), N."""
        self.learned_normal = np.array([0.0, 0.0, 1.0])
        """n(r) of the DMP's tilt at the last :meth:`target`."""

    def sense(self, cell: WipingCell, obs: Observation) -> None:
        """Update n̂ from the inertia-compensated force (26) and the measured sliding velocity;
        set ``obs.direction`` (a copy of n̂) and ``obs.in_contact`` (``obs.force`` is kept)."""
        omega, v_tcp = cell.tcp_twist()
        axis = cell.tool_axis()
        if self.tool_mass > 0.0:  # (26)
            v_com = v_tcp + np.cross(omega, self.com_offset * axis)
            if self._v_com is not None:
                acc = (v_com - self._v_com) / self.dt
                self._acc += self._alpha * (acc - self._acc)
            self._v_com = v_com
        force = self.compensated
        np.add(obs.force, self.tool_mass * self._acc, out=force)
        f_axis = -float(force @ axis)  # the force compressing the sponge (27)
        qd = 0.0 if self._f_axis is None else (f_axis - self._f_axis) / (self.k_env * self.dt)
        self._f_axis = f_axis
        est = self.estimator
        v_pad = v_tcp - qd * axis
        v = contact_velocity(v_pad, omega, -self.pad_radius * axis, est.normal, self.pad_radius)
        obs.direction = est.update(force, v).copy()
        obs.in_contact = est.in_contact

    def target(
        self, y: np.ndarray, yd: np.ndarray, pos: np.ndarray, vel: np.ndarray
    ) -> np.ndarray | None:
        """Eq. (25): the DMP's output ``y``, ``yd`` (5 DOFs) to the tool tip's target position
        and velocity (written into ``pos``, ``vel``); returns the orientation target (w, x, y, z)
        with ``follow``, else ``None`` (tool pointing down)."""
        rx, ry = float(y[3]), float(y[4])
        n = normal_from_tilt(rx, ry, out=self.learned_normal)
        nd = normal_rate(rx, ry, float(yd[3]), float(yd[4]))
        d = float(y[2]) - self.anchor_z
        pos[0], pos[1], pos[2] = y[0], y[1], self.anchor_z
        pos += d * n
        vel[0], vel[1], vel[2] = yd[0], yd[1], 0.0
        vel += float(yd[2]) * n + d * nd
        if not self.params.follow:
            return None
        return quat_mul(tilt_quat(rx, ry), self.home_quat)

    def set_cell_target(self, cell: WipingCell, y: np.ndarray, yd: np.ndarray) -> None:
        """:meth:`target` handed to the cell."""
        pos, vel = np.zeros(3), np.zeros(3)
        quat = self.target(y, yd, pos, vel)
        cell.set_target(pos, vel, quat)
