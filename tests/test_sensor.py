"""F/T sensing (wiping.control.sensor): filter, weight compensation, noise, sign, ground truth."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from wiping.cell import CellConfig, WipingCell
from wiping.control.sensor import (
    FTSensor,
    PadContactForce,
    SensorParams,
    block_matrices,
    lowpass_state_space,
    pad_contact_force_world,
    steady_state,
)
from wiping.errors import ConfigError, ModelError
from wiping.scene.builder import SceneParams, build_model
from wiping.scene.surface import SurfaceParams

from helpers import in_contact, sponge_compression

NOISELESS = SensorParams(noise_std_n=0.0)
"""The default sensor has 0.2 N of noise; the tests of compensation and sign need none."""
K_ENV = 3000.0
K_Z = 2000.0
TABLE_Z = 0.35


def _press(cell: WipingCell, force_n: float, seconds: float = 2.0) -> None:
    """Move onto the table at the work point with the depth that gives about ``force_n``."""
    target = np.array([0.55, 0.0, TABLE_Z - force_n * (1.0 / K_ENV + 1.0 / K_Z)])
    cell.move_to(target + np.array([0.0, 0.0, 0.01]), 1.0)
    cell.move_to(target, 0.5)
    for _ in range(round(seconds / cell.task_dt)):
        cell.set_target(target)
        cell.step_task()


# -- filter -----------------------------------------------------------------------------------


@pytest.mark.parametrize("order", [1, 2])
def test_lowpass_has_unit_dc_gain_and_cutoff(order: int) -> None:
    dt, fc = 1e-3, 20.0
    A, B, C, D = lowpass_state_space(order, fc, dt)
    for f, expect in ((0.0, 1.0), (fc, 1.0 / math.sqrt(2.0))):
        z = np.exp(1j * 2 * math.pi * f * dt)
        H = C @ np.linalg.solve(z * np.eye(A.shape[0]) - A, B) + D
        if order == 2 or f == 0.0:  # first order (matched pole) is -3 dB only approximately
            assert abs(abs(H) - expect) < 1e-9
        else:
            assert abs(abs(H) - expect) < 0.02


@pytest.mark.parametrize("order", [0, 1, 2])
def test_block_filter_equals_sample_by_sample(order: int) -> None:
    A, B, C, D = lowpass_state_space(order, 15.0, 1e-3)
    rng = np.random.default_rng(1)
    u = rng.normal(size=(12, 6))
    s = rng.normal(size=(A.shape[0], 6))
    # sample by sample
    y_seq = np.zeros_like(u)
    state = s.copy()
    for k in range(12):
        y_seq[k] = C @ state + D * u[k] if order else u[k]
        if order:
            state = A @ state + np.outer(B, u[k])
    # closed form for a block of 12
    O, T, An, Gam = block_matrices(A, B, C, D, 12)
    y_blk = T @ u + O @ s
    np.testing.assert_allclose(y_blk, y_seq, atol=1e-12)
    np.testing.assert_allclose(An @ s + Gam @ u, state, atol=1e-12)
    # steady state is a fixed point with output = input
    v = np.arange(6.0)
    ss = steady_state(A, B, v)
    if order:
        np.testing.assert_allclose(C @ ss + D * v, v, atol=1e-12)
        np.testing.assert_allclose(A @ ss + np.outer(B, v), ss, atol=1e-12)


def test_sensor_block_processing_equals_single_samples() -> None:
    model = build_model(SceneParams())
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    params = SensorParams(noise_std_n=0.0, filter_hz=30.0, filter_order=2)
    a = FTSensor(model, data, params, 1e-3, np.random.default_rng(0), block=4)
    b = FTSensor(model, data, params, 1e-3, np.random.default_rng(0), block=4)
    rng = np.random.default_rng(2)
    adr = int(model.sensor_adr[model.sensor("ft_force").id])
    for _ in range(5):
        for i in range(4):
            data.sensordata[adr : adr + 6] = rng.normal(size=6)
            a.record(i)
            b.update()
        a.process(4)
        np.testing.assert_allclose(a.wrench_site, b.wrench_site, atol=1e-12)


# -- weight compensation and sign ---------------------------------------------------------------


def test_weight_is_removed_in_free_space_at_any_orientation() -> None:
    cell = WipingCell(CellConfig(sensor=NOISELESS))
    tip = cell.tool_tip_pos()
    for _ in range(100):
        cell.set_target(tip)
        cell.step_task()
    assert np.linalg.norm(cell.measured_force_world()) < 0.02
    # tilt the tool by 30 degrees about world y
    q = np.zeros(4)
    home = cell.ik.home_quat
    tilt = np.array([math.cos(math.radians(15)), 0.0, math.sin(math.radians(15)), 0.0])
    mujoco.mju_mulQuat(q, tilt, home)
    cell.move_to(tip, 1.0, quat=q)
    for _ in range(250):
        cell.set_target(tip, quat=q)
        cell.step_task()
    z_tool = cell.data.site_xmat[cell.model.site("ft_site").id].reshape(3, 3)[:, 2]
    assert abs(z_tool[2] + math.cos(math.radians(30))) < 0.01  # really tilted
    assert np.linalg.norm(cell.measured_force_world()) < 0.02
    assert np.linalg.norm(cell.sensor.torque_site) < 0.01


def test_without_model_compensation_the_weight_shows_and_tare_removes_it() -> None:
    cell = WipingCell(CellConfig(sensor=SensorParams(noise_std_n=0.0, weight_compensation="none")))
    tip = cell.tool_tip_pos()
    for _ in range(100):
        cell.set_target(tip)
        cell.step_task()
    m = cell.sensor.mass
    np.testing.assert_allclose(cell.measured_force_world(), [0.0, 0.0, -m * 9.81], atol=0.02)
    cell.sensor.tare()
    for _ in range(20):
        cell.set_target(tip)
        cell.step_task()
    assert np.linalg.norm(cell.measured_force_world()) < 0.02


def test_static_press_sensor_matches_ground_truth_and_sponge() -> None:
    """Issue 2: sensor = mj_contactForce within 2 %, = k_env x compression within 2 %."""
    cell = WipingCell(CellConfig(sensor=NOISELESS))
    _press(cell, 10.0)
    assert in_contact(cell)
    measured = cell.measured_force_world()
    truth = cell.true_contact_force_world()
    spring = cell.k_env * sponge_compression(cell)
    assert truth[2] > 5.0
    assert abs(measured[2] - truth[2]) <= 0.02 * truth[2]
    assert abs(spring - truth[2]) <= 0.02 * truth[2]
    assert np.linalg.norm(measured[:2]) < 0.02 * truth[2]
    # sign convention: the table pushes the tool up (world +z); the tool points down, so in the
    # tool (site) frame the same force is along -z
    assert measured[2] > 0.0
    assert cell.sensor.force_site[2] < 0.0


def test_ground_truth_is_zero_without_contact() -> None:
    cell = WipingCell(CellConfig(sensor=NOISELESS))
    cell.step_task()
    assert not in_contact(cell)
    f = pad_contact_force_world(cell.model, cell.data, cell.model.geom("pad").id)
    np.testing.assert_array_equal(f, 0.0)


def test_the_contact_sensor_sums_what_mj_contact_force_sums() -> None:
    """The recorded ground truth (MuJoCo's contact sensor, netforce) against the Python sum of
    ``mj_contactForce`` over the pad's contacts, pressing and sliding on a tilted table."""
    tilted = SceneParams(surface=SurfaceParams(kind="tilted", tilt_deg=10.0))
    cell = WipingCell(CellConfig(scene=tilted, sensor=NOISELESS))
    _press(cell, 6.0)
    pad = cell.model.geom("pad").id
    start = cell.tool_tip_pos()
    out = np.full(3, np.nan)
    seen = 0
    for k in range(1500):
        dx = 0.05 * math.sin(2.0 * math.pi * k / 500)  # 0.05 m strokes along the slope
        cell.set_target(start + np.array([dx, 0.0, -0.002 - math.tan(math.radians(10.0)) * dx]))
        cell.step_task()
        reference = pad_contact_force_world(cell.model, cell.data, pad)
        cell._true_force.into(out)
        np.testing.assert_allclose(out, reference, rtol=0.0, atol=1e-12)
        seen += bool(np.any(reference))
    assert seen > 1000  # most ticks in contact


def test_a_model_without_the_pad_contact_sensor_is_one_line() -> None:
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    with pytest.raises(ModelError) as err:
        PadContactForce(model, mujoco.MjData(model), "pad_contact", 0)
    assert str(err.value) == (
        "model lacks the pad's contact sensor 'pad_contact' (<contact name=\"pad_contact\" "
        'geom1="pad" data="force" reduce="netforce"/> in models/tool.xml; mujoco>=3.3.5)'
    )


@pytest.mark.parametrize(
    "attrs", ['geom1="pad" data="force"', 'geom1="pad" data="force torque" reduce="netforce"',
              'geom1="table" data="force" reduce="netforce"']
)  # fmt: skip
def test_a_contact_sensor_that_is_not_the_pads_net_force_is_refused(attrs: str) -> None:
    """Another reduce gives one contact's force in its contact frame, another geom1 the
    opposite sign: both would be silently wrong."""
    model = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><geom name="table" type="plane" size="1 1 1"/>'
        '<body><freejoint/><geom name="pad" type="sphere" size="0.02"/></body></worldbody>'
        f'<sensor><contact name="pad_contact" {attrs}/></sensor></mujoco>'
    )
    with pytest.raises(ModelError) as err:
        PadContactForce(model, mujoco.MjData(model), "pad_contact", model.geom("pad").id)
    assert str(err.value) == (
        'sensor \'pad_contact\' must be <contact name="pad_contact" geom1="pad" data="force" '
        'reduce="netforce"/> on the pad geom 1'
    )


def test_external_push_below_the_sensor_is_measured() -> None:
    cell = WipingCell(CellConfig(sensor=NOISELESS))
    tip = cell.tool_tip_pos()
    push = np.array([5.0, 0.0, 0.0])
    cell.apply_tool_force(push)
    for _ in range(500):
        cell.set_target(tip)
        cell.step_task()
    np.testing.assert_allclose(cell.measured_force_world(), push, atol=0.05)


# -- noise and bias -----------------------------------------------------------------------------


def _free_space_samples(params: SensorParams, seed: int, n: int) -> np.ndarray:
    cell = WipingCell(CellConfig(sensor=params, seed=seed))
    tip = cell.tool_tip_pos()
    out = np.zeros((n, 3))
    for i in range(n):
        cell.set_target(tip)
        cell.step_task()
        out[i] = cell.sensor.raw_force_site
    return out


def test_noise_is_seeded_gaussian_and_bias_shifts_the_estimate() -> None:
    params = SensorParams(noise_std_n=0.2, bias_n=(0.5, 0.0, -1.0), filter_order=0)
    a = _free_space_samples(params, 3, 1500)
    b = _free_space_samples(params, 3, 1500)
    c = _free_space_samples(params, 4, 1500)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    np.testing.assert_allclose(a.mean(axis=0), [-0.5, 0.0, 1.0], atol=0.03)
    np.testing.assert_allclose(a.std(axis=0), 0.2, rtol=0.08)


def test_filter_reduces_noise() -> None:
    raw = _free_space_samples(SensorParams(noise_std_n=0.2, filter_order=0), 5, 600)
    cell = WipingCell(CellConfig(sensor=SensorParams(noise_std_n=0.2, filter_hz=20.0), seed=5))
    tip = cell.tool_tip_pos()
    filt = np.zeros((600, 3))
    for i in range(600):
        cell.set_target(tip)
        cell.step_task()
        filt[i] = cell.sensor.force_site
    assert filt[100:].std(axis=0).max() < 0.5 * raw.std(axis=0).min()


# -- bad input ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"noise_std_n": -0.1}, "noise_std_n must be in [0, 10], got -0.1"),
        ({"noise_std_nm": -1.0}, "noise_std_nm must be in [0, 10], got -1"),
        ({"bias_n": (0.0, 1.0)}, "bias_n must have 3 elements, got 2"),
        ({"bias_n": (0.0, 11.0, 0.0)}, "bias_n must be in [-10, 10], got 11"),
        ({"filter_hz": 0.0}, "filter_hz must be in [0.01, inf), got 0"),
        ({"filter_hz": 5e-324}, "filter_hz must be in [0.01, inf), got 4.94066e-324"),
        ({"filter_order": 3}, "filter_order must be in [0, 2], got 3"),
        (
            {"weight_compensation": "tare"},
            "weight_compensation must be one of 'model', 'none', got 'tare'",
        ),
    ],
)
def test_bad_sensor_params(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError) as exc:
        SensorParams(**kwargs)  # type: ignore[arg-type]
    assert str(exc.value) == message


def test_cutoff_above_nyquist_is_rejected() -> None:
    with pytest.raises(ConfigError) as exc:
        WipingCell(CellConfig(sensor=SensorParams(filter_hz=600.0)))
    assert str(exc.value) == "sensor.filter_hz must be < control.physics_hz / 2 (500 Hz), got 600"
