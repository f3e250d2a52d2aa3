"""The wiping tool's parameters and how they are written into the scene.

The tool (``models/tool.xml``) is flange → F/T sensor (``ft_site``) → holder → a light sponge body
on a sprung slide joint (``sponge_joint``, stiffness k_env, damping c) → a spherical pad. The sponge
is the environment's compliance made explicit: in a static contact the pad's normal force is exactly
``k_env × compression`` (see ``docs/simulation.md``). :func:`configure_tool` writes the parameters
below into a :class:`mujoco.MjSpec` that already contains the tool.

:class:`ToolParams` is also the ``tool`` section of a scenario: its defaults and ranges are the
scenario's.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco

from wiping.scene.face import FACE_SHAPES, add_flat_pad, face_layout
from wiping.util.validation import check_choice, check_positive, check_range, check_vector

SPONGE_BODY = "sponge"
SPONGE_JOINT = "sponge_joint"
PAD_GEOM = "pad"
PAD_VISUAL_GEOM = "pad_visual"
TOOL_TIP_SITE = "tool_tip"
PAD_KINDS = ("sphere", "flat")
"""``tool.pad``: the 25 mm sphere, or the flat sponge (the default: :mod:`wiping.scene.face`)."""
GRAVITY_M_S2 = 9.81
"""Gravity used for the sponge's spring pre-load (the model's own gravity is 9.81 m/s²)."""


@dataclass(frozen=True)
class ToolParams:
    """The compliant sponge and the pad's contact.

    Attributes:
        k_env_n_per_m: sponge (environment) stiffness k_env, N/m, in [100, 1e5] (the sponge's
            20 mm travel holds 2 N at 100 N/m).
        damping_n_s_per_m: sponge damping c, N s/m, in [0, 1e4].
        friction: sliding friction coefficient μ of the pad, in [0, 2].
        pad_radius_m: radius of the spherical pad, m, in [0.01, 0.04]; its lowest point stays at the
            tool tip (flange to tip 0.13 m).
        contact_solimp: the pad contact's ``solimp`` (dmin, dmax, width, midpoint, power). The
            default dmin = 0.05 lets the pad sit ≈ 0.57 mm deep at 6 N instead of at distance 0,
            which stops it popping off the table while sliding, also at 4 N, T = 1.5 s or
            μ = 0.2, where dmin = 0.1 still lost a few samples every period
            (``docs/simulation.md``, section 3).
        contact_solref: the pad contact's ``solref`` (time constant s, damping ratio).
        pad: ``"flat"`` (the default: a face of small sprung spheres on a tilt-compliant mount,
            ``face_shape``, :mod:`wiping.scene.face`; ``pad_radius_m`` is then unused) or
            ``"sphere"`` (the rounded pad of radius ``pad_radius_m``, the default before 0.3:
            one contact point whatever the tool's tilt, and cheaper, ``docs/simulation.md``).
        face_tilt_stiffness_nm_per_rad: the flat face's tilt stiffness about its centre, per
            axis, N m/rad, in [0.05, 100].
        face_tilt_range_deg: how far the flat face tilts on its mount, deg, in [0.1, 30] (MuJoCo
            takes no joint of empty range; 0.1° is a stiff mount).
        face_element_stiffness_n_per_m: with the flat pad, each element's own spring along the
            face's normal, N/m, in [0, 1e4]: the sponge's local give, with which the face
            conforms to a curved table. The default 400 N/m on the disc's seven elements is
            2800 N/m over the face, about ``k_env``; 0 makes the elements rigid on the face
            (``docs/simulation.md``, "The flat sponge").
        face_shape: the flat pad's face, ``"disc"`` (the default: 6 cm across, 7 elements, which
            follows a table curved over a short length, :data:`wiping.scene.face.DISC_RADIUS_M`)
            or ``"rectangle"`` (12 × 5 cm, 21 elements, its long side along the stroke: the
            seed's sponge; its 12 cm span most of the wave's 16 cm wavelength).
    """

    k_env_n_per_m: float = 3000.0
    damping_n_s_per_m: float = 30.0
    friction: float = 0.3
    pad_radius_m: float = 0.025
    contact_solimp: tuple[float, float, float, float, float] = (0.05, 0.95, 0.002, 0.5, 2.0)
    contact_solref: tuple[float, float] = (0.004, 1.0)
    pad: str = "flat"
    face_tilt_stiffness_nm_per_rad: float = 2.0
    face_tilt_range_deg: float = 5.0
    face_element_stiffness_n_per_m: float = 400.0
    face_shape: str = "disc"

    def __post_init__(self) -> None:
        check_choice("pad", self.pad, PAD_KINDS)
        check_choice("face_shape", self.face_shape, FACE_SHAPES)
        check_range(
            "face_tilt_stiffness_nm_per_rad", self.face_tilt_stiffness_nm_per_rad, 0.05, 100.0
        )
        check_range("face_tilt_range_deg", self.face_tilt_range_deg, 0.1, 30.0)
        check_range("face_element_stiffness_n_per_m", self.face_element_stiffness_n_per_m, 0.0, 1e4)
        check_range("k_env_n_per_m", self.k_env_n_per_m, 100.0, 1e5)
        check_range("damping_n_s_per_m", self.damping_n_s_per_m, 0.0, 1e4)
        check_range("friction", self.friction, 0.0, 2.0)
        check_range("pad_radius_m", self.pad_radius_m, 0.01, 0.04)
        imp = check_vector("contact_solimp", self.contact_solimp, 5)
        check_range("contact_solimp[0]", imp[0], 0.0, 1.0, lo_open=True, hi_open=True)
        check_range("contact_solimp[1]", imp[1], 0.0, 1.0, lo_open=True, hi_open=True)
        check_range("contact_solimp[2]", imp[2], 0.0, 0.1, lo_open=True)
        check_range("contact_solimp[3]", imp[3], 0.0, 1.0, lo_open=True, hi_open=True)
        check_range("contact_solimp[4]", imp[4], 1.0, 10.0)
        ref = check_vector("contact_solref", self.contact_solref, 2)
        check_range("contact_solref[0]", ref[0], 0.0, 1.0, lo_open=True)
        check_positive("contact_solref[1]", ref[1])

    @property
    def normal_stiffness_n_per_m(self) -> float:
        """The pad's stiffness along the tool axis with its whole face bearing, N/m: ``k_env``
        for the sphere and a rigid face; for sprung elements ``k_env`` in series with the n
        elements' springs side by side, 1 / (1/k_env + 1/(n k_e)) (the disc's default,
        7 × 400 N/m: 1448 N/m). The runner's model of the pad (the start's depth, the compression
        rate of eq. (27)) takes this one."""
        k_e = self.face_element_stiffness_n_per_m
        if self.pad != "flat" or k_e == 0.0:
            return self.k_env_n_per_m
        n = face_layout(self.face_shape).n
        return 1.0 / (1.0 / self.k_env_n_per_m + 1.0 / (n * k_e))


def sponge_preload_m(sponge_mass_kg: float, k_env_n_per_m: float) -> float:
    """Spring reference of ``sponge_joint``: ``q_ref = m g / k_env`` (m).

    With the tool pointing down the sponge then hangs at q = 0 in free air, and in a static contact
    ``F_n − m g − k (q − q_ref) = 0`` gives ``F_n = k_env q`` exactly.
    """
    return sponge_mass_kg * GRAVITY_M_S2 / k_env_n_per_m


def configure_tool(spec: mujoco.MjSpec, tool: ToolParams) -> None:
    """Write ``tool`` into ``spec``: sponge stiffness, damping and pre-load (for the weight of
    everything the sponge's spring carries: the sponge body, and the flat pad's face), pad size,
    friction and contact parameters (the pad's lowest point stays at the ``tool_tip`` site)."""
    joint = spec.joint(SPONGE_JOINT)
    joint.stiffness = [tool.k_env_n_per_m, 0.0, 0.0]  # linear term only (mujoco 4: polynomial)
    joint.damping = [tool.damping_n_s_per_m, 0.0, 0.0]
    carried = float(spec.body(SPONGE_BODY).mass)
    tip_z = float(spec.site(TOOL_TIP_SITE).pos[2])
    r = tool.pad_radius_m
    for name in (PAD_GEOM, PAD_VISUAL_GEOM):
        geom = spec.geom(name)
        geom.size = [r, 0.0, 0.0]
        geom.pos = [0.0, 0.0, tip_z - r]
    pad = spec.geom(PAD_GEOM)
    pad.friction = [tool.friction, 0.005, 0.0001]
    pad.solimp = list(tool.contact_solimp)
    pad.solref = list(tool.contact_solref)
    if tool.pad == "flat":
        carried += add_flat_pad(
            spec,
            pad,
            tip_z,
            tool.face_tilt_stiffness_nm_per_rad,
            tool.face_tilt_range_deg,
            tool.face_element_stiffness_n_per_m,
            tool.face_shape,
            GRAVITY_M_S2,
        )
    joint.springref = sponge_preload_m(carried, tool.k_env_n_per_m)


__all__ = ["PAD_KINDS", "ToolParams", "configure_tool", "sponge_preload_m"]
