"""What a recording draws: the robot, the search tree, and the layout of rerun's viewer."""

from __future__ import annotations

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from alp3d_core.config import SceneConfig
from alp3d_core.events import ActionChosen
from alp3d_core.planning import TreeSnapshot
from alp3d_core.robot import E3Scene
from alp3d_core.robot.meshes import ARM_BODIES, body_visual_meshes, vertex_normals
from alp3d_viz.colors import BLOCKED, GOLD, q_colors
from alp3d_viz.framing import frame_camera

__all__ = ["blueprint", "log_body_poses", "log_robot_meshes", "log_tree", "rgb255"]

_ROBOT_BODIES = ARM_BODIES


def blueprint(scene_config: SceneConfig | None = None) -> rrb.Blueprint:
    """3D view beside the camera images, time series and the text log; the 3D view opens
    framed on the target box (where the tree grows), as the live page does."""
    cfg = scene_config or SceneConfig()
    eye, look = frame_camera(np.array([cfg.target_box_min, cfg.target_box_max]))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="world", name="scene and search tree",
                              eye_controls=rrb.EyeControls3D(position=eye, look_target=look,
                                                             eye_up=(0.0, 0.0, 1.0))),
            rrb.Vertical(
                rrb.Horizontal(
                    rrb.Spatial2DView(origin="world/anchor/camera", name="wrist (anchor)"),
                    rrb.Spatial2DView(origin="cameras/workspace", name="workspace"),
                    rrb.Spatial2DView(origin="imagined", name="imagined"),
                ),
                rrb.TimeSeriesView(origin="metrics/task", name="task"),
                rrb.TimeSeriesView(origin="metrics/planner", name="planner"),
                rrb.TextLogView(origin="log", name="events"),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def rgb255(rgba: tuple[float, ...]) -> list[int]:
    """0-1 RGBA to 0-255 RGB."""
    return [int(255 * c) for c in rgba[:3]]


def log_robot_meshes(rec: rr.RecordingStream, scene: E3Scene) -> None:
    """The arm's visual meshes (light copies, about 9,000 triangles) in their materials'
    colours, shaded (vertex normals), once per recording (static), one entity per body.
    The full visual meshes (136k triangles) would take about 3 MB of every file; these take
    about 0.25 MB."""
    for mesh in body_visual_meshes(scene):
        rec.log(f"world/robot/{mesh.name}/mesh", rr.Mesh3D(
            vertex_positions=mesh.vertices, triangle_indices=mesh.faces.astype(np.uint32),
            vertex_normals=vertex_normals(mesh), vertex_colors=mesh.vertex_rgb), static=True)


def log_body_poses(rec: rr.RecordingStream, scene: E3Scene, data: mujoco.MjData,
                   q: np.ndarray) -> None:
    """Every robot body's pose at arm configuration ``q`` (7,) (``data`` is scratch)."""
    data.qpos[scene.qpos_adr] = q
    mujoco.mj_kinematics(scene.model, data)
    d = data
    for name in _ROBOT_BODIES:
        b = scene.model.body(name).id
        rec.log(f"world/robot/{name}", rr.Transform3D(
            translation=d.xpos[b].copy(), mat3x3=d.xmat[b].reshape(3, 3).copy()))


def log_tree(rec: rr.RecordingStream, snap: TreeSnapshot, choice: ActionChosen | None) -> None:
    """The live tree: nodes coloured by Q and sized by visits, edges, the chosen action."""
    if choice is not None and choice.chosen >= 0 and choice.root >= 0 \
            and choice.chosen < snap.size:
        rec.log("world/tree/chosen", rr.LineStrips3D(
            [[snap.tcp[choice.root], snap.tcp[choice.chosen]]], radii=0.003, colors=[GOLD]))
    ids = np.nonzero(snap.alive)[0]
    q = snap.q_value[ids]
    finite = q[np.isfinite(q)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    colors = q_colors(q, lo, hi)
    colors[snap.blocked[ids]] = BLOCKED  # E3-O: an obstacle blocks the motion to these
    rec.log("world/tree/nodes", rr.Points3D(
        snap.tcp[ids], colors=colors,
        radii=(0.004 + 0.002 * np.log1p(snap.visits[ids])).astype(np.float32),
        labels=[str(i) for i in ids]))
    kids = ids[snap.parent[ids] >= 0]
    kids = kids[snap.alive[snap.parent[kids]]]
    strips = np.stack([snap.tcp[snap.parent[kids]], snap.tcp[kids]], axis=1)
    rec.log("world/tree/edges", rr.LineStrips3D(
        strips.astype(np.float32),
        radii=(0.0008 + 0.0006 * np.log1p(snap.visits[kids])).astype(np.float32),
        colors=[200, 200, 200]))
