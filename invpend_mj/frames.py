"""Off-screen frames of a model: MuJoCo's classic renderer on a GL context of the ``MUJOCO_GL`` backend.

:class:`FrameRenderer` has the lifecycle of ``mujoco.Renderer``: nothing is left allocated if
its construction fails, ``close()`` may be called twice, it is a context manager, and each
frame is a fresh array. It renders in the thread that made it (an EGL context is current in
one thread). GL backend: ``MUJOCO_GL``, egl unless the user chose one (invpend_mj.gl_backend);
on a CPU-only machine that is Mesa's software EGL, with a GPU its EGL. Profiles: ``fast``
(default) turns off shadows, reflections and multisampling, about ten times faster on software
GL; ``high`` keeps MuJoCo's full effects. The aircraft's nozzle and plume can be coloured
(orange while rate-limited, red while the command is saturated).
"""

from __future__ import annotations

import copy
import math

import mujoco
import numpy as np

from . import gl_backend
from .errors import InputError
from .extract import subtree
from .plant import Plant

QUALITIES = ("fast", "high")
RATE_LIMITED_RGBA = (1.0, 0.55, 0.0, 1.0)
SATURATED_RGBA = (0.9, 0.1, 0.1, 1.0)


class RenderError(InputError):
    """The GL backend cannot render: the message says which backend and what to install or set."""


class FrameRenderer:
    """Render frames of a plant's model from states, off-screen, in the thread that made it.

    Parameters
    ----------
    plant
        The plant whose model is drawn (its model is copied; the off-screen buffer is raised
        to the frame size if it is smaller).
    width, height
        Frame size, pixels (even).
    camera
        Name of a camera of the model; "follow" is the model's camera of that name or, in a model
        without one (a user's), a camera that tracks the cart from the side (+x to the right).
    quality
        "fast" or "high" (module docstring).
    """

    def __init__(self, plant: Plant, *, width: int, height: int, camera: str = "follow", quality: str = "fast"):
        if quality not in QUALITIES:
            raise InputError(f"--quality {quality}: expected one of {', '.join(QUALITIES)}")
        check_camera(plant.model, camera)
        model = copy.copy(plant.model)
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        if quality == "fast":
            model.vis.quality.offsamples = 0
        self.plant, self.model, self.width, self.height = plant, model, width, height
        self._gl = self._context = None  # set before anything can fail, so close() always works
        self.data = mujoco.MjData(model)
        plant.reset(self.data)
        self._gl = _gl_context(width, height)
        try:
            self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        except mujoco.FatalError as exc:  # a context that was made but does not work (glfw without a display)
            self.close()
            raise _backend_error(exc) from None
        except BaseException:
            self.close()
            raise
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)
        self._scene = mujoco.MjvScene(model, maxgeom=1000)
        if quality == "fast":
            self._scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            self._scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        self._camera = _camera(model, plant, camera)
        self._option = mujoco.MjvOption()
        self._viewport = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.empty((height, width, 3), dtype=np.uint8)
        nozzle_body = model.jnt_bodyid[model.actuator_trnid[plant.actuator, 0]] if plant.drive == "nozzle" else -1
        self._nozzle_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == nozzle_body]
        self._nozzle_rgba = model.geom_rgba[self._nozzle_geoms].copy()

    def set_qpos(self, qpos: np.ndarray) -> None:
        """Pose the model at a recorded (nq,) qpos."""
        self.data.qpos[:] = qpos
        mujoco.mj_forward(self.model, self.data)

    def render(self, *, overlay: tuple[str, str] = ("", ""), limit: str | None = None) -> np.ndarray:
        """Return the (height x width x 3) uint8 frame of the current pose; ``limit`` "saturated" or
        "rate_limited" colours the nozzle."""
        rgba = {"saturated": SATURATED_RGBA, "rate_limited": RATE_LIMITED_RGBA}.get(limit or "")
        self.model.geom_rgba[self._nozzle_geoms] = self._nozzle_rgba if rgba is None else rgba
        mujoco.mjv_updateScene(
            self.model, self.data, self._option, None, self._camera, mujoco.mjtCatBit.mjCAT_ALL, self._scene
        )
        mujoco.mjr_render(self._viewport, self._scene, self._context)
        if overlay[0]:
            mujoco.mjr_overlay(
                mujoco.mjtFont.mjFONT_NORMAL,
                mujoco.mjtGridPos.mjGRID_TOPLEFT,
                self._viewport,
                overlay[0],
                overlay[1],
                self._context,
            )
        mujoco.mjr_readPixels(self._rgb, None, self._viewport, self._context)
        return np.flipud(self._rgb).copy()  # a fresh array: the buffer is drawn again next frame

    def close(self) -> None:
        """Free the rendering context and the GL context (again: nothing happens)."""
        if self._context is not None:
            self._context.free()
            self._context = None
        if self._gl is not None:
            self._gl.free()
            self._gl = None

    def __del__(self) -> None:
        if getattr(self, "_gl", None) is not None:
            self.close()

    def __enter__(self) -> FrameRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _gl_context(width: int, height: int):
    """Return a current GL context of the MUJOCO_GL backend, chosen here rather than by import order."""
    import importlib
    import warnings

    backend = gl_backend.backend()
    why = gl_backend.unloadable()
    if why is not None:
        raise RenderError(gl_backend.failure("cannot load its library", why))
    try:
        with warnings.catch_warnings():  # glfw warns before it fails; the error says it all
            warnings.simplefilter("ignore")
            module = importlib.import_module(f"mujoco.{backend}") if backend in ("egl", "osmesa", "glfw") else mujoco
            gl = module.GLContext(width, height)
            gl.make_current()
        return gl
    except Exception as exc:  # MuJoCo raises RuntimeError/FatalError/ImportError by backend
        raise _backend_error(exc) from None


def probe() -> None:
    """Raise RenderError now if the GL backend cannot render (before a long run that would end in a video)."""
    gl = _gl_context(16, 16)
    try:
        mujoco.MjrContext(mujoco.MjModel.from_xml_string("<mujoco/>"), mujoco.mjtFontScale.mjFONTSCALE_100).free()
    except mujoco.FatalError as exc:
        raise _backend_error(exc) from None
    finally:
        gl.free()


def _backend_error(exc: BaseException) -> RenderError:
    return RenderError(gl_backend.failure("cannot render off-screen", exc))


FOLLOW = "follow"
"""The default camera: the model's own "follow" camera, else one that tracks the cart (:func:`_camera`)."""


def _camera(model: mujoco.MjModel, plant: Plant, camera: str) -> mujoco.MjvCamera:
    """Return the model's camera ``camera``, or for "follow" in a model without one a tracking camera on
    the cart (it looks at the centre of mass of the cart and what it carries), level with it, looking along
    +y (so +x is to the right), from where the cart and its pendulum (or chain) upright fill the view's height
    with a margin."""
    cam = mujoco.MjvCamera()
    names = [model.camera(i).name for i in range(model.ncam)]
    if camera in names:
        cam.type, cam.fixedcamid = mujoco.mjtCamera.mjCAMERA_FIXED, model.camera(camera).id
        return cam
    data = mujoco.MjData(model)
    data.qpos[:] = plant.upright_qpos
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    carried = [g for g in range(model.ngeom) if model.geom_bodyid[g] in subtree(model, plant.cart_body)]
    reach = float(model.stat.extent)  # the farthest a carried geom reaches from where the camera looks
    if carried:
        r, com = model.geom_rbound[carried][:, None], data.subtree_com[plant.cart_body]
        reach = float(np.abs(np.vstack([data.geom_xpos[carried] + r, data.geom_xpos[carried] - r]) - com).max())
    size = 1.2 * reach / math.tan(math.radians(model.vis.global_.fovy) / 2)
    cam.type, cam.trackbodyid = mujoco.mjtCamera.mjCAMERA_TRACKING, plant.cart_body
    cam.azimuth, cam.elevation, cam.distance = 90.0, -10.0, size
    return cam


def check_camera(model: mujoco.MjModel, camera: str) -> None:
    """Raise InputError unless the model has a camera named ``camera`` (or it is the default "follow")."""
    names = [model.camera(i).name for i in range(model.ncam)]
    if camera not in names and camera != FOLLOW:
        raise InputError(f"--camera {camera}: the model has no such camera (cameras: {', '.join(names) or 'none'})")
