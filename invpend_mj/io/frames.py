"""Off-screen frames of a model: MuJoCo's classic renderer on a GL context of the ``MUJOCO_GL`` backend.

:class:`FrameRenderer` has the lifecycle of ``mujoco.Renderer``: nothing is left allocated if
its construction fails, ``close()`` may be called twice, it is a context manager, and each
frame is a fresh array. It renders in the thread that made it (an EGL context is current in
one thread). GL backend: chosen when a renderer is made, the user's ``MUJOCO_GL``, else egl on Linux
(invpend_mj.io.gl_backend); on a CPU-only machine that is Mesa's software EGL, with a GPU its EGL. Profiles: ``fast``
(default) turns off shadows, reflections and multisampling, about ten times faster on software
GL; ``high`` keeps MuJoCo's full effects. The aircraft's nozzle and plume can be coloured
(orange while rate-limited, red while the command is saturated); a cart set point is drawn as a green post
on the rail and a push as a magenta arrow at the body pushed. The text overlay is drawn in DejaVu Sans Mono
(matplotlib's bundled font, by Pillow): θ, ±, ° and aligned decimals, legible at 640 x 480.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np

from invpend_mj.errors import InputError
from invpend_mj.io import gl_backend
from invpend_mj.model.extract import subtree
from invpend_mj.model.plant import Plant

QUALITIES = ("fast", "high")
RATE_LIMITED_RGBA = (1.0, 0.55, 0.0, 1.0)
SATURATED_RGBA = (0.9, 0.1, 0.1, 1.0)
SET_POINT_RGBA = (0.1, 0.75, 0.2, 0.85)
PUSH_RGBA = (0.95, 0.1, 0.85, 1.0)


@dataclass(frozen=True)
class Marks:
    """What a frame shows besides the model: a cart set point (m, along x) and a push (the body pushed, and the
    push's sign along x), each None when absent."""

    set_point_m: float | None = None
    push_body: int | None = None
    push_sign: float = 1.0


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
    span
        With the default camera, (x_min, x_max) the cart travels, m: a fixed wide camera framing all of it in
        place of the one that follows the cart (so that a move to a set point shows).
    """

    def __init__(
        self,
        plant: Plant,
        *,
        width: int,
        height: int,
        camera: str = "follow",
        quality: str = "fast",
        span: tuple[float, float] | None = None,
    ):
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
        com, self._reach = carried_reach(model, plant)
        self._camera = (
            _camera(model, plant, camera, self._reach)
            if span is None or camera != FOLLOW
            else _wide(model, com, self._reach, span, width / height)
        )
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

    def render(
        self, *, overlay: tuple[str, str] = ("", ""), limit: str | None = None, marks: Marks | None = None
    ) -> np.ndarray:
        """Return the (height x width x 3) uint8 frame of the current pose; ``limit`` "saturated" or
        "rate_limited" colours the nozzle; ``marks`` adds the set point and the push; ``overlay`` is the
        (labels, values) text, one line each, drawn at the top left."""
        rgba = {"saturated": SATURATED_RGBA, "rate_limited": RATE_LIMITED_RGBA}.get(limit or "")
        self.model.geom_rgba[self._nozzle_geoms] = self._nozzle_rgba if rgba is None else rgba
        mujoco.mjv_updateScene(
            self.model, self.data, self._option, None, self._camera, mujoco.mjtCatBit.mjCAT_ALL, self._scene
        )
        if marks is not None:
            self._add_marks(marks)
        mujoco.mjr_render(self._viewport, self._scene, self._context)
        mujoco.mjr_readPixels(self._rgb, None, self._viewport, self._context)
        frame = np.flipud(self._rgb).copy()  # a fresh array: the buffer is drawn again next frame
        if overlay[0]:
            _draw_text(frame, *overlay)
        return frame

    def _add_marks(self, marks: Marks) -> None:
        """Add the set point's post and the push's arrow to the scene (as decor geoms, after the model's)."""
        cart = self.data.xpos[self.plant.cart_body]
        height = 1.5 * self._reach  # about the height of the cart and its upright pendulum
        if self._scene.ngeom + 2 > self._scene.maxgeom:
            return
        if marks.set_point_m is not None:
            pos = np.array([marks.set_point_m, cart[1], cart[2] + height / 2])
            self._decor(
                mujoco.mjtGeom.mjGEOM_BOX, [height / 60, height / 60, height / 2], pos, np.eye(3), SET_POINT_RGBA
            )
        if marks.push_body is not None:
            tip = self.data.xipos[marks.push_body]
            length = height / 3
            axis = np.array([marks.push_sign, 0.0, 0.0])
            # an arrow geom points along its z axis: rotate z onto the push's direction
            z, x = axis, np.array([0.0, 0.0, 1.0])
            mat = np.column_stack([x, np.cross(z, x), z])
            self._decor(
                mujoco.mjtGeom.mjGEOM_ARROW, [length / 7, length / 7, length], tip - length * axis, mat, PUSH_RGBA
            )

    def _decor(self, kind, size, pos, mat, rgba) -> None:
        geom = self._scene.geoms[self._scene.ngeom]
        mujoco.mjv_initGeom(
            geom,
            kind,
            np.asarray(size, float),
            np.asarray(pos, float),
            np.asarray(mat, float).ravel(),
            np.asarray(rgba, np.float32),
        )
        geom.category = mujoco.mjtCatBit.mjCAT_DECOR
        geom.objtype, geom.objid, geom.dataid, geom.segid = mujoco.mjtObj.mjOBJ_UNKNOWN, -1, -1, -1
        self._scene.ngeom += 1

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
    """Return a current GL context of the backend chosen now (invpend_mj.io.gl_backend), not at MuJoCo's import."""
    import importlib
    import warnings

    backend = gl_backend.backend()
    why = gl_backend.unloadable(backend)
    if why is not None:
        raise RenderError(gl_backend.failure("cannot load its library", why))
    try:
        with warnings.catch_warnings():  # glfw warns before it fails; the error says it all
            warnings.simplefilter("ignore")
            module = importlib.import_module(f"mujoco.{backend}") if backend in gl_backend.MODULES else mujoco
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


def _camera(model: mujoco.MjModel, plant: Plant, camera: str, reach: float) -> mujoco.MjvCamera:
    """Return the model's camera ``camera``, or for "follow" in a model without one a tracking camera on
    the cart (it looks at the centre of mass of the cart and what it carries), level with it, looking along
    +y (so +x is to the right), from where the cart and its pendulum (or chain) upright fill the view's height
    with a margin."""
    cam = mujoco.MjvCamera()
    names = [model.camera(i).name for i in range(model.ncam)]
    if camera in names:
        cam.type, cam.fixedcamid = mujoco.mjtCamera.mjCAMERA_FIXED, model.camera(camera).id
        return cam
    size = 1.2 * reach / math.tan(math.radians(model.vis.global_.fovy) / 2)
    cam.type, cam.trackbodyid = mujoco.mjtCamera.mjCAMERA_TRACKING, plant.cart_body
    cam.azimuth, cam.elevation, cam.distance = 90.0, -10.0, size
    return cam


def carried_reach(model: mujoco.MjModel, plant: Plant) -> tuple[np.ndarray, float]:
    """Return the centre of mass of the cart and all it carries, upright, and the farthest any of their geoms
    reaches from it, m (the model's extent when the cart carries no geom)."""
    data = mujoco.MjData(model)
    data.qpos[:] = plant.upright_qpos
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    com = data.subtree_com[plant.cart_body].copy()
    carried = [g for g in range(model.ngeom) if model.geom_bodyid[g] in subtree(model, plant.cart_body)]
    if not carried:
        return com, float(model.stat.extent)
    r = model.geom_rbound[carried][:, None]
    return com, float(np.abs(np.vstack([data.geom_xpos[carried] + r, data.geom_xpos[carried] - r]) - com).max())


def _wide(
    model: mujoco.MjModel, com: np.ndarray, reach: float, span: tuple[float, float], aspect: float
) -> mujoco.MjvCamera:
    """Return a fixed camera from the side (+x to the right) that frames the cart and what it carries (centre
    ``com``, reach ``reach``: :func:`carried_reach`) over the whole ``span`` of x it travels (m), with a margin."""
    lo, hi = min(span) - reach, max(span) + reach
    half_fovy = math.radians(model.vis.global_.fovy) / 2
    half_width = 1.15 * max((hi - lo) / 2, reach)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [(lo + hi) / 2, com[1], com[2]]
    cam.azimuth, cam.elevation = 90.0, -10.0
    cam.distance = max(half_width / (math.tan(half_fovy) * aspect), 1.15 * reach / math.tan(half_fovy))
    return cam


@lru_cache(maxsize=8)
def _font(size: int):
    from matplotlib import font_manager
    from PIL import ImageFont

    return ImageFont.truetype(font_manager.findfont("DejaVu Sans Mono"), size)


def _draw_text(frame: np.ndarray, labels: str, values: str) -> None:
    """Draw the overlay's labels and values (one line each) at the frame's top left, white on a dark box."""
    from PIL import Image, ImageDraw

    font = _font(max(10, frame.shape[0] // 32))
    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image, "RGBA")
    gap, line = font.size // 2, int(font.size * 1.3)
    left, right = labels.splitlines(), values.splitlines()
    label_w = max(draw.textlength(x, font=font) for x in left)
    value_w = max(draw.textlength(x, font=font) for x in right)
    draw.rectangle(
        (0, 0, label_w + value_w + 4 * gap, max(len(left), len(right)) * line + 2 * gap), fill=(0, 0, 0, 150)
    )
    for k, (label, value) in enumerate(zip(left, right)):
        y = gap + k * line
        draw.text((gap, y), label, font=font, fill=(255, 255, 255))
        draw.text((2 * gap + label_w + gap, y), value, font=font, fill=(255, 255, 255))
    frame[:] = np.asarray(image)


def check_camera(model: mujoco.MjModel, camera: str) -> None:
    """Raise InputError unless the model has a camera named ``camera`` (or it is the default "follow")."""
    names = [model.camera(i).name for i in range(model.ncam)]
    if camera not in names and camera != FOLLOW:
        raise InputError(f"--camera {camera}: the model has no such camera (cameras: {', '.join(names) or 'none'})")
