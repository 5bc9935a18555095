"""A 3D-consistent world model that renders the E3 scene with MuJoCo from any queried c2w.

What it draws is the agent's *belief*, never the simulator's state: the floor and the targets
at the positions the agent has perceived or remembers (handed in through ``observe``). Targets
the agent knows nothing about are not drawn. The arm is not drawn either: the wrist camera sits
in the palm looking along the approach axis, where no robot part is in view, so at the true
camera pose and with a true belief this model's frame equals the real wrist camera's frame.
A mocap body ``imagined_eye`` carries a camera with the wrist camera's intrinsics; its body
frame is the camera frame, so a c2w becomes its pose directly.
"""

from __future__ import annotations

from collections.abc import Mapping

import mujoco
import numpy as np
from numpy.typing import NDArray

from alp3d_core.frames import Frame, intrinsics
from alp3d_core.geometry import mat_to_quat
from alp3d_core.robot.obstacles import Obstacle, place_obstacles
from alp3d_core.robot.render import renderer_for, scene_option
from alp3d_core.robot.scene import HIDDEN_GROUP, LABELS, E3Scene

__all__ = ["MuJoCoWorldModel"]


class MuJoCoWorldModel:
    """Renders RGB, depth and segmentation of the believed scene at any camera pose."""

    def __init__(self, scene: E3Scene, *, hw: tuple[int, int] | None = None,
                 rgb: bool = True, depth: bool = True, segmentation: bool = True) -> None:
        self.scene = scene
        self.model = scene.reset_model(scene.copy_model())
        self.data = scene.new_data(self.model)
        h, w = hw or scene.config.planning_hw
        self.hw = (h, w)
        self._channels = (rgb, depth, segmentation)
        self._option = scene_option(robot=None)
        self._K = intrinsics(scene.config.wrist_fovy_deg, h, w)
        self._p_ct = scene.T_cam_tcp[:3, 3].copy()
        self.belief: dict[str, NDArray[np.float64]] = {}
        self.set_belief({})

    def set_belief(self, belief: Mapping[str, NDArray[np.float64]]) -> None:
        """Place believed targets (label -> (3,) world position); the rest are not drawn."""
        self.belief = {k: np.asarray(v, dtype=np.float64).copy() for k, v in belief.items()}
        for lab in LABELS:
            gid = self.scene.target_geom[lab]
            if lab in self.belief:
                self.data.mocap_pos[self.scene.target_mocap[lab]] = self.belief[lab]
                self.model.geom_group[gid] = 0
            else:
                self.model.geom_group[gid] = HIDDEN_GROUP

    def place_obstacles(self, obstacles: tuple[Obstacle, ...]) -> None:
        """E3-O: draw the episode's plates (static scene geometry, known to every agent)."""
        place_obstacles(self.scene, self.model, self.data, tuple(obstacles))

    wants_real_rgb = False  # explicit geometry: the belief keeps it anchored, not pixels

    def observe(self, real_frames: Mapping[str, Frame],
                belief: Mapping[str, NDArray[np.float64]]) -> None:
        """After a physical action: adopt the agent's current belief about the targets."""
        del real_frames  # this model is explicit geometry; it needs no pixels to stay anchored
        self.set_belief(belief)

    def render(self, c2w: NDArray[np.float64]) -> Frame:
        """The believed scene seen from c2w (4, 4)."""
        renderer = renderer_for(self.scene)
        self.data.mocap_pos[self.scene.eye_mocap] = c2w[:3, 3]
        self.data.mocap_quat[self.scene.eye_mocap] = mat_to_quat(c2w[:3, :3])
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)
        want_rgb, want_depth, want_seg = self._channels
        rgb, depth, seg = renderer.render(self.model, self.data, self.scene.eye_cam, self._option,
                                          hw=self.hw, rgb=want_rgb, depth=want_depth,
                                          segmentation=want_seg)
        tcp = c2w[:3, :3] @ self._p_ct + c2w[:3, 3]
        return Frame(c2w=np.array(c2w, dtype=np.float64), tcp=tcp, rgb=rgb, depth=depth,
                     segmentation=seg, intrinsics=self._K.copy(), camera="imagined")
