"""Ground-truth visibility of the markers (wiping.perception.visibility): rays against the drawn
geoms, no rendering."""

from __future__ import annotations

import mujoco
import numpy as np

from wiping.perception.tracker import Intrinsics
from wiping.perception.visibility import Visibility
from wiping.scene.builder import MARKER_BODIES, SceneParams, build_model
from wiping.scene.camera import CAMERA_NAME, CameraParams


def test_visible_in_the_open_hidden_by_the_arm_or_the_table_and_out_of_view() -> None:
    model = build_model(SceneParams(markers=True, camera=CameraParams()))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    ids = [model.body_mocapid[model.body(b).id] for b in MARKER_BODIES]
    data.mocap_pos[ids[0]] = (0.72, 0.0, 0.37)  # above the table, in view
    data.mocap_pos[ids[1]] = (0.70, 0.05, 0.25)  # under the table top
    mujoco.mj_forward(model, data)
    geoms = [int(np.flatnonzero(model.geom_bodyid == model.body(b).id)[0]) for b in MARKER_BODIES]
    cid = model.camera(CAMERA_NAME).id
    K = Intrinsics.from_fovy(160, 120, float(model.cam_fovy[cid]))
    vis = Visibility(model, geoms, K)
    t, R = np.array(data.cam_xpos[cid]), np.array(data.cam_xmat[cid]).reshape(3, 3)
    assert vis.share(data, geoms[0], t, R) == 1.0
    assert vis.share(data, geoms[1], t, R) == 0.0
    assert vis.visible(data, t, R).tolist() == [True, False]
    data.mocap_pos[ids[0]] = (0.70, 0.05, 0.40)  # mostly behind the arm's wrist (home pose)
    mujoco.mj_forward(model, data)
    assert 0.0 < vis.share(data, geoms[0], t, R) < 0.5
    assert not vis.visible(data, t, R)[0]
    data.mocap_pos[ids[0]] = (0.0, 1.0, 1.5)  # parked: outside the image
    mujoco.mj_forward(model, data)
    assert vis.share(data, geoms[0], t, R) == 0.0
