"""The arm's collision meshes, merged per body: a few thousand triangles for the whole arm
where the visual meshes have 136k. Drawings that must stay cheap (a recording, a browser
without a GPU, the inspector's ghost) use these."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from alp3d_core.robot.scene import E3Scene

__all__ = ["ARM_BODIES", "BodyMesh", "body_collision_meshes", "vertex_normals"]

ARM_BODIES = ("link0", "link1", "link2", "link3", "link4", "link5", "link6", "link7", "hand",
              "left_finger", "right_finger")
_DARK = ("hand", "left_finger", "right_finger")


@dataclass(frozen=True)
class BodyMesh:
    """One body's collision geometry in the body's own frame."""

    name: str
    body: int  # MuJoCo body id
    vertices: NDArray[np.float32]  # (V, 3)
    faces: NDArray[np.int32]  # (F, 3)
    rgb: tuple[int, int, int]  # the Panda's colours: white links, a dark hand


def body_collision_meshes(scene: E3Scene) -> list[BodyMesh]:
    """The collision meshes (geom group 3) of every arm body, merged per body."""
    m = scene.model
    out = []
    for name in ARM_BODIES:
        b = m.body(name).id
        verts, faces, offset = [], [], 0
        for g in range(m.ngeom):
            if m.geom_bodyid[g] != b or m.geom_group[g] != 3 or \
                    m.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
                continue
            mid = m.geom_dataid[g]
            va, vn = m.mesh_vertadr[mid], m.mesh_vertnum[mid]
            fa, fn = m.mesh_faceadr[mid], m.mesh_facenum[mid]
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, m.geom_quat[g])
            verts.append(m.mesh_vert[va:va + vn] @ R.reshape(3, 3).T + m.geom_pos[g])
            faces.append(m.mesh_face[fa:fa + fn] + offset)
            offset += vn
        if verts:
            rgb = (76, 76, 76) if name in _DARK else (234, 234, 239)
            out.append(BodyMesh(name, b, np.concatenate(verts).astype(np.float32),
                                np.concatenate(faces).astype(np.int32), rgb))
    return out


def vertex_normals(mesh: BodyMesh) -> NDArray[np.float32]:
    """(V, 3) unit normals, each the area-weighted mean of its faces' normals: with them a
    viewer shades the mesh instead of drawing a flat silhouette."""
    v = mesh.vertices.astype(np.float64)
    a, b, c = (v[mesh.faces[:, k]] for k in range(3))
    face = np.cross(b - a, c - a)  # length = twice the area: the weighting
    normals = np.zeros_like(v)
    for k in range(3):
        np.add.at(normals, mesh.faces[:, k], face)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return (normals / np.where(length > 0, length, 1.0)).astype(np.float32)
