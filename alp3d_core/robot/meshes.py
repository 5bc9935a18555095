"""The arm's meshes, merged per body, for drawings that must stay cheap.

* the collision meshes: 3,050 triangles for the whole arm where the visual meshes have 136k,
  in two colours (white links, a dark hand); a browser without a GPU and the inspector's
  ghost use these;
* the visual meshes, from their light copies (:mod:`alp3d_core.robot.lite`) decimated again,
  with each part's material colour per vertex: about 9,000 triangles at
  :data:`RECORDING_KEEP`, what a recording carries (once per file, about 0.25 MB).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from alp3d_core.robot.lite import LITE_GROUP, decimated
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


def _body_geoms(model: mujoco.MjModel, body: int, group: int
                ) -> Iterator[tuple[int, NDArray[np.float64], NDArray[np.int32]]]:
    """(geom id, its mesh's vertices, its faces) of every mesh geom of ``group`` on
    ``body``."""
    m = model
    for g in range(m.ngeom):
        if m.geom_bodyid[g] != body or m.geom_group[g] != group or \
                m.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
            continue
        mid = m.geom_dataid[g]
        va, vn = m.mesh_vertadr[mid], m.mesh_vertnum[mid]
        fa, fn = m.mesh_faceadr[mid], m.mesh_facenum[mid]
        yield g, m.mesh_vert[va:va + vn], m.mesh_face[fa:fa + fn]


def _geom_in_body(model: mujoco.MjModel, g: int, vertices: NDArray[np.floating]
                  ) -> NDArray[np.float64]:
    """Mesh vertices of geom ``g`` in its body's frame."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.geom_quat[g])
    return np.asarray(vertices, np.float64) @ R.reshape(3, 3).T + model.geom_pos[g]


def _merged(name: str, body: int, parts: list[tuple[NDArray[np.float64], NDArray[np.int32]]],
            vertex_rgb: list[NDArray[np.uint8]] | None = None) -> BodyMesh:
    """One body's mesh from its parts (vertices in the body frame, faces), in order."""
    offsets = np.cumsum([0] + [len(v) for v, _ in parts[:-1]])
    rgb = (76, 76, 76) if name in _DARK else (234, 234, 239)
    return BodyMesh(name, body, np.concatenate([v for v, _ in parts]).astype(np.float32),
                    np.concatenate([f + o for (_, f), o in zip(parts, offsets)]).astype(np.int32),
                    rgb, None if vertex_rgb is None else np.concatenate(vertex_rgb))


def body_collision_meshes(scene: E3Scene) -> list[BodyMesh]:
    """The collision meshes (geom group 3) of every arm body, merged per body."""
    m = scene.model
    out = []
    for name in ARM_BODIES:
        b = m.body(name).id
        parts = [(_geom_in_body(m, g, v), f) for g, v, f in _body_geoms(m, b, 3)]
        if parts:
            out.append(_merged(name, b, parts))
    return out


def body_visual_meshes(scene: E3Scene, keep: float = RECORDING_KEEP) -> list[BodyMesh]:
    """The visual meshes of every arm body, from their light copies with about ``keep`` of
    those triangles, merged per body, each vertex in its part's material colour."""
    if not 0.0 < keep <= 1.0:
        raise ValueError(f"keep must be in (0, 1] (a fraction of the triangles), got {keep}")
    m = scene.model
    out = []
    for name in ARM_BODIES:
        b = m.body(name).id
        parts, colours = [], []
        for g, v, f in _body_geoms(m, b, LITE_GROUP):
            if keep < 1.0:
                v, f = decimated(v, f, keep)
            rgba = m.mat_rgba[m.geom_matid[g]] if m.geom_matid[g] >= 0 else m.geom_rgba[g]
            parts.append((_geom_in_body(m, g, v), f))
            colours.append(np.tile(np.round(255 * rgba[:3]).astype(np.uint8), (len(v), 1)))
        if parts:
            out.append(_merged(name, b, parts, colours))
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
