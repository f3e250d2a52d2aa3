"""Offscreen RGB-D rendering of the cell's fixed camera with MuJoCo's own renderer.

One :class:`CameraRenderer` owns an OpenGL context (``mujoco.GLContext``: EGL with
``MUJOCO_GL=egl``, the headless default of the command line; OSMesa with ``MUJOCO_GL=osmesa``) and
a MuJoCo render context for a *render copy* of the cell's model. One call renders the scene from
the model's camera :data:`~wiping.scene.camera.CAMERA_NAME` and reads colour and depth from the
same frame (``mjr_readPixels``): the arm's visual geoms, the table, the tutor's hand and the
markers are drawn as the viewer would draw them, so what hides a marker in the image is what
hides it in the world.

Depth: the depth buffer holds d ∈ [0, 1] of a perspective projection with near plane
n = ``znear · extent`` and far plane f = ``zfar · extent`` (``model.vis.map``, ``model.stat``); the
distance along the optical axis is

    z = n / (1 − d (1 − n / f))

(the same conversion as ``mujoco.Renderer``), metres, for every pixel.

Cost: with software OpenGL (Mesa's llvmpipe, what EGL gives on a machine without a GPU) a frame
of the full scene costs about 10 ms at 160 × 120, most of it in the infinite floor plane (drawn
as a fine grid out to the far plane), the 28 × 16 tessellation of the arm's capsules and
spheres, shadows, reflections and 4 × multisampling. The render copy changes only how things
are drawn, never where: the floor is a 4 m plane with a 1 m grid, curved geoms use 6 × 4
facets, and shadows, reflections, the skybox and multisampling are off (each pixel is one
surface's colour); the skybox's texture, never drawn, is cut to 8 pixels so that making the render
context does not upload its 512 × 3072 texels (0.14 s). One change is visible: planes (the floor)
are drawn in the mean colour of their texture instead of the texture itself. The floor lies behind
the whole image, and sampling its mipmapped texture at every pixel is a quarter of a software
frame (measured: 1.6 instead of 2.2 ms); in the camera's view it is the blue-grey background
above the table, and the tracker's colour test rejects both of its checker colours alike.
Measured here: 1.5–2 ms a frame (``wiping bench --only perception``).

Rendering is split in two, :meth:`CameraRenderer.submit` (copy the scene, issue and flush the
frame's drawing commands) and :meth:`CameraRenderer.read` (read colour and depth back); the image
does not depend on when it is read, the scene being copied at ``submit``. Reading a frame back a
tick after submitting it would let llvmpipe's worker thread rasterise it on the other core while
the loop simulates; measured on the shared 2-core machine (where the other core is rarely idle)
it cost more than rendering in the loop's thread, so the pipeline reads at once, and unless
``LP_NUM_THREADS`` is set the renderer asks llvmpipe to rasterise in the calling thread
(``LP_NUM_THREADS=0``, before the first OpenGL context of the process): its worker threads sleep
between frames, and waking them at 30 Hz cost more than the drawing (4.8 against 3.6 ms a frame
in a run under load). It does not change what is drawn; other OpenGL drivers ignore it.
"""

from __future__ import annotations

import copy
import os
from typing import Any

import mujoco
import numpy as np

from wiping.errors import WipingError
from wiping.scene.camera import CAMERA_NAME

FLOOR_HALF_SIZE_M = 4.0
"""Half size of the floor plane in the render copy (the scene's floor is infinite)."""
FLOOR_GRID_M = 1.0
"""Grid spacing the render copy draws planes with."""
FACETS = (6, 4)
"""Slices and stacks of curved geoms in the render copy (MuJoCo's default 28 × 16)."""
_OFF = (
    mujoco.mjtRndFlag.mjRND_SHADOW,
    mujoco.mjtRndFlag.mjRND_REFLECTION,
    mujoco.mjtRndFlag.mjRND_SKYBOX,
)


def _gl() -> Any:
    """PyOpenGL's ``GL`` module (MuJoCo's EGL and OSMesa contexts are PyOpenGL's)."""
    from OpenGL import GL

    return GL


def loaded_backend() -> str:
    """The OpenGL backend MuJoCo chose when it was imported: ``"egl"``, ``"osmesa"``,
    ``"glfw"``, ... or ``"none"``."""
    ctx = getattr(mujoco, "GLContext", None)
    if ctx is None:
        return "none"
    module = getattr(ctx, "__module__", "")
    return module.split(".")[1] if module.count(".") == 1 else "none"


def gl_hint() -> str:
    """What to do when offscreen OpenGL is missing (one sentence)."""
    backend = os.environ.get("MUJOCO_GL", "")
    loaded = loaded_backend()
    late = (
        f", but MuJoCo was imported with the {loaded!r} backend (set MUJOCO_GL before mujoco is "
        "imported)"
        if backend in ("egl", "osmesa") and loaded not in (backend, "none")
        else ""
    )
    return (
        f"coaching.perception = 'camera' needs offscreen OpenGL (MUJOCO_GL={backend!r}{late}): "
        "install Mesa's EGL (apt-get install libegl1 libgl1-mesa-dri) and run with "
        "MUJOCO_GL=egl (or libosmesa6 with MUJOCO_GL=osmesa), "
        "or set coaching.perception = 'oracle'"
    )


def open_gl_context(width: int, height: int) -> Any:
    """A current ``mujoco.GLContext`` of ``width`` × ``height``.

    Raises:
        WipingError: no working offscreen backend (one line: :func:`gl_hint` and the cause).
    """
    os.environ.setdefault("LP_NUM_THREADS", "0")  # llvmpipe: rasterise in the calling thread
    try:
        ctx = mujoco.GLContext(width, height)
        ctx.make_current()
    except Exception as exc:  # AttributeError (MUJOCO_GL=disable), ImportError, GL errors
        cause = " ".join(str(exc).split()) or type(exc).__name__
        raise WipingError(f"{gl_hint()} ({cause})") from exc
    return ctx


def check_offscreen_gl() -> None:
    """Fail early, with one line, where the camera cannot render (no offscreen OpenGL).

    Raises:
        WipingError: see :func:`open_gl_context`.
    """
    ctx = open_gl_context(16, 16)
    try:
        model = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
        try:
            mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        except Exception as exc:
            cause = " ".join(str(exc).split()) or type(exc).__name__
            raise WipingError(f"{gl_hint()} ({cause})") from exc
    finally:
        ctx.free()


def render_copy(model: mujoco.MjModel, width: int, height: int) -> mujoco.MjModel:
    """A copy of ``model`` that draws the same scene more cheaply (module docstring)."""
    m = copy.copy(model)
    m.vis.quality.offsamples = 0
    m.vis.quality.numslices, m.vis.quality.numstacks = FACETS
    m.vis.quality.numquads = 1
    m.vis.global_.offwidth = max(width, 16)
    m.vis.global_.offheight = max(height, 16)
    planes = np.flatnonzero(m.geom_type == mujoco.mjtGeom.mjGEOM_PLANE)
    for g in planes:
        size = m.geom_size[g]
        if size[0] <= 0.0 or size[1] <= 0.0:  # infinite
            size[0] = size[1] = FLOOR_HALF_SIZE_M
        size[2] = FLOOR_GRID_M
    _untexture_planes(m, planes)
    for t in np.flatnonzero(m.tex_type == mujoco.mjtTexture.mjTEXTURE_SKYBOX):
        m.tex_width[t] = min(int(m.tex_width[t]), 8)  # the skybox is not drawn (flag off)
        m.tex_height[t] = min(int(m.tex_height[t]), 6 * int(m.tex_width[t]))
    return m


def _untexture_planes(m: mujoco.MjModel, planes: np.ndarray) -> None:
    """Planes' materials: the 2-D texture replaced by its mean colour (module docstring)."""
    role = int(mujoco.mjtTextureRole.mjTEXROLE_RGB)
    for g in planes:
        mat = int(m.geom_matid[g])
        if mat < 0:
            continue
        tex = int(m.mat_texid[mat][role])
        if tex < 0 or m.tex_type[tex] != mujoco.mjtTexture.mjTEXTURE_2D:
            continue
        n, w, h = int(m.tex_nchannel[tex]), int(m.tex_width[tex]), int(m.tex_height[tex])
        adr = int(m.tex_adr[tex])
        texels = np.asarray(m.tex_data[adr : adr + w * h * n]).reshape(-1, n)
        m.mat_rgba[mat][: min(n, 3)] *= texels[:, :3].mean(axis=0) / 255.0
        m.mat_texid[mat][:] = -1


class CameraRenderer:
    """Renders the model camera :data:`CAMERA_NAME` of ``model`` (module docstring).

    Args:
        model: the cell's model (it must have the camera; it is not modified).

    Attributes:
        width, height: image size, pixels (the camera's ``resolution``).
        camera_id: the camera's id in the model.
        rgb: the last colour image, (height, width, 3) uint8, row 0 at the top.
        depth: the last depth image, (height, width) float32, metres along the optical axis.

    Raises:
        WipingError: the model has no such camera, or no offscreen OpenGL (one line).
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA_NAME)
        if cid < 0:
            raise WipingError(f"the scene has no camera {CAMERA_NAME!r} (SceneParams.camera)")
        self.camera_id = cid
        self.width, self.height = (int(v) for v in model.cam_resolution[cid])
        self._model = render_copy(model, self.width, self.height)
        self._gl = open_gl_context(self.width, self.height)
        self._ctx = mujoco.MjrContext(self._model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._ctx)
        self._scene = mujoco.MjvScene(self._model, maxgeom=max(1000, 4 * self._model.ngeom))
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._cam.fixedcamid = cid
        self._opt = mujoco.MjvOption()
        self._pert = mujoco.MjvPerturb()
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self._rgb_gl = np.zeros((self.height, self.width, 3), dtype=np.uint8)
        self._depth_gl = np.zeros((self.height, self.width), dtype=np.float32)
        self.rgb = np.zeros_like(self._rgb_gl)
        self.depth = np.zeros_like(self._depth_gl)
        extent = float(self._model.stat.extent)
        self._near = float(self._model.vis.map.znear) * extent
        self._far = float(self._model.vis.map.zfar) * extent
        self._closed = False
        self._submitted = False

    def render(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Render the scene of ``data`` (its kinematics must be current); returns
        ``(rgb, depth)`` (the :attr:`rgb` and :attr:`depth` buffers, overwritten next call)."""
        self.submit(data)
        return self.read()

    def submit(self, data: mujoco.MjData) -> None:
        """Start rendering the scene of ``data`` as it is now: the geoms' poses are copied and
        the frame's drawing commands issued and flushed, so that the driver can rasterise it
        while the caller goes on (``data`` may change afterwards); :meth:`read` collects it."""
        if self._closed:
            raise WipingError("the camera renderer is closed")
        self._gl.make_current()
        scn = self._scene
        mujoco.mjv_updateScene(
            self._model, data, self._opt, self._pert, self._cam, mujoco.mjtCatBit.mjCAT_ALL, scn
        )
        for flag in _OFF:
            scn.flags[flag] = 0
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._ctx)
        mujoco.mjr_render(self._rect, scn, self._ctx)
        _gl().glFlush()
        self._submitted = True

    def read(self) -> tuple[np.ndarray, np.ndarray]:
        """The frame of the last :meth:`submit` (waits for it if the driver is not done):
        ``(rgb, depth)``, the :attr:`rgb` and :attr:`depth` buffers."""
        if self._closed:
            raise WipingError("the camera renderer is closed")
        if not self._submitted:
            raise WipingError("read() needs a frame: call submit(data) first")
        self._submitted = False
        self._gl.make_current()
        mujoco.mjr_readPixels(self._rgb_gl, self._depth_gl, self._rect, self._ctx)
        np.copyto(self.rgb, self._rgb_gl[::-1])  # OpenGL's row 0 is the bottom
        d = self._depth_gl[::-1]
        n, f = self._near, self._far
        np.multiply(d, -(1.0 - n / f), out=self.depth)
        self.depth += 1.0
        np.divide(n, self.depth, out=self.depth)
        return self.rgb, self.depth

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` was called."""
        return self._closed

    def close(self) -> None:
        """Free the render and OpenGL contexts (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._ctx.free()
        self._gl.free()
