"""Sampling targets A, B, C for one E3 episode (E3.md, "Scene").

Positions depend only on (seed, episode): every variant faces the same episodes. Each draw is
uniform in the target box; a draw is kept only if it is at least ``min_separation_m`` from the
targets kept so far and ``min_home_distance_m`` from the home TCP, reachable (inverse kinematics
from home puts the TCP within ``reach_tolerance_m``), and all three together are visible to the
workspace camera with the robot at home (at least ``min_visible_pixels`` each).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from alp3d_core.config import SceneConfig
from alp3d_core.errors import Alp3dError
from alp3d_core.frames import SEG_LABELS
from alp3d_core.robot import LABELS, E3Scene, KinematicBridge, Simulator

__all__ = ["EpisodeTargets", "episode_rng", "sample_targets"]


@dataclass(frozen=True, slots=True)
class EpisodeTargets:
    """Targets of one episode and the evidence that they obey the sampling rules."""

    seed: int
    episode: int
    positions: dict[str, NDArray[np.float64]]  # label -> (3,)
    ik_error_m: dict[str, float]  # label -> TCP error of the reachability check
    pixels_at_home: dict[str, int]  # label -> segmented pixels in the workspace camera
    draws: int  # candidate positions drawn, rejected ones included


def episode_rng(seed: int, episode: int, stream: int = 0) -> np.random.Generator:
    """The generator of (seed, episode); ``stream`` separates independent uses."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(episode), int(stream)]))


# Both caches are keyed by the scene's config, a value: equal configs compile equal scenes.
# One visibility simulator (and GL context) per scene config and process: a context costs ~0.4 s.
_CHECKERS: dict[SceneConfig, Simulator] = {}


def _visible_pixels(scene: E3Scene, positions: dict[str, NDArray[np.float64]]) -> dict[str, int]:
    """Segmented pixels of each target in the workspace camera, robot at home."""
    sim = _CHECKERS.get(scene.config)
    if sim is None:
        sim = Simulator(scene, positions)
        _CHECKERS[scene.config] = sim
    sim.place_targets(positions)
    seg = sim.observe(["workspace"])["workspace"].segmentation
    assert seg is not None
    return {lab: int(np.count_nonzero(seg == SEG_LABELS[lab])) for lab in LABELS}


_CACHE: dict[tuple[SceneConfig, int, int], EpisodeTargets] = {}


def sample_targets(scene: E3Scene, seed: int, episode: int,
                   bridge: KinematicBridge | None = None) -> EpisodeTargets:
    """Draw the targets of episode ``episode`` under ``seed`` (memoised per process: every
    variant of a benchmark faces the same episodes)."""
    key = (scene.config, int(seed), int(episode))
    hit = _CACHE.get(key)
    if hit is None:
        hit = _sample_targets(scene, seed, episode, bridge)
        if len(_CACHE) > 4096:
            _CACHE.clear()
        _CACHE[key] = hit
    return hit


def _sample_targets(scene: E3Scene, seed: int, episode: int,
                    bridge: KinematicBridge | None) -> EpisodeTargets:
    cfg = scene.config
    bridge = bridge or KinematicBridge(scene)
    rng = episode_rng(seed, episode, stream=0)
    lo, hi = np.array(cfg.target_box_min), np.array(cfg.target_box_max)
    home_tcp = scene.home_tcp()
    draws = 0
    for _attempt in range(cfg.max_sampling_tries):
        kept: dict[str, NDArray[np.float64]] = {}
        errors: dict[str, float] = {}
        while len(kept) < len(LABELS) and draws < cfg.max_sampling_tries:
            draws += 1
            p = rng.uniform(lo, hi)
            if np.linalg.norm(p - home_tcp) < cfg.min_home_distance_m:
                continue
            if any(np.linalg.norm(p - k) < cfg.min_separation_m for k in kept.values()):
                continue
            _, err = bridge.solve_ik(p, scene.home_q, tol=cfg.reach_tolerance_m)
            if err > cfg.reach_tolerance_m:
                continue
            label = LABELS[len(kept)]
            kept[label] = p
            errors[label] = err
        if len(kept) < len(LABELS):
            break
        pixels = _visible_pixels(scene, kept)
        if all(n >= cfg.min_visible_pixels for n in pixels.values()):
            return EpisodeTargets(int(seed), int(episode), kept, errors, pixels, draws)
    raise Alp3dError(
        f"no valid targets for seed={seed}, episode={episode} after {draws} draws: the target "
        "box, separation, reachability and visibility rules cannot all be met; widen "
        "SceneConfig.target_box_* or lower min_separation_m / min_visible_pixels")
