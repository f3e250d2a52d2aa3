"""Test helpers: looks into a :class:`~wiping.cell.WipingCell` that only the tests need.

The cell's own API is what the runner uses (targets, pushes, markers, tool pose and forces); these
read the rest straight from the MuJoCo model and data.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from wiping.app.outputs import OutputSet
from wiping.cell import CellConfig, ControlParams, WipingCell
from wiping.cell import loop as tick_loop
from wiping.control.ik import IKParams, TaskIK
from wiping.control.sensor import SensorParams
from wiping.scene import builder, tool
from wiping.scene.builder import SceneParams
from wiping.scene.robots import get_robot
from wiping.scene.tool import ToolParams


def in_contact(cell: WipingCell) -> bool:
    """Whether the pad touched anything in the last physics step."""
    m, d = cell.model, cell.data
    pad = m.geom(tool.PAD_GEOM).id
    return any(d.contact[i].geom1 == pad or d.contact[i].geom2 == pad for i in range(d.ncon))


def tcp_pos(cell: WipingCell) -> np.ndarray:
    """Position of the rigid ``tcp`` site (tool tip at zero compression), world, m."""
    mujoco.mj_kinematics(cell.model, cell.data)
    return np.array(cell.data.site(builder.TCP_SITE).xpos)


def sponge_compression(cell: WipingCell) -> float:
    """Compression of the sponge from its free-hanging rest, m (positive: pad pushed toward the
    flange). In a static contact ``k_env × compression`` is the pad's normal contact force."""
    m, d = cell.model, cell.data
    mujoco.mj_kinematics(m, d)
    j = m.joint(tool.SPONGE_JOINT).id
    axis = d.xaxis[j]
    tip = d.site(tool.TOOL_TIP_SITE).xpos
    flange = d.site(builder.FT_SITE).xpos
    sign = 1.0 if float(axis @ (tip - flange)) < 0.0 else -1.0
    q = float(d.qpos[m.jnt_qposadr[j]])
    mass = float(m.body_subtreemass[m.body(tool.SPONGE_BODY).id])
    k = float(np.ravel(m.jnt_stiffness[j])[0])
    free = float(m.qpos_spring[m.jnt_qposadr[j]]) + mass * float(m.opt.gravity @ axis) / k
    return sign * (q - free)


def press(cell: WipingCell, force_n: float, seconds: float = 2.0) -> None:
    """Move onto the default table (top at z = 0.35 m) at the work point with the depth that gives
    about ``force_n`` with the default sponge (3000 N/m) and z stiffness (2000 N/m), and hold."""
    target = np.array([0.55, 0.0, 0.35 - force_n * (1.0 / 3000.0 + 1.0 / 2000.0)])
    cell.move_to(target + np.array([0.0, 0.0, 0.01]), 1.0)
    cell.move_to(target, 0.5)
    for _ in range(round(seconds / cell.task_dt)):
        cell.set_target(target)
        cell.step_task()


def joint_state(cell: WipingCell) -> tuple[np.ndarray, np.ndarray]:
    """The arm's joint angles (rad) and velocities (rad/s)."""
    n = cell.robot.ndof
    return np.array(cell.data.qpos[:n]), np.array(cell.data.qvel[:n])


def _have_offscreen_gl() -> bool:
    from wiping.errors import WipingError
    from wiping.perception.renderer import check_offscreen_gl

    try:
        check_offscreen_gl()
    except WipingError:
        return False
    return True


needs_gl = pytest.mark.skipif(
    not _have_offscreen_gl(), reason="no offscreen OpenGL (MUJOCO_GL=egl with Mesa's EGL)"
)
"""Skip a test that renders where no offscreen OpenGL backend works."""


LOOP_TABLE_Z = 0.35
"""The table height of the cells of :func:`loop_cell`."""


def loop_cell(
    monkeypatch: pytest.MonkeyPatch,
    loop: str,
    sensor: SensorParams | None = None,
    **control: object,
) -> WipingCell:
    """A cell with μ = 0.3 whose tick loop (``"python"`` or ``"compiled"``) is chosen by the
    environment variable, for the tests that compare the two loops."""
    monkeypatch.setenv(tick_loop.ENV, loop)
    config = CellConfig(
        scene=SceneParams(tool=ToolParams(friction=0.3)),
        sensor=sensor or SensorParams(),
        control=ControlParams(**control),
    )
    return WipingCell(config)


def loop_wipe(cell: WipingCell, ticks: int) -> np.ndarray:
    """Into contact, then ±0.12 m at 0.5 Hz along x; per tick [qpos, qvel, ctrl, the tick's watch
    (the joints' speeds and the torques per physics step, flattened), F/T wrench]."""
    centre = np.array([0.55, 0.0, LOOP_TABLE_Z - 6.0 * (1.0 / 3000.0 + 1.0 / 2000.0)])
    cell.move_to(centre + np.array([0.0, 0.0, 0.01]), 0.4)
    cell.move_to(centre, 0.3)
    d = cell.data
    out = []
    for k in range(ticks):
        t = (k + 1) * cell.task_dt
        cell.set_target(centre + np.array([0.12 * math.sin(math.pi * t), 0.0, 0.0]))
        cell.step_task()
        watch = cell.workspace["watch"].ravel()
        out.append(np.concatenate([d.qpos, d.qvel, d.ctrl, watch, cell.sensor.wrench_site]))
    return np.array(out)


def listing(folder: Path) -> list[str]:
    """The names in ``folder``, sorted."""
    return sorted(p.name for p in folder.iterdir())


def write_set(target: Path, files: dict[str, str]) -> list[Path]:
    """An output set of ``files`` (name → text) committed into ``target``."""
    with OutputSet.open(target) as out:
        for name, text in files.items():
            out.place(name).write_text(text)
        return out.commit(command="test")


IK_STROKE_M = 0.12
"""The half stroke of :func:`ik_stroke` (m)."""
IK_FREQ_HZ = 0.5
"""The stroke frequency of :func:`ik_stroke` (Hz)."""


def task_ik(robot: str = "iiwa14", **kwargs: object) -> TaskIK:
    """An IK on a fresh scene of ``robot``, with its spec's joints, limits and home."""
    spec = get_robot(robot)
    model = builder.build_model(SceneParams(robot=robot))
    return TaskIK(model, spec.joint_names, spec.qd_max, spec.home, IKParams(**kwargs))  # type: ignore[arg-type]


def ik_stroke(centre: np.ndarray, t: float) -> np.ndarray:
    """The stroke along x about ``centre`` at time ``t``."""
    return centre + np.array([IK_STROKE_M * math.sin(2 * math.pi * IK_FREQ_HZ * t), 0.0, 0.0])


def rrd_rows(path: Path) -> dict[str, int]:
    """The rows per entity path of a ``.rrd`` file's non-static chunks."""
    from rerun.chunk import RrdReader

    rows: dict[str, int] = {}
    for chunk in RrdReader(path).stream().to_chunks():
        if not chunk.is_static:
            rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    return rows


GOVERNED_DT = 0.004


def governed_series(scales: list[float], extent: float = 0.2) -> dict[str, np.ndarray]:
    """Periods of a stroke of peak-to-peak ``extent`` along x at Ω = π, period k executed at the
    constant scale ``scales[k - 1]`` (so it lasts 2 s / s)."""
    t, phase, period, scale = [], [], [], []
    clock = 0.0
    for k, s in enumerate(scales, start=1):
        n = round(2.0 / s / GOVERNED_DT)
        for i in range(n):
            t.append(clock)
            phase.append(2.0 * math.pi * i / n)
            period.append(k)
            scale.append(s)
            clock += GOVERNED_DT
    phi = np.array(phase)
    x = 0.55 + 0.5 * extent * np.sin(phi)
    pos = np.stack([x, np.zeros_like(x), np.full_like(x, 0.03)], axis=1)
    return {
        "t": np.array(t),
        "period": np.array(period),
        "omega": np.full(len(t), math.pi),
        "phase_rate_scale": np.array(scale),
        "tool_pos": pos,
        "target": pos.copy(),
        "joint_speed_ratio": 0.9 * np.abs(np.cos(phi)),
        "phase": phi,
    }
