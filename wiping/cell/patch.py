"""The flat sponge's contact as a user looks at it: pressure over the face, patch, centre of
pressure, from MuJoCo's contacts (the ground truth) and from the F/T sensor (what the
controller feels).

Face frame (:mod:`wiping.scene.face`): origin at the face's centre, x along the tool's x, y along
the tool's −y, z out of the face (−tool axis), so that the table pushes the face along +z.

From the contacts (:class:`ContactPatch`, read once per task tick, after its last physics step):
each element's normal force f_i (its contacts' normal components), the patch (the elements with
f_i > :data:`CONTACT_SHARE` Σ f), its area fraction (elements in the patch over all), and the
centre of pressure c = Σ f_i p_i / Σ f_i of the contact points p_i in the face plane.

From the sensor (:func:`cop_from_wrench`): the contact wrench (f, τ) on the tool about the
sensor's origin, in its frame, shifted to the face centre r = (0, 0, L) (site frame, L the
distance along the axis) by τ_c = τ − r × f and turned into the face frame; with F_n = f_z::

    c = (−τ_y, τ_x) / F_n                                                             (28)

A tangential (friction) force in the face plane has no moment about x or y of the face centre,
so (28) holds while the face slides (``docs/method.md``, section 16).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from wiping.scene.face import FACE_BODY, FACE_HALF_X_M, element_names

CONTACT_SHARE = 0.01
"""An element is in the patch when it carries more than this share of the face's force."""
MIN_FORCE_N = 0.2
"""Below this total normal force the face is not in contact (no patch, CoP 0)."""


def cop_from_wrench(
    force_site: np.ndarray, torque_site: np.ndarray, lever_m: float
) -> tuple[float, float, float]:
    """Eq. (28): the centre of pressure (face frame x, y, m) and the normal force F_n (N) from
    the contact wrench on the tool about the sensor's origin (site frame), the face centre
    ``lever_m`` along the site's z. ``(0, 0, F_n)`` while F_n < :data:`MIN_FORCE_N`."""
    fx, fy, fz = (float(v) for v in force_site)
    tx, ty = float(torque_site[0]), float(torque_site[1])
    # tau_c = tau - r x f with r = (0, 0, L): r x f = (-L fy, L fx, 0)
    tcx, tcy = tx + lever_m * fy, ty - lever_m * fx
    fn = -fz  # face z is -site z
    if fn < MIN_FORCE_N:
        return 0.0, 0.0, fn
    # face frame: tau_f = (tcx, -tcy, .); c = (-tau_fy, tau_fx) / F_n
    return tcy / fn, tcx / fn, fn


def tilt_from_cop(cop_x: float, cop_y: float, fn: float, stiffness: float) -> tuple[float, float]:
    """The face's tilt against the table that the sensed moment means on a mount of tilt
    stiffness ``stiffness`` (N m/rad): δ = c F_n / k, rad, about (−y_f, x_f); bounded to the
    largest moment an edge can carry."""
    limit = FACE_HALF_X_M * max(fn, 0.0) / stiffness
    dx = max(-limit, min(limit, cop_x * fn / stiffness))
    dy = max(-limit, min(limit, cop_y * fn / stiffness))
    return dx, dy


class ContactPatch:
    """The flat face's contacts of the current state (module docstring).

    Args:
        model: a model with the flat pad (:func:`wiping.scene.face.add_flat_pad`).
        data: its data.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.model, self.data = model, data
        names = element_names()
        self.n = len(names)
        ids = [model.geom(n).id for n in names]
        self._index = np.full(model.ngeom, -1, dtype=np.int64)
        self._index[ids] = np.arange(self.n)
        self._face = model.body(FACE_BODY).id
        self._elliptic = int(model.opt.cone) == int(mujoco.mjtCone.mjCONE_ELLIPTIC)
        self.forces = np.zeros(self.n)
        """Each element's normal force, N (the pressure distribution)."""
        self.fraction = 0.0
        """The patch's share of the face's elements."""
        self.cop = np.zeros(2)
        """The centre of pressure, face frame, m."""
        self.mask = 0
        """The patch as a bit mask (bit i: element i of :func:`element_names`)."""

    def update(self) -> None:
        """Read the contacts of the current state (after a physics step or ``mj_forward``)."""
        d, f = self.data, self.forces
        f[:] = 0.0
        self.fraction, self.mask = 0.0, 0
        self.cop[:] = 0.0
        ncon = d.ncon
        if ncon == 0:
            return
        con = d.contact
        g1, g2 = con.geom1[:ncon], con.geom2[:ncon]
        elem = np.maximum(self._index[g1], self._index[g2])
        sel = np.flatnonzero(elem >= 0)
        if sel.size == 0:
            return
        adr = con.efc_address[sel]
        efc = d.efc_force
        if self._elliptic:
            fn = efc[adr]
        else:  # a pyramid's normal force is the sum of its edges' (condim 3: 4 edges)
            edges = 2 * (con.dim[sel] - 1)
            fn = np.array([efc[a : a + e].sum() for a, e in zip(adr, edges, strict=True)])
        np.add.at(f, elem[sel], fn)
        total = float(f.sum())
        if total < MIN_FORCE_N:
            return
        xb = d.xpos[self._face]
        rot = d.xmat[self._face].reshape(3, 3)
        local = (con.pos[sel] - xb) @ rot  # body frame; face frame y is -body y
        self.cop[0] = float(fn @ local[:, 0]) / total
        self.cop[1] = -float(fn @ local[:, 1]) / total
        on = f > CONTACT_SHARE * total
        self.fraction = float(on.sum()) / self.n
        self.mask = sum(1 << int(i) for i in np.flatnonzero(on))

    def offset_mm(self) -> float:
        """|c| in mm."""
        return 1000.0 * math.hypot(float(self.cop[0]), float(self.cop[1]))


def mask_elements(mask: int, n: int) -> np.ndarray:
    """The elements a bit mask marks (bool, shape (n,))."""
    return np.array([(int(mask) >> i) & 1 == 1 for i in range(n)])


__all__ = [
    "CONTACT_SHARE",
    "MIN_FORCE_N",
    "ContactPatch",
    "cop_from_wrench",
    "mask_elements",
    "tilt_from_cop",
]
