"""The scene around the tree: the arm, the targets as the world has them and as the agent
remembers them, the step's goal, the TCP path, the anchor and its wrist frame."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import viser
from numpy.typing import NDArray

from alp3d_core.events import RealFrame
from alp3d_core.geometry import mat_to_quat
from alp3d_core.robot import TARGET_RGBA, E3Scene
from alp3d_viz.colors import GOLD
from alp3d_viz.live.robot_view import LiveRobot
from alp3d_viz.plates import PLATE_RGB, plate_mesh

__all__ = ["WorldView"]

_GL_TO_CV = np.diag([1.0, -1.0, -1.0])  # OpenGL camera axes -> viser's OpenCV frustum axes


def _wxyz(R: NDArray[np.float64]) -> tuple[float, float, float, float]:
    q = mat_to_quat(R)
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def _xyz(p: NDArray[np.float64]) -> tuple[float, float, float]:
    return float(p[0]), float(p[1]), float(p[2])


def floor_grid(centre: tuple[float, float], half: float, cell: float,
               every: int) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Line segments (n, 2, 3) of a square grid on the floor, ``2 * half`` wide around
    ``centre``, a line each ``cell`` (``2 * half`` a whole number of cells): the plain lines,
    and every ``every``-th with the border (the sections)."""
    n = round(2 * half / cell)
    cx, cy = centre
    z = 0.0005  # just above the floor, so the arm's base never hides in it
    plain: list[list[list[float]]] = []
    section: list[list[list[float]]] = []
    for k in range(n + 1):
        off = -half + k * cell
        lines = section if k % every == 0 or k == n else plain
        lines.append([[cx + off, cy - half, z], [cx + off, cy + half, z]])
        lines.append([[cx - half, cy + off, z], [cx + half, cy + off, z]])
    return np.array(plain, np.float32).reshape(-1, 2, 3), np.array(section, np.float32)


class WorldView:
    """Draws the world part of the scene from the view state's episode facts."""

    def __init__(self, server: viser.ViserServer, scene: E3Scene, *,
                 detailed_robot: bool = False) -> None:
        self.server, self.scene = server, scene
        self.robot = LiveRobot(server, scene, detailed=detailed_robot)
        self._drawn: dict[str, bytes] = {}  # scene node -> what it shows, to skip re-adding
        # Nodes whose shape stays and whose pose moves (memory marks, the goal cross, the
        # anchor and its frustum): made once, then only moved. Re-making a mesh or a line
        # costs the browser far more than a pose update, in software WebGL above all.
        self._posed: dict[str, Any] = {}
        self._q_drawn: bytes = b""
        self._build_static()

    def _changed(self, name: str, *parts: object) -> bool:
        """Whether scene node ``name`` would now show something else (then remember it)."""
        sig = b"|".join(np.asarray(p).tobytes() if isinstance(p, np.ndarray) else
                        repr(p).encode() for p in parts)
        if self._drawn.get(name) == sig:
            return False
        self._drawn[name] = sig
        return True

    def _build_static(self) -> None:
        sc = self.server.scene
        # The floor grid as thin lines rather than viser's grid plane: the plane's shader runs
        # for every pixel of the floor, about a quarter of a frame in software WebGL; the 42
        # lines cost only the pixels they cover (about a tenth), and look the same.
        cells, sections = floor_grid(centre=(0.4, 0.0), half=1.0, cell=0.1, every=5)
        sc.add_line_segments("/grid/cells", cells, (200, 200, 200), thickness=1.0,
                             thickness_units="screen")
        sc.add_line_segments("/grid/sections", sections, (140, 140, 140), thickness=1.5,
                             thickness_units="screen")
        lo, hi = np.array(self.scene.config.target_box_min), np.array(
            self.scene.config.target_box_max)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        edges = [(a, b) for a in range(8) for b in range(a + 1, 8)
                 if bin(a ^ b).count("1") == 1]
        sc.add_line_segments("/workspace/target_box", np.array([[corners[a], corners[b]]
                                                              for a, b in edges], np.float32),
                             (120, 120, 120), thickness=1.0, thickness_units="screen")
        # The browser makes each point cloud its own material, and drops the shader program
        # when the last cloud using it goes (a small tree's only chunk replaced, a chunk
        # recoloured): the next frame compiles it again, which in software WebGL stalls that
        # frame. Two clouds that never change keep both programs (colour per point, one
        # colour) alive: three points of no size in the middle of the arm's base.
        inside = np.tile(np.array([-0.04, 0.0, 0.07], np.float16), (2, 1))
        sc.add_point_cloud("/programs/per_point", inside, np.zeros((2, 3), np.uint8),
                           point_size=1e-5, precision="float16")
        sc.add_point_cloud("/programs/one_colour", inside[:1], (0, 0, 0), point_size=1e-5,
                           precision="float16")

    def _place(self, name: str, make: Callable[[], Any], wxyz: tuple[float, ...] | None,
               position: tuple[float, float, float]) -> None:
        """Move node ``name`` to a pose, making it with ``make()`` the first time."""
        handle = self._posed.get(name)
        if handle is None:
            self._posed[name] = handle = make()
        if wxyz is not None:
            handle.wxyz = wxyz
        handle.position = position

    def reset(self) -> None:
        """Remove what belonged to the previous episode (path, goal, memory, anchor)."""
        sc = self.server.scene
        for handle in self._posed.values():
            handle.remove()
        for name in {*self._drawn, "/trajectory"} - {*self._posed, "/targets"}:
            sc.add_frame(name, show_axes=False)  # the new episode's targets replace those
        self._posed.clear()
        self._drawn.clear()

    def draw(self, ep: Any, frames: dict[str, RealFrame]) -> None:
        """Pose the arm and redraw targets, memory, goal, path and anchor."""
        sc = self.server.scene
        q = ep.q_measured if ep.q_measured is not None else self.scene.home_q
        if q.tobytes() != self._q_drawn:
            self._q_drawn = q.tobytes()
            self.robot.pose(q)
        if ep.targets is not None and self._changed("/targets", ep.targets, ep.labels,
                                                    sorted(ep.occluded)):
            for i, lab in enumerate(ep.labels):
                rgba = TARGET_RGBA[lab]
                color = (int(255 * rgba[0]), int(255 * rgba[1]), int(255 * rgba[2]))
                occluded = lab in ep.occluded
                sc.add_icosphere(f"/targets/{lab}", radius=self.scene.config.target_radius_m,
                                 color=color, position=tuple(ep.targets[i]),
                                 opacity=0.25 if occluded else 1.0)
                sc.add_label(f"/targets/{lab}/label", f"{lab} (occluded)" if occluded else lab,
                             position=(0.0, 0.0, 0.035))
        if self._changed("/obstacles", ep.obstacles):
            if ep.obstacles:
                vertices, faces = plate_mesh(ep.obstacles)
                sc.add_mesh_simple("/obstacles", vertices, faces, color=PLATE_RGB,
                                   side="double", flat_shading=True)
            else:
                sc.add_frame("/obstacles", show_axes=False)
        for lab, pos in ep.remembered.items():
            name = f"/memory/{lab}"
            if self._changed(name, pos):
                self._place(name, functools.partial(
                    sc.add_icosphere, name, radius=0.006, color=(255, 255, 255), opacity=0.8),
                    None, _xyz(pos))
        if ep.goal_true is not None and self._changed("/goal", ep.goal_true):
            arms = 0.03 * np.eye(3)
            self._place("/goal", lambda: sc.add_line_segments(
                "/goal", np.stack([-arms, arms], axis=1).astype(np.float32), (230, 30, 30),
                thickness=4.0, thickness_units="screen"), None, _xyz(ep.goal_true))
        if len(ep.trajectory) > 1 and self._changed("/trajectory", len(ep.trajectory)):
            pts = np.array([p for p, _, _ in ep.trajectory])
            mem = np.array([m for _, _, m in ep.trajectory[1:]])
            seg = np.stack([pts[:-1], pts[1:]], axis=1).astype(np.float32)
            colors = np.where(mem[:, None, None], np.array(GOLD, np.uint8),
                              np.array((20, 160, 180), np.uint8))
            sc.add_line_segments("/trajectory", seg, np.broadcast_to(colors, seg.shape).copy(),
                                 thickness=3.0, thickness_units="screen")
        if ep.anchor_c2w is not None and self._changed("/anchor", ep.anchor_c2w):
            c2w = ep.anchor_c2w
            self._place("/anchor", lambda: sc.add_frame("/anchor", axes_length=0.06,
                                                        axes_radius=0.003),
                        _wxyz(c2w[:3, :3]), _xyz(c2w[:3, 3]))
        wrist = frames.get("wrist")
        if wrist is not None and wrist.rgb is not None and self._changed("/anchor_frustum",
                                                                          wrist.c2w):
            c2w = wrist.c2w
            h, w = wrist.rgb.shape[:2]
            # Small and without its image, so that it does not hide the tree around the TCP
            # (the wrist frame is in the Run tab).
            self._place("/anchor_frustum", lambda: sc.add_camera_frustum(
                "/anchor_frustum", fov=math.radians(self.scene.config.wrist_fovy_deg),
                aspect=w / h, scale=0.02, color=GOLD),
                _wxyz(c2w[:3, :3] @ _GL_TO_CV), _xyz(c2w[:3, 3]))
