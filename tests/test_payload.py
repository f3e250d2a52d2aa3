"""The payload below the F/T sensor (wiping.scene.payload): its mass, centre of mass and inertia
in the sensor's frame, checked against MuJoCo's own subtree quantities."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from wiping.scene.builder import FT_SITE, TOOL_BODY, SceneParams, build_model
from wiping.scene.payload import (
    tool_bodies,
    tool_com_in_ft_frame,
    tool_inertia_in_ft_frame,
    tool_mass,
)
from wiping.scene.tool import ToolParams

SPHERE = ToolParams(pad="sphere")


def test_the_sphere_tools_mass_and_centre_of_mass() -> None:
    """(0.4 kg at 3 cm + 0.05 kg at 8 + 2 cm) / 0.45 kg on the tool axis."""
    model = build_model(SceneParams(tool=SPHERE))
    assert tool_mass(model) == pytest.approx(0.45)
    com = tool_com_in_ft_frame(model)
    np.testing.assert_allclose(com, [0.0, 0.0, (0.4 * 0.03 + 0.05 * 0.10) / 0.45], atol=1e-9)


def test_the_tool_bodies_are_its_subtree() -> None:
    model = build_model(SceneParams())  # the disc: tool, sponge, face, seven elements
    ids = tool_bodies(model)
    assert ids[0] == model.body(TOOL_BODY).id
    assert len(ids) == 10
    assert sum(float(model.body_mass[b]) for b in ids) == pytest.approx(tool_mass(model))


@pytest.mark.parametrize("tool", [SPHERE, ToolParams(), ToolParams(face_shape="rectangle")])
def test_the_inertia_gives_mujocos_angular_momentum(tool: ToolParams) -> None:
    """With the arm turning and the payload's own joints at rest, MuJoCo's angular momentum of
    the tool subtree about its centre of mass is I_c ω, I_c = I_O − m (|c|² 𝟙 − c cᵀ)."""
    model = build_model(SceneParams(tool=tool))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    rng = np.random.default_rng(0)
    data.qvel[:7] = rng.uniform(-1.0, 1.0, 7)
    mujoco.mj_forward(model, data)
    mujoco.mj_subtreeVel(model, data)
    root = model.body(TOOL_BODY).id
    rot = data.site(FT_SITE).xmat.reshape(3, 3)
    omega = rot.T @ data.cvel[root][:3]  # the tool's angular velocity, site frame
    m, c = tool_mass(model), tool_com_in_ft_frame(model)
    inertia = tool_inertia_in_ft_frame(model)
    i_com = inertia - m * (float(c @ c) * np.eye(3) - np.outer(c, c))
    np.testing.assert_allclose(inertia, inertia.T, atol=1e-15)
    got = rot.T @ data.subtree_angmom[root]
    np.testing.assert_allclose(got, i_com @ omega, rtol=1e-9, atol=1e-12)
