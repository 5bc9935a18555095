"""The arm's meshes, merged per body, for drawings that must stay cheap.

* the collision meshes: 3,050 triangles for the whole arm where the visual meshes have 136k,
  in two colours (white links, a dark hand); a browser without a GPU and the inspector's
  ghost use these;
* the visual meshes, from their light copies (:mod:`alp3d_core.robot.lite`) decimated again,
  with each part's material colour per vertex: about 9,000 triangles at
  :data:`RECORDING_KEEP`, what a recording carries (once per file, about 0.25 MB).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from alp3d_core.robot.lite import LITE_GROUP, decimate
from alp3d_core.robot.scene import E3Scene

__all__ = ["ARM_BODIES", "RECORDING_KEEP", "BodyMesh", "body_collision_meshes",
           "body_visual_meshes", "vertex_normals"]

ARM_BODIES = ("link0", "link1", "link2", "link3", "link4", "link5", "link6", "link7", "hand",
              "left_finger", "right_finger")
_DARK = ("hand", "left_finger", "right_finger")
# Of the light copies' triangles, what a recording's meshes keep (small parts stay whole):
# about 9,000 triangles for the arm. The black rings, the joint caps and the hand's parts
# keep their shapes and colours at this size.
RECORDING_KEEP = 0.2


@dataclass(frozen=True)
class BodyMesh:
    """One body's collision geometry in the body's own frame."""

    name: str
    body: int  # MuJoCo body id
    vertices: NDArray[np.float32]  # (V, 3)
    faces: NDArray[np.int32]  # (F, 3)
    rgb: tuple[int, int, int]  # the Panda's colours: white links, a dark hand
    vertex_rgb: NDArray[np.uint8] | None = None  # (V, 3) per vertex, where parts differ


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
            verts.append(_geom_in_body(m, g, m.mesh_vert[va:va + vn]))
            faces.append(m.mesh_face[fa:fa + fn] + offset)
            offset += vn
        if verts:
            rgb = (76, 76, 76) if name in _DARK else (234, 234, 239)
            out.append(BodyMesh(name, b, np.concatenate(verts).astype(np.float32),
                                np.concatenate(faces).astype(np.int32), rgb))
    return out


def _geom_in_body(model: mujoco.MjModel, g: int, vertices: NDArray[np.floating]
                  ) -> NDArray[np.float64]:
    """Mesh vertices of geom ``g`` in its body's frame."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.geom_quat[g])
    return np.asarray(vertices, np.float64) @ R.reshape(3, 3).T + model.geom_pos[g]


def body_visual_meshes(scene: E3Scene, keep: float = RECORDING_KEEP) -> list[BodyMesh]:
    """The visual meshes of every arm body, from their light copies with about ``keep`` of
    those triangles, merged per body, each vertex in its part's material colour."""
    if not 0.0 < keep <= 1.0:
        raise ValueError(f"keep must be in (0, 1] (a fraction of the triangles), got {keep}")
    m = scene.model
    out = []
    for name in ARM_BODIES:
        b = m.body(name).id
        verts, faces, colours, offset = [], [], [], 0
        for g in range(m.ngeom):
            if m.geom_bodyid[g] != b or m.geom_group[g] != LITE_GROUP or \
                    m.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
                continue
            mid = m.geom_dataid[g]
            va, vn = m.mesh_vertadr[mid], m.mesh_vertnum[mid]
            fa, fn = m.mesh_faceadr[mid], m.mesh_facenum[mid]
            v, f = m.mesh_vert[va:va + vn], m.mesh_face[fa:fa + fn]
            if keep < 1.0:
                v, f = decimate(v, f, keep)
            rgba = m.mat_rgba[m.geom_matid[g]] if m.geom_matid[g] >= 0 else m.geom_rgba[g]
            verts.append(_geom_in_body(m, g, v))
            faces.append(np.asarray(f) + offset)
            colours.append(np.tile(np.round(255 * rgba[:3]).astype(np.uint8), (len(v), 1)))
            offset += len(v)
        if verts:
            rgb = (76, 76, 76) if name in _DARK else (234, 234, 239)
            out.append(BodyMesh(name, b, np.concatenate(verts).astype(np.float32),
                                np.concatenate(faces).astype(np.int32), rgb,
                                np.concatenate(colours)))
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
