"""Light copies of the Panda's visual meshes, for RGB frames that must stay cheap.

The menagerie's visual meshes have 136k triangles. On a CPU renderer (Mesa's llvmpipe) the
triangles, not the pixels, are what an RGB frame costs: a wrist and workspace pair takes
~35 ms with them against ~6 ms for depth and segmentation with the collision meshes. Each
visual mesh is decimated here (quadric edge collapse, ``fast-simplification``) to a sixth of
its triangles and added beside the original as a geom of :data:`LITE_GROUP`, with the same
body, pose and material, no contact and no mass: the model's physics are unchanged, and a
renderer draws either look by its geom groups (``scene_option(robot="lite")``). At the
cameras' 320x240 and 160x120 the two looks differ by a pixel here and there along edges.

The decimation is a function of the mesh data alone; :func:`decimated` runs it once per
process for each mesh and fraction (~0.3 s for the light copies) and keeps it for every scene
built after it.
"""

from __future__ import annotations

import hashlib

import fast_simplification
import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["LITE_GROUP", "LITE_KEEP", "add_lite_visuals", "decimate", "decimated"]

LITE_GROUP = 1  # geom group of the light visual meshes (the menagerie leaves it empty)
VISUAL_GROUP = 2  # the menagerie's visual meshes
LITE_KEEP = 1 / 6  # fraction of a visual mesh's triangles its light copy keeps
_SMALL = 300  # meshes with fewer triangles than this are copied as they are

_Mesh = tuple[NDArray[np.float64], NDArray[np.int32]]
_CACHE: dict[tuple[bytes, float], _Mesh] = {}


def decimate(vertices: NDArray[np.floating], faces: NDArray[np.integer],
             keep: float = LITE_KEEP) -> _Mesh:
    """(vertices (V', 3), faces (F', 3)) of a mesh with about ``keep`` of its triangles.

    The menagerie's meshes are triangle soups (every corner its own vertex, for its own
    normal): corners at the same place are welded first, so that edges can collapse."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    _, first, corner = np.unique(np.round(v * 1e6).astype(np.int64), axis=0,
                                 return_index=True, return_inverse=True)
    welded = corner.reshape(-1)[f]
    welded = welded[(welded[:, 0] != welded[:, 1]) & (welded[:, 1] != welded[:, 2])
                    & (welded[:, 0] != welded[:, 2])]
    points = v[first]
    if len(welded) < _SMALL:
        return points, welded.astype(np.int32)
    out_v, out_f = fast_simplification.simplify(points, welded.astype(np.int32),
                                                target_reduction=1.0 - keep)
    return np.asarray(out_v, dtype=np.float64), np.asarray(out_f, dtype=np.int32)


def decimated(vertices: NDArray[np.floating], faces: NDArray[np.integer],
              keep: float = LITE_KEEP) -> _Mesh:
    """:func:`decimate`, once per process for each mesh and ``keep``; the arrays returned
    are shared, so they are read-only."""
    v, f = np.ascontiguousarray(vertices), np.ascontiguousarray(faces)
    key = (hashlib.blake2b(v.tobytes() + f.tobytes() + str((v.dtype, f.dtype)).encode(),
                           digest_size=16).digest(), float(keep))
    if key not in _CACHE:
        out = decimate(v, f, keep)
        for a in out:
            a.setflags(write=False)
        _CACHE[key] = out
    return _CACHE[key]


def add_lite_visuals(spec: mujoco.MjSpec, model: mujoco.MjModel) -> int:
    """Add to ``spec`` a light copy of every visual mesh geom of ``model`` (``spec``
    compiled, unchanged since); returns how many triangles the copies have in all.

    Each copy takes the compiled geom's pose in its body (MuJoCo has already moved the
    mesh into its own frame and the geom with it), so the copy lands where the original is."""
    triangles = 0
    for g in range(model.ngeom):
        if model.geom_group[g] != VISUAL_GROUP or model.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
            continue
        mid = model.geom_dataid[g]
        va, vn = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
        fa, fn = model.mesh_faceadr[mid], model.mesh_facenum[mid]
        vertices, faces = model.mesh_vert[va:va + vn], model.mesh_face[fa:fa + fn]
        lite_v, lite_f = decimated(vertices, faces)
        triangles += len(lite_f)
        name = f"lite_{model.mesh(mid).name}_{g}"
        mesh = spec.add_mesh(name=name)
        mesh.uservert = lite_v.ravel().tolist()
        mesh.userface = lite_f.ravel().tolist()
        body = spec.body(model.body(model.geom_bodyid[g]).name)
        geom = body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=name,
                             pos=model.geom_pos[g].tolist(), quat=model.geom_quat[g].tolist(),
                             group=LITE_GROUP, contype=0, conaffinity=0, mass=0.0,
                             rgba=model.geom_rgba[g].tolist())
        if model.geom_matid[g] >= 0:
            geom.material = model.mat(model.geom_matid[g]).name
    return triangles
