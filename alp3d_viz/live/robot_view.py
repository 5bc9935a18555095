"""The Panda in viser: the live robot from the MJCF's own meshes, and a ghost for inspection.

The live robot is drawn by ``mjviser`` (it converts an MjModel's visual geoms, meshes and
materials into batched viser nodes and poses them from MjData). It is posed from the measured
configurations the events report, on a display copy of the model whose target spheres are
hidden: the debugger draws targets itself (ghosts when occluded).
"""

from __future__ import annotations

import mujoco
import numpy as np
import viser
from numpy.typing import NDArray

from alp3d_core.robot.scene import HIDDEN_GROUP, E3Scene

__all__ = ["GhostRobot", "LiveRobot"]


class LiveRobot:
    """The robot at its measured configuration."""

    def __init__(self, server: viser.ViserServer, scene: E3Scene) -> None:
        import mjviser  # noqa: PLC0415 - loads trimesh and more; only the live view needs it

        self.scene = scene
        self.model = scene.copy_model()
        for gid in scene.target_geom.values():
            self.model.geom_group[gid] = HIDDEN_GROUP
        self.data = scene.new_data(self.model)
        self._view = mjviser.ViserMujocoScene(server, self.model, num_envs=1)
        self._view.camera_tracking_enabled = False
        self._view.update_from_mjdata(self.data)

    def pose(self, q: NDArray[np.float64]) -> None:
        """Show the arm at configuration q (7,)."""
        self.data.qpos[self.scene.qpos_adr] = q
        mujoco.mj_kinematics(self.model, self.data)
        # Fresh arrays each time: views of the same MjData buffers can look unchanged to
        # viser's update de-duplication, and the arm would freeze in the browser.
        d = self.data
        self._view.update_from_arrays(
            d.xpos.copy()[None], d.xmat.reshape(-1, 3, 3).copy()[None],
            mocap_pos=d.mocap_pos.copy()[None], mocap_quat=d.mocap_quat.copy()[None])


class GhostRobot:
    """A translucent arm at any configuration, from the low-poly collision meshes."""

    def __init__(self, server: viser.ViserServer, scene: E3Scene,
                 name: str = "/inspect/ghost") -> None:
        self.server, self.scene, self.name = server, scene, name
        m = scene.model
        self._model = m
        self._data = scene.new_data()
        self._parts: list[tuple[int, NDArray[np.float64], NDArray[np.int32]]] = []
        for g in range(m.ngeom):
            if m.geom_group[g] != 3 or m.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
                continue
            mid = m.geom_dataid[g]
            va, vn = m.mesh_vertadr[mid], m.mesh_vertnum[mid]
            fa, fn = m.mesh_faceadr[mid], m.mesh_facenum[mid]
            self._parts.append((g, m.mesh_vert[va:va + vn].astype(np.float64),
                                m.mesh_face[fa:fa + fn].astype(np.int32)))
        self._handle: viser.MeshHandle | None = None

    def show(self, q: NDArray[np.float64], color: tuple[int, int, int] = (120, 200, 255)) -> None:
        """Draw the ghost at configuration q (7,)."""
        self._data.qpos[self.scene.qpos_adr] = q
        mujoco.mj_kinematics(self._model, self._data)
        verts, faces, offset = [], [], 0
        for g, v, f in self._parts:
            R = self._data.geom_xmat[g].reshape(3, 3)
            verts.append(v @ R.T + self._data.geom_xpos[g])
            faces.append(f + offset)
            offset += len(v)
        self._handle = self.server.scene.add_mesh_simple(
            self.name, np.concatenate(verts).astype(np.float32), np.concatenate(faces),
            color=color, opacity=0.35, flat_shading=False)

    def hide(self) -> None:
        """Remove the ghost."""
        if self._handle is not None:
            self._handle.remove()
            self._handle = None
