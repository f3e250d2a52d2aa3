"""The payload the F/T sensor carries: the tool subtree's mass, centre of mass and inertia in the
sensor's frame.

The sensor (site ``ft_site``, origin O) sits between the flange and the tool; everything below it
(the tool body, the sponge, the face and its elements) is the payload whose weight is tared and
whose inertia the controller removes from the sensed wrench. For a payload of mass m, centre of
mass c and inertia I_O about O (site frame), moving rigidly with angular velocity ω and O's
acceleration a_O, the Newton–Euler equations about O give the wrench its contacts exert::

    f = f_s + m (a_O + ω̇ × c + ω × (ω × c))
    τ = τ_s + I_O ω̇ + ω × I_O ω + m c × a_O

(f_s, τ_s: the sensor's reading of the wrench the payload exerts on the flange, weight tared).
:meth:`wiping.runner.surface_frame.SurfaceFrame.contact_wrench` uses the terms linear in the
accelerations (the ω² ones are below 10⁻³ of them while wiping). Every quantity is taken with the
sponge's, the face's and the elements' joints at 0 (in the site frame the arm's configuration does
not matter): the payload as one rigid body.
"""

from __future__ import annotations

import mujoco
import numpy as np

from wiping.scene.builder import FT_SITE, TOOL_BODY


def tool_mass(model: mujoco.MjModel) -> float:
    """Mass of the tool subtree (tool + sponge) below the F/T sensor, kg (weight compensation)."""
    return float(model.body_subtreemass[model.body(TOOL_BODY).id])


def _kinematics(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    return data


def tool_com_in_ft_frame(model: mujoco.MjModel) -> np.ndarray:
    """Centre of mass c of the tool subtree in the ``ft_site`` frame (sponge at 0), m.

    With the subtree weight ``m g`` acting there, the sensor reads (site frame) the gravity wrench
    ``F = m R^T g``, ``τ = c × F`` on top of the contact wrench; subtract both to tare.
    """
    data = _kinematics(model)
    site = data.site(FT_SITE)
    com_world = data.subtree_com[model.body(TOOL_BODY).id]
    ret: np.ndarray = site.xmat.reshape(3, 3).T @ (com_world - site.xpos)
    return ret


def tool_bodies(model: mujoco.MjModel) -> list[int]:
    """The ids of the tool body and of every body below it."""
    root = model.body(TOOL_BODY).id
    ids = [root]
    for b in range(root + 1, model.nbody):  # a body's parent comes before it
        if int(model.body_parentid[b]) in ids:
            ids.append(b)
    return ids


def tool_inertia_in_ft_frame(model: mujoco.MjModel) -> np.ndarray:
    """Inertia I_O of the tool subtree about the ``ft_site`` origin, in its frame, kg m² (3 × 3).

    The sum over the subtree's bodies of each one's inertia about its own centre of mass, turned
    into the site frame, plus the parallel-axis term m_b (|r_b|² 𝟙 − r_b r_bᵀ) of its centre of
    mass r_b relative to O.
    """
    data = _kinematics(model)
    site = data.site(FT_SITE)
    rot = site.xmat.reshape(3, 3)
    inertia = np.zeros((3, 3))
    for b in tool_bodies(model):
        mass = float(model.body_mass[b])
        frame = rot.T @ data.ximat[b].reshape(3, 3)  # the body's inertia axes, site frame
        r = rot.T @ (data.xipos[b] - site.xpos)
        inertia += frame @ np.diag(model.body_inertia[b]) @ frame.T
        inertia += mass * (float(r @ r) * np.eye(3) - np.outer(r, r))
    return inertia


__all__ = ["tool_bodies", "tool_com_in_ft_frame", "tool_inertia_in_ft_frame", "tool_mass"]
