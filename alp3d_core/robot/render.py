"""Offscreen MuJoCo rendering with the fast settings planning needs.

Shadows, reflections, the skybox and multisampling dominate CPU render cost (llvmpipe), so they
are off in every frame made here. Depth and segmentation come from one render pass (id colours
plus the depth buffer), which halves the cost of a perception frame.

A GL context with the scene's meshes uploaded costs ~0.4 s to create, so one
:class:`FrameRenderer` per (scene, thread) is kept (:func:`renderer_for`), for every frame size:
each frame is a function of (model, data, camera, size) alone, whatever the renderer drew
before. It renders any model *copy* of that scene: the context holds only assets, the
geometry to draw comes from the (model, data) pair of each call.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor

import mujoco
import numpy as np
from mujoco import gl_context
from numpy.typing import NDArray

from alp3d_core.errors import Alp3dError
from alp3d_core.robot.lite import LITE_GROUP
from alp3d_core.robot.scene import HIDDEN_GROUP, E3Scene

__all__ = ["ROBOT_LOOKS", "FrameRenderer", "painter", "renderer_for", "scene_option"]

_Pixels = tuple[NDArray[np.uint8] | None, NDArray[np.float32] | None, NDArray[np.int16] | None]


ROBOT_LOOKS = ("visual", "lite", "collision")  # the robot's meshes in a frame (scene_option)


def scene_option(*, robot: str | None) -> mujoco.MjvOption:
    """Geom groups to draw: floor and targets (group 0), plus the robot's ``"visual"`` (2),
    ``"lite"`` (1: light copies of the visual meshes, :mod:`alp3d_core.robot.lite`) or
    ``"collision"`` (3) meshes, or no robot at all (``None``). The hidden group never draws."""
    if robot is not None and robot not in ROBOT_LOOKS:
        raise ValueError(f"unknown robot look {robot!r}; expected one of {ROBOT_LOOKS} or None")
    opt = mujoco.MjvOption()
    groups = [1, 0, 0, 0, 0, 0]
    if robot is not None:
        groups[{"lite": LITE_GROUP, "visual": 2, "collision": 3}[robot]] = 1
    groups[HIDDEN_GROUP] = 0
    opt.geomgroup[:] = groups
    opt.sitegroup[:] = [0] * 6
    return opt


class FrameRenderer:
    """One offscreen GL context with one scene's assets; it draws frames of any size up to
    the model's offscreen buffer (each frame a viewport of that buffer)."""

    def __init__(self, scene: E3Scene) -> None:
        model = scene.model
        if gl_context.GLContext is None:
            raise Alp3dError("no OpenGL backend for offscreen rendering; set MUJOCO_GL=egl "
                             "(or osmesa) and install libegl1 libegl-mesa0 libgl1-mesa-dri")
        self.scene = scene
        self.max_hw = (int(model.vis.global_.offheight), int(model.vis.global_.offwidth))
        self._lock = threading.Lock()
        self._thread = threading.get_ident()
        self._gl = gl_context.GLContext(self.max_hw[1], self.max_hw[0])
        with self._current():
            self._mjr = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._mjr)
            self._mjr.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self._scn = mujoco.MjvScene(model, maxgeom=2000)
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        flags = self._scn.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 0
        near = np.float32(model.vis.map.znear * model.stat.extent)
        far = np.float32(model.vis.map.zfar * model.stat.extent)
        # Reverse-Z perspective: window depth -> metric depth (MuJoCo's own conversion).
        c = -(far + near) / (far - near)
        d = -(np.float32(2) * far * near) / (far - near)
        self._c = float(np.float32(-0.5) * c - np.float32(0.5))
        self._d = float(np.float32(-0.5) * d)
        self._far = float(far)
        self._luts: dict[tuple[int, int, bytes, bytes], NDArray[np.int16]] = {}

    def render(self, model: mujoco.MjModel, data: mujoco.MjData, camera: int,
               option: mujoco.MjvOption, *, hw: tuple[int, int], rgb: bool = False,
               depth: bool = False, segmentation: bool = False) -> _Pixels:
        """(rgb (H,W,3) uint8, depth (H,W) float32 m, segmentation (H,W) int16 labels) of a
        frame of ``hw`` = (H, W): a function of (model, data, camera, hw) alone.

        ``model`` must be a copy of this renderer's scene model. Depth is 0 where nothing was
        hit; segmentation labels are ``alp3d_core.frames.SEG_LABELS``.
        """
        h, w = hw
        if not (0 < h <= self.max_hw[0] and 0 < w <= self.max_hw[1]):
            raise Alp3dError(f"frame size {h}x{w} exceeds the offscreen buffer "
                             f"{self.max_hw[0]}x{self.max_hw[1]}")
        rect = mujoco.MjrRect(0, 0, w, h)
        out_rgb = out_depth = out_seg = None
        with self._lock, self._current():
            self._cam.fixedcamid = camera
            scn = self._scn
            # The camera first: mjv_updateScene places an infinite plane (the floor) from the
            # scene's camera *before* it updates that camera, so the floor's depth would
            # follow the previous frame's camera (another camera, size or pass) by an ulp.
            mujoco.mjv_updateCamera(model, data, self._cam, scn)
            mujoco.mjv_updateScene(model, data, option, None, self._cam,
                                   mujoco.mjtCatBit.mjCAT_ALL, scn)
            if rgb:
                out_rgb = np.empty((h, w, 3), dtype=np.uint8)
                mujoco.mjr_render(rect, scn, self._mjr)
                mujoco.mjr_readPixels(out_rgb, None, rect, self._mjr)
                out_rgb = np.ascontiguousarray(out_rgb[::-1])
            if depth or segmentation:
                scn.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = 1
                scn.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 1
                ids = np.empty((h, w, 3), dtype=np.uint8) if segmentation else None
                zbuf = np.empty((h, w), dtype=np.float32) if depth else None
                mujoco.mjr_render(rect, scn, self._mjr)
                mujoco.mjr_readPixels(ids, zbuf, rect, self._mjr)
                scn.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = 0
                scn.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 0
                if zbuf is not None:
                    metric = self._d / (zbuf[::-1].astype(np.float64) + self._c)
                    out_depth = np.where(metric >= self._far * 0.999, 0.0, metric).astype(
                        np.float32)
                if ids is not None:
                    out_seg = self._labels(model, option, scn, ids[::-1])
        return out_rgb, out_depth, out_seg

    @contextlib.contextmanager
    def _current(self) -> Iterator[None]:
        # An EGL context current in one thread cannot be made current in another
        # (EGL_BAD_ACCESS), and releasing it after every frame triples the frame's cost on
        # Mesa; so renderers are per thread (renderer_for) and stay current.
        if threading.get_ident() != self._thread:
            raise Alp3dError("a FrameRenderer renders only in the thread that created it; "
                             "use alp3d_core.robot.render.renderer_for in each thread")
        self._gl.make_current()
        yield

    def _labels(self, model: mujoco.MjModel, option: mujoco.MjvOption, scn: mujoco.MjvScene,
                ids: NDArray[np.uint8]) -> NDArray[np.int16]:
        segid = (ids[..., 0].astype(np.int32) | (ids[..., 1].astype(np.int32) << 8)
                 | (ids[..., 2].astype(np.int32) << 16))
        n = scn.ngeom
        # Which geoms the scene holds, and in which order, depends only on the model's geom
        # groups and the drawn groups: cache the segid -> label table on that.
        key = (id(model), n, model.geom_group.tobytes(), bytes(option.geomgroup))
        lut = self._luts.get(key)
        if lut is None:
            lut = np.zeros(n + 1, dtype=np.int16)  # segid 0 is the background
            geom_type = mujoco.mjtObj.mjOBJ_GEOM
            labels = self.scene.geom_label
            for i in range(n):
                g = scn.geoms[i]
                if g.objtype == geom_type and g.segid >= 0:
                    lut[g.segid + 1] = labels[g.objid]
            if len(self._luts) > 64:
                self._luts.clear()
            self._luts[key] = lut
        return lut[np.clip(segid, 0, n)]

    def close(self) -> None:
        """Release the GL context (only for renderers not shared through renderer_for)."""
        with self._lock:
            if self._gl is not None:
                with self._current():
                    self._mjr.free()
                self._gl.free()
                self._gl = None  # type: ignore[assignment]


_SHARED: dict[tuple[int, int], FrameRenderer] = {}
_SHARED_LOCK = threading.Lock()


def renderer_for(scene: E3Scene) -> FrameRenderer:
    """This thread's renderer of this scene, for every frame size (created on first use,
    ~0.4 s)."""
    key = (id(scene), threading.get_ident())
    with _SHARED_LOCK:
        r = _SHARED.get(key)
        if r is None or r.scene is not scene:
            r = FrameRenderer(scene)
            _SHARED[key] = r
        return r


_PAINTER: list[ThreadPoolExecutor] = []


def painter() -> ThreadPoolExecutor:
    """The process's RGB thread: one worker that draws RGB images (with renderers of its
    own) while the calling thread draws depth and segmentation. MuJoCo's calls release the
    GIL, so on two cores the two overlap almost fully."""
    with _SHARED_LOCK:
        if not _PAINTER:
            _PAINTER.append(ThreadPoolExecutor(max_workers=1, thread_name_prefix="alp3d-rgb"))
        return _PAINTER[0]
