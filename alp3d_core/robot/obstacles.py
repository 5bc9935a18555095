"""E3-O's obstacles in a MuJoCo model, and the collision check every agent's candidates pass.

An obstacle is a thin plate: a cylinder of radius ``radius`` and half-thickness ``half``,
centred at ``centre`` with its axis along ``normal``. :func:`place_obstacles` puts a set of them
into a model's obstacle slots (their sizes live in the model, their poses in the data), so the
simulator, the collision check and the MuJoCo world model all hold the same geometry.

:class:`CollisionChecker` answers whether an arm configuration, or the straight joint-space
motion to it, touches an obstacle, with MuJoCo's own collision detection on a private copy of
the scene. The obstacles are known static scene geometry (like the floor) given to every agent
alike; the check knows nothing of goals or planners.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from alp3d_core.geometry import mat_to_quat
from alp3d_core.robot.scene import OBSTACLE_MARGIN_M, OBSTACLE_PARK, E3Scene

__all__ = ["CollisionChecker", "Obstacle", "place_obstacles", "plate_distance"]

F64 = NDArray[np.float64]


@dataclass(frozen=True, slots=True, eq=False)
class Obstacle:
    """One plate: where it is, which way it faces, how large, and which step it blocks."""

    centre: F64  # (3,) world
    normal: F64  # (3,) unit axis of the plate
    radius: float  # m
    half: float  # half-thickness, m
    step: int  # the E3 step whose straight path it crosses

    def row(self) -> tuple[float, ...]:
        """(x, y, z, nx, ny, nz, radius, half, step): the form events and files carry."""
        return (*map(float, self.centre), *map(float, self.normal), self.radius, self.half,
                float(self.step))

    @classmethod
    def from_row(cls, row: tuple[float, ...] | list[float]) -> Obstacle:
        """Inverse of :meth:`row`."""
        if len(row) != 9:
            raise ValueError(f"an obstacle row has 9 numbers (centre, normal, radius, half, "
                             f"step), got {len(row)}")
        return cls(np.array(row[:3], dtype=np.float64), np.array(row[3:6], dtype=np.float64),
                   float(row[6]), float(row[7]), int(row[8]))

    def frame(self) -> F64:
        """(3, 3) rotation whose columns are the plate's x, y (in its face) and z (normal)."""
        z = self.normal / np.linalg.norm(self.normal)
        helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        x = np.cross(helper, z)
        x /= np.linalg.norm(x)
        return np.stack([x, np.cross(z, x), z], axis=1)

    def quat(self) -> F64:
        """(4,) wxyz rotation taking the cylinder's +z onto ``normal``."""
        return mat_to_quat(self.frame())


def plate_distance(obstacle: Obstacle, point: F64) -> float:
    """Distance (m) from a point (3,) to the solid plate (0 inside)."""
    d = np.asarray(point, dtype=np.float64) - obstacle.centre
    h = float(d @ obstacle.normal)
    rho = float(np.linalg.norm(d - h * obstacle.normal))
    return math.hypot(max(0.0, abs(h) - obstacle.half), max(0.0, rho - obstacle.radius))


def place_obstacles(scene: E3Scene, model: mujoco.MjModel, data: mujoco.MjData,
                    obstacles: tuple[Obstacle, ...]) -> None:
    """Size and place ``obstacles`` in the slots of ``model``/``data`` (a copy of the scene's
    model); the slots left over are parked out of sight."""
    if len(obstacles) > len(scene.obstacle_geom):
        raise ValueError(f"{len(obstacles)} obstacles, but the scene has "
                         f"{len(scene.obstacle_geom)} slots (SceneConfig.obstacles)")
    for k, (gid, mid) in enumerate(zip(scene.obstacle_geom, scene.obstacle_mocap)):
        if k < len(obstacles):
            o = obstacles[k]
            model.geom_size[gid] = (o.radius, o.half, 0.0)
            model.geom_rbound[gid] = math.hypot(o.radius, o.half)
            model.geom_aabb[gid] = (0.0, 0.0, 0.0, o.radius, o.radius, o.half)
            data.mocap_pos[mid] = o.centre
            data.mocap_quat[mid] = o.quat()
        else:
            data.mocap_pos[mid] = OBSTACLE_PARK
            data.mocap_quat[mid] = (1.0, 0.0, 0.0, 0.0)


class CollisionChecker:
    """Whether arm configurations touch the obstacles (MuJoCo collision detection).

    ``margin``: contacts closer than this count (a configuration grazing a plate is blocked).
    ``resolution``: the largest joint change (rad, inf-norm) between the configurations
    checked along a motion. Not thread-safe (one per agent).
    """

    def __init__(self, scene: E3Scene, obstacles: tuple[Obstacle, ...] = (), *,
                 margin: float = OBSTACLE_MARGIN_M, resolution: float = 0.05) -> None:
        self.scene = scene
        self.resolution = resolution
        self.model = m = scene.reset_model(scene.copy_model())
        self.data = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, self.data, 0)
        slots = set(scene.obstacle_geom)
        # Only arm-obstacle pairs are tested: robot geoms have type 2 and no affinity, the
        # obstacle slots affinity 2 and no type, everything else (the floor) neither.
        for gid in range(m.ngeom):
            if gid in slots:
                m.geom_contype[gid], m.geom_conaffinity[gid] = 0, 2
                m.geom_margin[gid] = margin
            elif m.geom_contype[gid] or m.geom_conaffinity[gid]:
                robot = m.body_rootid[m.geom_bodyid[gid]] != 0
                m.geom_contype[gid], m.geom_conaffinity[gid] = (2 if robot else 0), 0
        self._margin = margin
        lo = int(scene.qpos_adr[0])
        if not np.array_equal(scene.qpos_adr, np.arange(lo, lo + 7)):
            raise ValueError("the arm's joints are not the model's first qpos entries")
        self._qslice = slice(lo, lo + 7)
        self.obstacles: tuple[Obstacle, ...] = ()
        self.place(obstacles)

    def place(self, obstacles: tuple[Obstacle, ...]) -> None:
        """Check against these obstacles from now on."""
        self.obstacles = tuple(obstacles)
        place_obstacles(self.scene, self.model, self.data, self.obstacles)

    def penetration(self, q: F64) -> float:
        """How far (m) the arm at q (7,) reaches into an obstacle, its margin included:
        0 when clear, > 0 when closer than the margin."""
        if not self.obstacles:
            return 0.0
        d = self.data
        d.qpos[self._qslice] = q
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_collision(self.model, d)
        n = d.ncon
        if n == 0:
            return 0.0
        return float(max(0.0, self._margin - float(d.contact.dist[:n].min())))

    def collides(self, q: F64) -> bool:
        """Whether the arm at q (7,) is within the margin of an obstacle."""
        return self.penetration(q) > 0.0

    def motion_collides(self, q0: F64, q1: F64) -> bool:
        """Whether the straight joint-space motion from q0 to q1 (end included, start not)
        comes within the margin of an obstacle."""
        q0, q1 = np.asarray(q0, dtype=np.float64), np.asarray(q1, dtype=np.float64)
        steps = max(1, math.ceil(float(np.max(np.abs(q1 - q0))) / self.resolution))
        return any(self.collides(q0 + (q1 - q0) * (k / steps)) for k in range(steps, 0, -1))

    def blocked(self, q0: F64, qs: F64) -> list[bool]:
        """For each candidate configuration in qs (N, 7), whether the motion to it from q0
        (7,) is blocked."""
        if not self.obstacles:
            return [False] * len(qs)
        return [self.motion_collides(q0, q) for q in qs]
