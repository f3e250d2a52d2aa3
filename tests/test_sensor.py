"""F/T sensing (wiping.control.sensor): the block filter, weight compensation, noise, sign."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from wiping.cell import CellConfig, WipingCell
from wiping.control.sensor import FTSensor, SensorParams
from wiping.errors import ConfigError
from wiping.scene.builder import SceneParams, build_model

from helpers import in_contact, press, sponge_compression

NOISELESS = SensorParams(noise_std_n=0.0)
"""The default sensor has 0.2 N of noise; the tests of compensation and sign need none."""
K_ENV = 3000.0


# -- filter -----------------------------------------------------------------------------------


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
    press(cell, 10.0)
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
