"""E3-O: obstacles across the straight paths of E3's steps (``alp3d e3 --task e3-o``).

E3-O is E3 (same targets, steps, memory and occlusion) with one thin plate placed across the
straight TCP path of each step long enough to hold one, memory returns included. A step's
nominal path runs from the previous step's goal (the home TCP for step 1) to its own goal.
Each plate is drawn from the episode's own random stream (``episode_rng(seed, episode, 2)``),
so every variant faces the same plates, and is kept only if all of these hold:

* it crosses the straight segment at a fraction in ``FRACTION``, square to it, with a radius
  in ``RADIUS_M`` (so the TCP's straight path is blocked) and the arm's straight joint-space
  motion between the two goals' IK solutions collides with it;
* it is at least ``CLEARANCE_M`` from every goal, target and the home TCP, above the floor,
  and clear of the other plates; the arm at home and at every goal's IK solution touches none;
* every step placed so far stays passable with all plates in the scene: a step's straight
  motion is free, or a detour through a waypoint ``DETOUR_M`` beyond its plate's rim (in one of
  four directions) is free on both legs, within the joint limits (IK) and the step's budget.

A step whose segment is shorter than ``MIN_SEGMENT_M`` or that finds no plate in ``TRIES`` draws
goes without. Agents know the plates as static scene geometry (like the floor), all alike:
candidates are collision-checked against them (:class:`~alp3d_core.robot.obstacles.
CollisionChecker`); no planner is told where a detour lies.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from alp3d_core.config import SceneConfig
from alp3d_core.e3.protocol import STEPS, goal_parts
from alp3d_core.e3.targets import EpisodeTargets, episode_rng
from alp3d_core.errors import ConfigError, choices
from alp3d_core.robot import E3Scene, KinematicBridge
from alp3d_core.robot.obstacles import CollisionChecker, Obstacle, plate_distance

__all__ = ["TASKS", "EpisodeObstacles", "sample_obstacles", "task_of", "task_scene"]

F64 = NDArray[np.float64]
TASKS = ("e3", "e3-o")
E3O_SLOTS = 5  # one per step
FRACTION = (0.35, 0.65)
RADIUS_M = (0.05, 0.08)
HALF_THICKNESS_M = 0.01
CLEARANCE_M = 0.04
MIN_SEGMENT_M = 0.15
DETOUR_M = 0.10
TRIES = 80
SEPARATION_M = 0.02  # between the rims of two plates (their centres r1 + r2 + this apart)
POSTURE_SEEDS = 8
FLOOR_CLEARANCE_M = 0.02


def task_scene(task: str, base: SceneConfig | None = None) -> SceneConfig:
    """The scene config of task ``task`` ("e3" or "e3-o") over ``base``."""
    base = base or SceneConfig()
    if task not in TASKS:
        raise ConfigError("run", "task", task, choices(TASKS))
    return dataclasses.replace(base, obstacles=E3O_SLOTS if task == "e3-o" else 0)


def task_of(scene_config: SceneConfig) -> str:
    """The task a scene config runs: "e3-o" when it has obstacle slots."""
    return "e3-o" if scene_config.obstacles else "e3"


@dataclass(frozen=True, slots=True, eq=False)
class EpisodeObstacles:
    """One episode's plates and the evidence of the placement rules."""

    obstacles: tuple[Obstacle, ...]
    blocked_steps: tuple[int, ...]  # the steps that got a plate
    draws: int  # plates drawn, rejected ones included


def _step_points(scene: E3Scene, targets: EpisodeTargets) -> list[F64]:
    """Home TCP, then the true goal of each step in order."""
    pts = [scene.home_tcp()]
    for _, label, _ in STEPS:
        pts.append(np.mean([targets.positions[p] for p in goal_parts(label)], axis=0))
    return pts


class _Placer:
    def __init__(self, scene: E3Scene, targets: EpisodeTargets, bridge: KinematicBridge) -> None:
        self.scene, self.bridge = scene, bridge
        self.points = _step_points(scene, targets)
        self.keep_clear = [*self.points, *targets.positions.values()]
        # Postures that put the TCP at each step's goal: IK from the previous goal's posture,
        # from home and from a few fixed perturbations of home. With plates in the scene a
        # goal is reachable when one of its postures is clear of them.
        rng = episode_rng(targets.seed, targets.episode, stream=3)
        seeds = [scene.home_q + rng.normal(0.0, 0.4, 7) for _ in range(POSTURE_SEEDS)]
        chain = [scene.home_q.copy()]
        self.postures: list[list[F64]] = [[scene.home_q.copy()]]
        tol = scene.config.reach_tolerance_m
        for p in self.points[1:]:
            found = []
            for q0 in (chain[-1], scene.home_q, *seeds):
                q, err = bridge.solve_ik(p, bridge.clip(q0), tol=tol)
                if err <= 2 * tol:
                    found.append(q)
            chain.append(found[0] if found else chain[-1])
            self.postures.append(found or [chain[-1]])
        self.checker = CollisionChecker(scene)
        self.qs: list[F64] = chain

    def _clear_postures(self) -> bool:
        """Pick a posture clear of the current plates for every goal; False if one has none."""
        chosen = []
        for options in self.postures:
            free = [q for q in options if not self.checker.collides(q)]
            if not free:
                return False
            chosen.append(free[0])
        self.qs = chosen
        return True

    def plate(self, step: int, rng: np.random.Generator) -> Obstacle | None:
        s, g = self.points[step - 1], self.points[step]
        length = float(np.linalg.norm(g - s))
        if length < MIN_SEGMENT_M:
            return None
        normal = (g - s) / length
        return Obstacle(s + rng.uniform(*FRACTION) * (g - s), normal,
                        float(rng.uniform(*RADIUS_M)), HALF_THICKNESS_M, step)

    def acceptable(self, plate: Obstacle, placed: list[Obstacle]) -> bool:
        if any(plate_distance(plate, p) < CLEARANCE_M for p in self.keep_clear):
            return False
        rim = plate.radius * float(np.sqrt(max(0.0, 1.0 - plate.normal[2] ** 2)))
        if plate.centre[2] - rim - plate.half < FLOOR_CLEARANCE_M:
            return False
        if any(np.linalg.norm(plate.centre - o.centre) < plate.radius + o.radius + SEPARATION_M
               for o in placed):
            return False
        trial = [*placed, plate]
        self.checker.place(tuple(trial))
        if not self._clear_postures():
            return False
        k = plate.step
        if not self.checker.motion_collides(self.qs[k - 1], self.qs[k]):
            return False  # it does not block the straight motion
        return all(self._passable(step, trial) for step in range(1, k + 1))

    def _passable(self, step: int, plates: list[Obstacle]) -> bool:
        """Whether step ``step`` has a free straight motion, or a free detour through one
        waypoint beyond the rim of a plate (its own first, then any other)."""
        q0, q1 = self.qs[step - 1], self.qs[step]
        if not self.checker.motion_collides(q0, q1):
            return True
        for o in sorted(plates, key=lambda o: o.step != step):
            helper = np.array([0.0, 0.0, 1.0]) if abs(o.normal[2]) < 0.9 else np.array([1.0, 0, 0])
            u1 = np.cross(o.normal, helper)
            u1 /= np.linalg.norm(u1)
            u2 = np.cross(o.normal, u1)
            for u in (u1, -u1, u2, -u2):
                w = o.centre + u * (o.radius + DETOUR_M)
                qw, err = self.bridge.solve_ik(w, q0, tol=2e-3)
                if err > 5e-3:
                    continue
                if not self.checker.motion_collides(q0, qw) and not self.checker.motion_collides(
                        qw, q1):
                    return True
        return False


_CACHE: dict[tuple[SceneConfig, int, int], EpisodeObstacles] = {}


def sample_obstacles(scene: E3Scene, targets: EpisodeTargets,
                     bridge: KinematicBridge | None = None) -> EpisodeObstacles:
    """The plates of ``targets``' episode (memoised per process); none for plain E3."""
    if not scene.obstacle_geom:
        return EpisodeObstacles((), (), 0)
    key = (scene.config, targets.seed, targets.episode)
    hit = _CACHE.get(key)
    if hit is None:
        hit = _sample(scene, targets, bridge or KinematicBridge(scene))
        if len(_CACHE) > 4096:
            _CACHE.clear()
        _CACHE[key] = hit
    return hit


def _sample(scene: E3Scene, targets: EpisodeTargets, bridge: KinematicBridge) -> EpisodeObstacles:
    rng = episode_rng(targets.seed, targets.episode, stream=2)
    placer = _Placer(scene, targets, bridge)
    placed: list[Obstacle] = []
    draws = 0
    for step, _, _ in STEPS:
        if len(placed) == len(scene.obstacle_geom):
            break
        for _ in range(TRIES):
            plate = placer.plate(step, rng)
            if plate is None:
                break
            draws += 1
            if placer.acceptable(plate, placed):
                placed.append(plate)
                break
    return EpisodeObstacles(tuple(placed), tuple(o.step for o in placed), draws)
