"""The ground truth of the contact: the net force of the pad's contacts, as MuJoCo computes it.

:class:`PadContactForce` reads MuJoCo's contact sensor on the pad (the recorded ``force_true``);
:func:`pad_contact_force_world` sums ``mj_contactForce`` over the pad's contacts in Python, the
reference the tests hold it to. Neither is seen by the controller: it senses through the F/T
sensor (:mod:`wiping.control.sensor`).
"""

from __future__ import annotations

import mujoco
import numpy as np

from wiping.errors import ModelError


def pad_contact_force_world(
    model: mujoco.MjModel, data: mujoco.MjData, geom_id: int, out: np.ndarray | None = None
) -> np.ndarray:
    """Sum of the contact forces on geom ``geom_id`` (the pad), world frame, N.

    ``mj_contactForce`` gives the force in the contact frame (rows of ``contact.frame``: normal,
    tangents), the normal pointing from ``geom1`` to ``geom2``; the force on ``geom2`` is
    ``+frameᵀ f``, on ``geom1`` its negative.
    """
    res = np.zeros(3) if out is None else out
    res[...] = 0.0
    ncon = data.ncon
    if ncon == 0:
        return res
    con = data.contact
    first, second = con.geom1.tolist(), con.geom2.tolist()
    frames = None
    for i in range(ncon):
        g2 = second[i]
        if g2 == geom_id or first[i] == geom_id:
            if frames is None:
                frames = con.frame.reshape(-1, 3, 3)
                f6 = np.empty(6)
                f3, fw = f6[:3], np.empty(3)
            mujoco.mj_contactForce(model, data, i, f6)
            f3.dot(frames[i], out=fw)  # frameᵀ f
            if g2 == geom_id:
                res += fw
            else:
                res -= fw
    return res


_REDUCE_NETFORCE = 3
"""The contact sensor's ``reduce="netforce"`` (its second integer parameter)."""


class PadContactForce:
    """:func:`pad_contact_force_world` computed by MuJoCo: the model's contact sensor on the pad
    (``data="force"``, ``reduce="netforce"``: the net force of all the pad's contacts, world
    frame, as the pad pushes on what it touches), read as the force on the pad. It sums in C what
    :func:`pad_contact_force_world` sums in Python, the same contacts and forces (equal to
    rounding, ~1e-15 N), at the cost of a read instead of a loop over the contacts.

    Args:
        model: the model; it must have the sensor ``sensor``.
        data: the MjData it reads.
        sensor: the contact sensor's name.
        geom_id: the pad geom, the sensor's ``geom1``.
        body_id: with the flat pad (:mod:`wiping.scene.face`), its ``face`` body, the sensor's
            ``body1`` instead (the net force of all the face's elements' contacts); −1: none.

    Raises:
        ModelError: no such sensor, or not a force-only netforce contact sensor on ``geom_id``
            (another ``reduce`` gives one contact's force in its contact frame, another
            ``geom1`` the opposite sign).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        sensor: str,
        geom_id: int,
        body_id: int = -1,
    ) -> None:
        on = 'geom1="pad"' if body_id < 0 else 'body1="face"'
        spec = f'<contact name="{sensor}" {on} data="force" reduce="netforce"/>'
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, sensor)
        if sid < 0:
            raise ModelError(
                f"model lacks the pad's contact sensor {sensor!r} ({spec} in models/tool.xml; "
                "mujoco>=3.3.5)"
            )
        found = (
            int(model.sensor_type[sid]),
            int(model.sensor_objtype[sid]),
            int(model.sensor_objid[sid]),
            tuple(int(v) for v in model.sensor_intprm[sid][:2]),
        )
        body_obj = mujoco.mjtObj.mjOBJ_BODY
        if int(model.sensor_objtype[sid]) == int(mujoco.mjtObj.mjOBJ_XBODY):
            body_obj = mujoco.mjtObj.mjOBJ_XBODY  # the face's subtree (compliant elements)
        wanted = (
            int(mujoco.mjtSensor.mjSENS_CONTACT),
            int(mujoco.mjtObj.mjOBJ_GEOM if body_id < 0 else body_obj),
            geom_id if body_id < 0 else body_id,
            (1 << int(mujoco.mjtConDataField.mjCONDATA_FORCE), _REDUCE_NETFORCE),
        )
        if found != wanted:
            where = f"the pad geom {geom_id}" if body_id < 0 else f"the face body {body_id}"
            raise ModelError(f"sensor {sensor!r} must be {spec} on {where}")
        adr = int(model.sensor_adr[sid])
        self._reading = data.sensordata[adr : adr + 3]  # a view: the current value

    def into(self, out: np.ndarray) -> None:
        """The sum of the pad's contact forces, world frame, N, written into ``out`` (shape (3,)):
        the force on the pad, of the last ``mj_step2`` or ``mj_forward``."""
        np.subtract(0.0, self._reading, out=out)  # 0 − (+0) is +0, as the sum of no contacts
