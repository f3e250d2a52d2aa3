"""The ground truth of the contact (wiping.control.contact): MuJoCo's contact sensor on the pad
against the Python sum of mj_contactForce, and the sensor's checks."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from wiping.cell import CellConfig, WipingCell
from wiping.control.contact import PadContactForce, pad_contact_force_world
from wiping.control.sensor import SensorParams
from wiping.errors import ModelError
from wiping.scene.builder import SceneParams
from wiping.scene.face import element_count, element_names
from wiping.scene.surface import SurfaceParams
from wiping.scene.tool import ToolParams

from helpers import in_contact, press

NOISELESS = SensorParams(noise_std_n=0.0)


def test_ground_truth_is_zero_without_contact() -> None:
    cell = WipingCell(CellConfig(sensor=NOISELESS))
    cell.step_task()
    assert not in_contact(cell)
    f = pad_contact_force_world(cell.model, cell.data, cell.model.geom("pad").id)
    np.testing.assert_array_equal(f, 0.0)


@pytest.mark.parametrize("pad", ["sphere", "flat"])
def test_the_contact_sensor_sums_what_mj_contact_force_sums(pad: str) -> None:
    """The recorded ground truth (MuJoCo's contact sensor, netforce) against the Python sum of
    ``mj_contactForce`` over the pad's contacts (the flat face's: over its elements'), pressing
    and sliding on a tilted table."""
    tilted = SceneParams(
        surface=SurfaceParams(kind="tilted", tilt_deg=10.0), tool=ToolParams(pad=pad)
    )
    cell = WipingCell(CellConfig(scene=tilted, sensor=NOISELESS))
    press(cell, 6.0)
    geoms = [cell.model.geom(name).id for name in element_names(element_count(cell.model))]
    start = cell.tool_tip_pos()
    out = np.full(3, np.nan)
    seen = 0
    for k in range(1500):
        dx = 0.05 * math.sin(2.0 * math.pi * k / 500)  # 0.05 m strokes along the slope
        cell.set_target(start + np.array([dx, 0.0, -0.002 - math.tan(math.radians(10.0)) * dx]))
        cell.step_task()
        reference = sum(pad_contact_force_world(cell.model, cell.data, g) for g in geoms)
        out[...] = cell.true_contact_force_world()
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
