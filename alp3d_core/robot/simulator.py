"""The physical side of E3: a MuJoCo simulation that executes actions and renders real frames.

A physical action is a joint-position change dq (7,) sent to the Panda's position actuators:
``ctrl = q_measured + dq`` (clipped to the actuators' ranges). Physics then steps until the arm
settles (every joint speed under ``settle_qvel``) or ``settle_max_steps`` is reached. The
result reports the *measured* configuration; the anchor is updated from it by FK (paper Eq. 1),
never from the command.
"""

from __future__ import annotations

from collections.abc import Collection, Iterable, Mapping
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from alp3d_core.frames import Frame, intrinsics
from alp3d_core.robot.obstacles import Obstacle, place_obstacles
from alp3d_core.robot.render import painter, renderer_for, scene_option
from alp3d_core.robot.scene import HIDDEN_GROUP, LABELS, E3Scene

__all__ = ["CAMERAS", "Execution", "Simulator"]

CAMERAS = ("wrist", "workspace")  # the cameras a person watches (the debugger shows these)
F64 = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Execution:
    """What one physical action did."""

    q_before: F64  # (7,) measured before
    q_command: F64  # (7,) position command sent to the actuators
    q_measured: F64  # (7,) measured after settling
    physics_steps: int
    settled: bool
    contacts: int = 0  # physics checks (every 10 steps) that found the arm touching an obstacle
    penetration_m: float = 0.0  # deepest the arm went into an obstacle during the action


class Simulator:
    """One E3 episode's physical world: robot, targets, occlusion, real cameras."""

    def __init__(self, scene: E3Scene, targets: Mapping[str, F64], *,
                 model: mujoco.MjModel | None = None) -> None:
        """``model``: a copy of ``scene.model`` to reuse (it is reset); a new copy otherwise."""
        self.scene = scene
        self.model = scene.reset_model(model) if model is not None else scene.copy_model()
        self.data = scene.new_data(self.model)
        self.data.ctrl[:] = scene.home_ctrl
        self.targets: dict[str, F64] = {}
        self.place_targets(targets)
        self.occluded: set[str] = set()
        self.obstacles: tuple[Obstacle, ...] = ()
        self._obstacle_geoms = np.array([], dtype=np.int64)
        place_obstacles(scene, self.model, self.data, ())
        self._ctrl_low = self.model.actuator_ctrlrange[:7, 0].copy()
        self._ctrl_high = self.model.actuator_ctrlrange[:7, 1].copy()
        self._option = scene_option(robot=scene.config.render_geoms)
        self._paint_data: mujoco.MjData | None = None  # the state the RGB thread draws

    def place_targets(self, targets: Mapping[str, F64]) -> None:
        """Move the target spheres to these world positions (3,) by label."""
        self.targets = {lab: np.asarray(p, dtype=np.float64).copy() for lab, p in targets.items()}
        for lab, p in self.targets.items():
            self.data.mocap_pos[self.scene.target_mocap[lab]] = p
        mujoco.mj_forward(self.model, self.data)

    def place_obstacles(self, obstacles: tuple[Obstacle, ...]) -> None:
        """Put E3-O's plates into the world (the arm collides with them)."""
        self.obstacles = tuple(obstacles)
        place_obstacles(self.scene, self.model, self.data, self.obstacles)
        self._obstacle_geoms = np.array(self.scene.obstacle_geom[:len(obstacles)],
                                        dtype=np.int64)
        mujoco.mj_forward(self.model, self.data)

    def obstacle_penetration(self) -> float | None:
        """How deep (m) the arm is in an obstacle now; None when it touches none."""
        n = self.data.ncon
        if n == 0 or not len(self._obstacle_geoms):
            return None
        con = self.data.contact
        hit = np.isin(con.geom1[:n], self._obstacle_geoms) | np.isin(con.geom2[:n],
                                                                       self._obstacle_geoms)
        if not hit.any():
            return None
        return max(0.0, -float(con.dist[:n][hit].min()))

    @property
    def q(self) -> F64:
        """(7,) measured arm configuration."""
        return self.data.qpos[self.scene.qpos_adr].copy()

    def tcp(self) -> F64:
        """(3,) true TCP position (the simulator's ground truth; agents never read it)."""
        return self.data.site("tcp").xpos.copy()

    def execute(self, dq: F64) -> Execution:
        """Send ``q + dq`` to the position actuators and step physics until settled."""
        cfg = self.scene.config
        q_before = self.q
        command = np.clip(q_before + np.asarray(dq, dtype=np.float64), self._ctrl_low,
                          self._ctrl_high)
        self.data.ctrl[:7] = command
        dof = self.scene.dof_adr
        steps, settled, chunk = 0, False, 10
        contacts, depth = 0, 0.0
        while steps < cfg.settle_max_steps:
            mujoco.mj_step(self.model, self.data, nstep=chunk)
            steps += chunk
            if self.obstacles:
                touch = self.obstacle_penetration()
                if touch is not None:
                    contacts += 1
                    depth = max(depth, touch)
            speed = float(np.max(np.abs(self.data.qvel[dof])))
            if steps >= cfg.settle_min_steps and speed < cfg.settle_qvel:
                settled = True
                break
        mujoco.mj_forward(self.model, self.data)
        return Execution(q_before, command, self.q, steps, settled, contacts, depth)

    def set_q(self, q: F64) -> None:
        """Teleport the arm to q (7,) at rest, command held there (for checks and replays)."""
        self.data.qpos[self.scene.qpos_adr] = q
        self.data.qvel[:] = 0.0
        self.data.ctrl[:7] = q
        mujoco.mj_forward(self.model, self.data)

    def occlude(self, labels: Iterable[str]) -> None:
        """From now on these targets appear in no frame and no segmentation."""
        for lab in labels:
            if lab not in LABELS:
                raise ValueError(f"unknown target {lab!r}; expected one of {LABELS}")
            self.model.geom_group[self.scene.target_geom[lab]] = HIDDEN_GROUP
            self.occluded.add(lab)

    def camera_c2w(self, camera: str) -> F64:
        """(4, 4) c2w of a real camera from MuJoCo's own camera pose."""
        cid = self.scene.camera_id(camera)
        T = np.eye(4)
        T[:3, :3] = self.data.cam_xmat[cid].reshape(3, 3)
        T[:3, 3] = self.data.cam_xpos[cid]
        return T

    def observe(self, cameras: Iterable[str] | None = None, *,
                rgb: bool | Collection[str] = False,
                look: str | None = "visual") -> dict[str, Frame]:
        """Real frames (depth and segmentation, RGB where asked) of the named cameras, by
        default of every camera of the scene.

        ``rgb``: True for every named camera, or the cameras whose RGB image to draw.
        ``look``: the robot's meshes in those images, as a person would see it
        (``"visual"``, or ``"lite"``: the same meshes with a sixth of their triangles,
        :mod:`alp3d_core.robot.lite`), ``"collision"``, or None for no robot. Depth and
        segmentation always use the scene's ``render_geoms``.

        RGB images are drawn on the process's RGB thread (:func:`render.painter`) from a copy
        of this state while this thread draws depth and segmentation.
        """
        names = tuple(self.scene.cameras if cameras is None else cameras)
        for cam in names:
            self.scene.camera_id(cam)  # a clear error for an unknown camera
        asked = set(names) if rgb is True else set() if rgb is False else set(rgb)
        if asked - set(names):
            raise ValueError(f"RGB asked of cameras {sorted(asked - set(names))} that are not "
                             f"observed; observed: {names}")
        painted = tuple(c for c in names if c in asked)
        option = scene_option(robot=look)
        job = None
        if painted:
            if self._paint_data is None:
                self._paint_data = mujoco.MjData(self.model)
            mujoco.mj_copyData(self._paint_data, self.model, self.data)
            job = painter().submit(self._paint, self._paint_data, painted, option)
        try:
            renderer = renderer_for(self.scene)
            pixels = {cam: renderer.render(self.model, self.data, self.scene.camera_id(cam),
                                           self._option, hw=self._frame_hw(cam), depth=True,
                                           segmentation=True) for cam in names}
        finally:
            images = job.result() if job is not None else {}  # the copy is free again
        cfg, tcp = self.scene.config, self.tcp()
        frames = {}
        for cam in names:
            h, w = self._frame_hw(cam)
            fovy = cfg.wrist_fovy_deg if cam == "wrist" else cfg.workspace_fovy_deg
            _, depth, seg = pixels[cam]
            frames[cam] = Frame(c2w=self.camera_c2w(cam), tcp=tcp, rgb=images.get(cam),
                                depth=depth, segmentation=seg,
                                intrinsics=intrinsics(fovy, h, w), camera=cam)
        return frames

    def _frame_hw(self, camera: str) -> tuple[int, int]:
        cfg = self.scene.config
        return cfg.wrist_hw if camera == "wrist" else cfg.real_hw

    def _paint(self, data: mujoco.MjData, cameras: tuple[str, ...],
               option: mujoco.MjvOption) -> dict[str, NDArray[np.uint8]]:
        # On the RGB thread: its own renderers, the state copied for it, the model read only.
        out = {}
        renderer = renderer_for(self.scene)
        for cam in cameras:
            img, _, _ = renderer.render(self.model, data, self.scene.camera_id(cam), option,
                                        hw=self._frame_hw(cam), rgb=True)
            assert img is not None
            out[cam] = img
        return out

    def close(self) -> None:
        """Nothing to release: renderers are shared per process (``renderer_for``)."""
