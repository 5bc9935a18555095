"""The Panda in the live scene: at its measured configuration, and as a translucent ghost
at a clicked node's configuration.

Two looks for the live arm: the collision meshes (a few thousand triangles, each body a
viser mesh created once and then moved), which keep a browser without a GPU responsive, or
the MJCF's visual meshes through mjviser (136k triangles: in software WebGL each frame then
takes seconds, and so does every click).
"""

from __future__ import annotations

import mujoco
import numpy as np
import viser
from numpy.typing import NDArray

from alp3d_core.geometry import mat_to_quat
from alp3d_core.robot import E3Scene
from alp3d_core.robot.meshes import body_collision_meshes
from alp3d_core.robot.scene import HIDDEN_GROUP

__all__ = ["GhostRobot", "LiveRobot"]


class LiveRobot:
    """The robot at its measured configuration."""

    def __init__(self, server: viser.ViserServer, scene: E3Scene, *,
                 detailed: bool = False) -> None:
        self.scene = scene
        self.model = scene.copy_model()
        for gid in scene.target_geom.values():
            self.model.geom_group[gid] = HIDDEN_GROUP
        self.data = scene.new_data(self.model)
        self._view = None
        self._bodies: list[tuple[int, viser.MeshHandle]] = []
        if detailed:
            import mjviser  # noqa: PLC0415 - loads trimesh and more; only this look needs it

            self._view = mjviser.ViserMujocoScene(server, self.model, num_envs=1)
            self._view.camera_tracking_enabled = False
            self._view.update_from_mjdata(self.data)
        else:
            for mesh in body_collision_meshes(scene):
                handle = server.scene.add_mesh_simple(
                    f"/robot/{mesh.name}", mesh.vertices, mesh.faces, color=mesh.rgb,
                    flat_shading=False, cast_shadow=False, receive_shadow=False)
                self._bodies.append((mesh.body, handle))
        self.pose(scene.home_q)

    def pose(self, q: NDArray[np.float64]) -> None:
        """Show the arm at configuration q (7,)."""
        self.data.qpos[self.scene.qpos_adr] = q
        mujoco.mj_kinematics(self.model, self.data)
        d = self.data
        if self._view is not None:
            # Fresh arrays each time: views of the same MjData buffers can look unchanged to
            # viser's update de-duplication, and the arm would freeze in the browser.
            self._view.update_from_arrays(
                d.xpos.copy()[None], d.xmat.reshape(-1, 3, 3).copy()[None],
                mocap_pos=d.mocap_pos.copy()[None], mocap_quat=d.mocap_quat.copy()[None])
            return
        for body, handle in self._bodies:
            handle.position = d.xpos[body].copy()
            handle.wxyz = mat_to_quat(d.xmat[body].reshape(3, 3))


class GhostRobot:
    """A translucent arm at any configuration, from the low-poly collision meshes."""

    def __init__(self, server: viser.ViserServer, scene: E3Scene,
                 name: str = "/inspect/ghost") -> None:
        self.server, self.scene, self.name = server, scene, name
        self._model = scene.model
        self._data = scene.new_data()
        self._meshes = body_collision_meshes(scene)
        self._handle: viser.MeshHandle | None = None

    def show(self, q: NDArray[np.float64], color: tuple[int, int, int] = (120, 200, 255)) -> None:
        """Draw the ghost at configuration q (7,)."""
        self._data.qpos[self.scene.qpos_adr] = q
        mujoco.mj_kinematics(self._model, self._data)
        verts, faces, offset = [], [], 0
        for mesh in self._meshes:
            R = self._data.xmat[mesh.body].reshape(3, 3)
            verts.append(mesh.vertices @ R.T + self._data.xpos[mesh.body])
            faces.append(mesh.faces + offset)
            offset += len(mesh.vertices)
        self._handle = self.server.scene.add_mesh_simple(
            self.name, np.concatenate(verts).astype(np.float32), np.concatenate(faces),
            color=color, opacity=0.35, flat_shading=False)

    def hide(self) -> None:
        """Remove the ghost."""
        if self._handle is not None:
            self._handle.remove()
            self._handle = None
