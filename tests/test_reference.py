"""The impedance's reference of a tick (wiping.control.reference): the one sparse map of the two
setpoints writes what the setpoint, interpolation and feed-forward calls write one by one."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from wiping.control.impedance import CartesianImpedance, ImpedanceParams
from wiping.control.reference import two_terms
from wiping.control.setpoint import SetpointPair
from wiping.scene.builder import SceneParams, build_model


def _pair(n: int, rng: np.random.Generator) -> SetpointPair:
    pair = SetpointPair(n, 0.004)
    pair.rows[...] = rng.normal(size=pair.rows.shape)
    for s in (pair.previous, pair.latest):  # proper rotations
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        s.R[...] = q * np.sign(np.linalg.det(q))
    return pair


@pytest.mark.parametrize("interpolate", [True, False])
def test_set_tick_equals_the_three_calls(interpolate: bool) -> None:
    model = build_model(SceneParams())
    rng = np.random.default_rng(3)
    pair = _pair(model.nu, rng)
    refs = []
    for one_map in (True, False):
        data = mujoco.MjData(model)
        data.qpos[: model.nu] = model.key("home").qpos[: model.nu]
        mujoco.mj_forward(model, data)
        imp = CartesianImpedance(model, data, ImpedanceParams())
        ref = imp.reference
        if one_map:
            ref.set_tick(pair, 4, interpolate)
        else:
            start, latest = (pair.previous if interpolate else pair.latest), pair.latest
            ref.set_reference(start.x, latest.R, latest.twist, start.q, latest.qd)
            if interpolate:
                ref.interpolate_to(latest.x, latest.q, 4)
            ref.set_feedforward(latest.qdd, latest.qd)
        assert ref.interpolating is interpolate
        n, ws = imp.n, imp.workspace
        tff = ws["big"][2 * n]  # τ_ff, row 2n of the law's stack
        quantities = [ref.x_ref, ref.R_ref, ref.mrot, ref.xd_ref, ws["ev2"][6:], ref.q_ref]
        quantities += [ref.qd_ref, ref.w2t[0, n : 2 * n], ref.dx, ref.dq, ref.kdx6, tff]
        refs.append(np.concatenate([np.ravel(a) for a in quantities]))
    np.testing.assert_allclose(refs[0], refs[1], rtol=0.0, atol=1e-12)


def test_two_terms_splits_a_matrix_of_two_nonzeros_per_row() -> None:
    L = np.array([[0.0, 2.0, 0.0, -1.0], [0.0, 0.0, 0.0, 0.0], [3.0, 0.0, 0.0, 0.0]])
    index, coef = two_terms(L)
    v = np.array([1.0, 10.0, 100.0, 1000.0])
    np.testing.assert_array_equal(coef[0] * v[index[0]] + coef[1] * v[index[1]], L @ v)
    with pytest.raises(ValueError, match=r"^row 0 has 3 non-zeros$"):
        two_terms(np.ones((1, 3)))
