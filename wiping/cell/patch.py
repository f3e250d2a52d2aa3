"""The flat sponge's contact as a user looks at it: pressure over the face, patch, centre of
pressure, from MuJoCo's contacts (the ground truth) and from the F/T sensor (what the
controller feels).

Face frame (:mod:`wiping.scene.face`): origin at the face's centre, x along the tool's x, y along
the tool's −y, z out of the face (−tool axis), so that the table pushes the face along +z.

From the contacts (:class:`ContactPatch`, read once per task tick, after its last physics step):
each element's normal force f_i (its contacts' normal components), the patch (the elements with
f_i > :data:`CONTACT_SHARE` Σ f), its area fraction (elements in the patch over all), and the
centre of pressure c = Σ f_i p_i / Σ f_i of the contact points p_i in the face plane. The read
runs compiled (the extension's ``contact_patch``, on the bindings' views of the contacts) when the
extension is built, with :meth:`ContactPatch.update_python` as its NumPy reference.

From the sensor (:func:`cop_from_wrench`): the contact wrench (f, τ) on the tool about the
sensor's origin, in its frame, shifted to the face centre r = (0, 0, L) (site frame, L the
distance along the axis) by τ_c = τ − r × f and turned into the face frame; with F_n = f_z::

    c = (−τ_y, τ_x) / F_n                                                             (28)

A tangential (friction) force in the face plane has no moment about x or y of the face centre,
so (28) holds while the face slides (``docs/method.md``, section 16). While the tool moves, the
wrench is the sensor's compensated for the tool's inertia first
(:meth:`wiping.runner.surface_frame.SurfaceFrame._face_contact`).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from wiping.errors import ModelError
from wiping.scene.face import FACE_BODY, FACE_HALF_X_M, FACE_HALF_Y_M, element_count, element_names

try:
    from wiping.cell._physics_loop import contact_patch as _compiled
except ImportError:  # the extension is optional (setup.py): the NumPy twin reads the patch
    _compiled = None  # type: ignore[assignment]

CONTACT_SHARE = 0.01
"""An element is in the patch when it carries more than this share of the face's force."""
_EDGES = np.arange(4)
"""The efc rows of a condim-3 contact's pyramid, from its ``efc_address``."""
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


def tilt_from_cop(
    cop_x: float,
    cop_y: float,
    fn: float,
    stiffness: tuple[float, float],
    edges_m: tuple[float, float] = (FACE_HALF_X_M, FACE_HALF_Y_M),
) -> tuple[float, float]:
    """The face's tilt against the table that the sensed moment means, eq. (29)'s δ, rad, about
    (−y_f, x_f): δ_x = c_x F_n / k_x and δ_y = c_y F_n / k_y for the tilt stiffness
    ``stiffness`` (k_x, k_y) (N m/rad, :meth:`FaceLayout.tilt_stiffness
    <wiping.scene.face.FaceLayout.tilt_stiffness>`), each bounded to the largest moment its
    edge (``edges_m``: the distances e_x, e_y of the face's edges from its centre) can carry,
    e F_n / k."""
    f = max(fn, 0.0)
    (kx, ky), (ex, ey) = stiffness, edges_m
    lim_x, lim_y = ex * f / kx, ey * f / ky
    dx = max(-lim_x, min(lim_x, cop_x * fn / kx))
    dy = max(-lim_y, min(lim_y, cop_y * fn / ky))
    return dx, dy


def _all_condim3(model: mujoco.MjModel, ids: np.ndarray) -> bool:
    """Whether every contact the geoms ``ids`` can make is condim 3: MuJoCo takes the condim of
    the geom of higher priority, or the larger of the two at equal priority."""
    pr, cd = model.geom_priority, model.geom_condim
    ty, af = model.geom_contype, model.geom_conaffinity
    mine, theirs = pr[ids][:, None], pr[None, :]
    dim = np.where(mine > theirs, cd[ids][:, None], np.where(mine < theirs, cd[None, :], 0))
    dim = np.where(mine == theirs, np.maximum(cd[ids][:, None], cd[None, :]), dim)
    can = ((ty[ids][:, None] & af[None, :]) | (ty[None, :] & af[ids][:, None])) != 0
    return bool(np.all(dim[can] == 3))


class ContactPatch:
    """The flat face's contacts of the current state (module docstring).

    Args:
        model: a model with the flat pad (:func:`wiping.scene.face.add_flat_pad`).
        data: its data.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.model, self.data = model, data
        names = element_names(element_count(model))
        self.n = len(names)
        ids = [model.geom(n).id for n in names]
        self.geom_ids = np.array(ids, dtype=np.intp)
        """The elements' geom ids, in :func:`element_names`'s order."""
        ng = model.ngeom
        if self.n > 62:
            raise ModelError(f"a face of {self.n} elements does not fit the patch's 62-bit mask")
        pair = np.full((ng, ng), self.n, dtype=np.int32)  # a contact's element, n: none
        for e, g in enumerate(ids):
            pair[g, :] = e
            pair[:, g] = e
        self._pair, self._key = pair.ravel(), np.array([ng, 1], dtype=np.intp)
        self._face = model.body(FACE_BODY).id
        self._xpos, self._xmat9 = data.xpos[self._face], data.xmat[self._face]
        self._xmat = self._xmat9.reshape(3, 3)
        self._elliptic = int(model.opt.cone) == int(mujoco.mjtCone.mjCONE_ELLIPTIC)
        self._fast = not self._elliptic and _all_condim3(model, self.geom_ids)
        self._bits = np.left_shift(1, np.arange(self.n, dtype=np.int64))
        self.forces = np.zeros(self.n)
        """Each element's normal force, N (the pressure distribution)."""
        self.fraction = 0.0
        """The patch's share of the face's elements."""
        self.cop = np.zeros(2)
        """The centre of pressure, face frame, m."""
        self.mask = 0
        """The patch as a bit mask (bit i: element i of :func:`element_names`)."""
        self.compiled = _compiled is not None
        """Whether :meth:`update` runs compiled (the extension's ``contact_patch``: the forces,
        patch and area as :meth:`update_python` gives them, to the bit; the CoP to rounding, as
        NumPy's product adds in its own order) or in NumPy."""

    def update(self) -> None:
        """Read the contacts of the current state (after a physics step or ``mj_forward``):
        :meth:`update_python`, compiled when the extension is built (a tenth of the time;
        ``tests/test_patch.py`` checks that both agree)."""
        d = self.data
        if _compiled is None or not self.compiled:
            self.update_python()
            return
        if d.ncon == 0:
            self.forces[:] = 0.0
            self.cop[:] = 0.0
            self.fraction, self.mask = 0.0, 0
            return
        con = d.contact
        self.fraction, self.mask = _compiled(
            d.efc_force,
            con.geom,
            con.efc_address,
            con.dim,
            con.pos,
            self._pair,
            self._elliptic,
            self._xpos,
            self._xmat9,
            self.forces,
            self.cop,
            CONTACT_SHARE,
            MIN_FORCE_N,
        )

    def update_python(self) -> None:
        """Read the contacts of the current state, in NumPy (the reference of :meth:`update`).

        Each element's force is its contacts' normal forces from ``efc_force`` (a pyramid's
        normal force is the sum of its 2 (dim − 1) edges), summed per element with one
        ``bincount`` over all contacts (the others go to a spare bin). When every contact is an
        element's (condim-3 pyramids, the contacts last in ``efc_force`` and 4 rows each) the
        normal forces are one reshape of the rows (:meth:`_read_rows`); else they are read at
        each contact's ``efc_address`` (:meth:`_read_fast`), or one by one where the model's
        contacts may not all be condim-3 pyramids (:meth:`_read_any`)."""
        d, f = self.data, self.forces
        self.fraction, self.mask = 0.0, 0
        self.cop[:] = 0.0
        ncon = d.ncon
        if ncon == 0:
            f[:] = 0.0
            return
        con = d.contact
        elem = self._pair[con.geom @ self._key]  # the element of each contact, or n
        n = self.n
        if self._fast and int(elem.max()) < n:
            fn = self._read_rows(int(con.efc_address[0]), ncon)
            if fn is None:
                fn = self._read_fast(con, elem)
        elif self._fast:
            fn = self._read_fast(con, elem)
        else:
            fn = self._read_any(con, elem)
        f[:] = np.bincount(elem, weights=fn, minlength=n + 1)[:n]
        total = float(f.sum())
        if total < MIN_FORCE_N:
            return
        # sum_i f_i (p_i - x_b) R, with f_i = 0 for the contacts of other geoms
        c = (fn @ con.pos - total * self._xpos) @ self._xmat
        self.cop[0], self.cop[1] = c.item(0) / total, -c.item(1) / total  # face y: -body y
        on = f > CONTACT_SHARE * total
        self.fraction = float(np.count_nonzero(on)) / n
        self.mask = int(on @ self._bits)

    def _read_rows(self, first: int, ncon: int) -> np.ndarray | None:
        """Each contact's normal force when the ``ncon`` contacts (all an element's: condim-3
        pyramids of 4 rows) fill ``efc_force`` from row ``first`` to its end, as MuJoCo orders
        them (contacts after the other constraints, each contact's rows together); ``None``
        when they do not (a contact without rows)."""
        rows = self.data.efc_force
        if rows.size - first != 4 * ncon:
            return None
        out: np.ndarray = rows[first:].reshape(ncon, 4).sum(axis=1)
        return out

    def _read_fast(self, con: object, elem: np.ndarray) -> np.ndarray:
        """Each contact's normal force on an element (0 for the others) when the elements'
        contacts are condim-3 pyramids, read at each contact's ``efc_address``."""
        adr = con.efc_address  # type: ignore[attr-defined]
        rows = adr[:, None] + _EDGES  # clipped: another pair's may be fewer
        fn: np.ndarray = self.data.efc_force.take(rows, mode="clip").sum(axis=1)
        fn[elem == self.n] = 0.0  # another pair's rows (an excluded contact's are not read)
        return fn

    def _read_any(self, con: object, elem: np.ndarray) -> np.ndarray:
        """:meth:`_read_fast` for any cone and condim."""
        efc = self.data.efc_force
        adr, dim = con.efc_address, con.dim  # type: ignore[attr-defined]
        fn = np.zeros(elem.size)
        for i in np.flatnonzero((elem < self.n) & (adr >= 0)):
            a, k = int(adr[i]), int(dim[i])
            # the normal row (elliptic, or frictionless), or a pyramid's 2 (dim - 1) edges
            fn[i] = efc[a] if self._elliptic or k == 1 else efc[a : a + 2 * (k - 1)].sum()
        return fn

    def yaw(self) -> float:
        """The face's heading: its x axis from the world's x about the world's z, rad."""
        rot = self.data.xmat[self._face]
        return math.atan2(float(rot[3]), float(rot[0]))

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
