"""The world-model interface: ``render(c2w) -> Frame``, and a conformance check for it.

The paper's architectural promise (§5): any world model implementing ``render(c2w) -> frame``
can be substituted without changing the planning engine. Optional capabilities are declared
here as Protocols, each checked once where a world model is taken into use:

* :class:`BatchRendering`: ``render_batch(c2ws)`` for (N, 4, 4) poses at once;
* :class:`Observing`: ``observe(real_frames, belief)`` absorbs the real frames after each
  physical action and the agent's current belief about the scene (target label -> estimated
  world position), and ``wants_real_rgb`` says whether it needs the real RGB pixels (a model
  that re-anchors on them predicts anew after every action). World models never see the
  simulator's ground truth;
* :class:`Closable`: ``close()`` releases what the model holds (a renderer, a device);
* :class:`SceneGeometry`: ``place_obstacles(obstacles)`` draws E3-O's plates, the static
  scene geometry every agent is given alike.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from alp3d_core.errors import ConformanceError
from alp3d_core.frames import SEG_LABELS, Frame

__all__ = [
    "BatchRendering",
    "Belief",
    "Closable",
    "CountingRenderer",
    "Observing",
    "SceneGeometry",
    "WorldModel",
    "batch_renderer",
    "check_world_model",
    "close_world_model",
    "observe",
    "place_scene_obstacles",
    "render_batch",
    "wants_real_rgb",
]

Belief = Mapping[str, NDArray[np.float64]]
RenderBatch = Callable[[NDArray[np.float64]], list[Frame]]


@runtime_checkable
class WorldModel(Protocol):
    """Anything that predicts the wrist camera's frame at a queried camera pose."""

    def render(self, c2w: NDArray[np.float64]) -> Frame:
        """The frame seen from camera pose ``c2w`` (4, 4), camera-to-world, OpenGL axes."""
        ...


@runtime_checkable
class BatchRendering(Protocol):
    """A world model that renders many poses in one call."""

    def render_batch(self, c2ws: NDArray[np.float64]) -> list[Frame]:
        """Frames for (N, 4, 4) poses, in order."""
        ...


@runtime_checkable
class Observing(Protocol):
    """A world model that learns from the real frames after every physical action."""

    wants_real_rgb: bool  # it needs the real RGB pixels, and predicts anew after each action

    def observe(self, real_frames: Mapping[str, Frame], belief: Belief) -> None:
        """Absorb the real frames (camera name -> Frame) and the agent's belief."""
        ...


@runtime_checkable
class Closable(Protocol):
    """A world model that holds something to release at the end of an episode."""

    def close(self) -> None:
        """Release it."""
        ...


@runtime_checkable
class SceneGeometry(Protocol):
    """A world model that draws known static scene geometry (E3-O's plates)."""

    def place_obstacles(self, obstacles: tuple[Any, ...]) -> None:
        """Draw these :class:`~alp3d_core.robot.obstacles.Obstacle` plates from now on."""
        ...


def place_scene_obstacles(world_model: WorldModel, obstacles: tuple[Any, ...]) -> None:
    """Give a :class:`SceneGeometry` world model the episode's plates; nothing for others
    (a model that predicts only the TCP, like the geometric oracle, has nothing to draw)."""
    if obstacles and isinstance(world_model, SceneGeometry):
        world_model.place_obstacles(obstacles)


def batch_renderer(world_model: WorldModel) -> RenderBatch:
    """The function that renders (N, 4, 4) poses with ``world_model``: its own
    ``render_batch`` when it has one, else ``render`` pose by pose. Resolve it once and keep
    it; the planner calls it at every expansion."""
    if isinstance(world_model, BatchRendering):
        return world_model.render_batch

    def one_by_one(c2ws: NDArray[np.float64]) -> list[Frame]:
        return [world_model.render(c) for c in c2ws]

    return one_by_one


class CountingRenderer:
    """A batch renderer that counts the frames it was asked for: the world-model calls an
    agent makes, which is how E3 compares planners at matched compute."""

    def __init__(self, render: RenderBatch) -> None:
        self._render = render
        self.calls = 0

    def __call__(self, c2ws: NDArray[np.float64]) -> list[Frame]:
        self.calls += len(c2ws)
        return self._render(c2ws)


def render_batch(world_model: WorldModel, c2ws: NDArray[np.float64]) -> list[Frame]:
    """Frames for (N, 4, 4) poses (see :func:`batch_renderer`)."""
    return list(batch_renderer(world_model)(c2ws))


def wants_real_rgb(world_model: WorldModel) -> bool:
    """Whether the world model needs the real RGB frames (an :class:`Observing` model that
    says so)."""
    return isinstance(world_model, Observing) and bool(world_model.wants_real_rgb)


def observe(world_model: WorldModel, real_frames: Mapping[str, Frame], belief: Belief) -> None:
    """Hand the real frames and the agent's belief to an :class:`Observing` world model."""
    if isinstance(world_model, Observing):
        world_model.observe(real_frames, belief)


def close_world_model(world_model: WorldModel) -> None:
    """Close a :class:`Closable` world model; nothing for others."""
    if isinstance(world_model, Closable):
        world_model.close()


def _problems(frame: object, c2w: NDArray[np.float64]) -> list[str]:
    if not isinstance(frame, Frame):
        return [f"render() returned {type(frame).__name__}, expected alp3d_core.Frame"]
    out = []
    if not (isinstance(frame.c2w, np.ndarray) and frame.c2w.shape == (4, 4)):
        out.append("frame.c2w must be a (4, 4) array")
    elif not np.allclose(frame.c2w, c2w, atol=1e-9):
        out.append("frame.c2w differs from the queried c2w")
    if not (isinstance(frame.tcp, np.ndarray) and frame.tcp.shape == (3,)
            and np.all(np.isfinite(frame.tcp))):
        out.append("frame.tcp must be a finite (3,) array")
    hw = frame.hw
    if frame.rgb is not None and (frame.rgb.dtype != np.uint8 or frame.rgb.ndim != 3
                                  or frame.rgb.shape[2] != 3):
        out.append(f"frame.rgb must be (H, W, 3) uint8, got {frame.rgb.shape} {frame.rgb.dtype}")
    if frame.depth is not None:
        d = frame.depth
        if d.dtype != np.float32 or d.ndim != 2:
            out.append(f"frame.depth must be (H, W) float32, got {d.shape} {d.dtype}")
        elif not np.all(np.isfinite(d)) or np.any(d < 0):
            out.append("frame.depth must be finite metres >= 0 (0 where nothing was hit)")
    if frame.segmentation is not None:
        s = frame.segmentation
        if s.dtype != np.int16 or s.ndim != 2:
            out.append(f"frame.segmentation must be (H, W) int16, got {s.shape} {s.dtype}")
        elif not np.isin(s, list(SEG_LABELS.values())).all():
            out.append(f"frame.segmentation holds labels outside {sorted(SEG_LABELS.values())}")
    for arr in (frame.rgb, frame.depth, frame.segmentation):
        if arr is not None and hw is not None and arr.shape[:2] != hw:
            out.append("rgb, depth and segmentation must share one (H, W)")
            break
    if hw is not None and (frame.intrinsics is None or frame.intrinsics.shape != (3, 3)):
        out.append("a frame with pixels needs (3, 3) intrinsics")
    if frame.latent is not None and (frame.latent.ndim != 1 or frame.latent.dtype != np.float32):
        out.append("frame.latent must be (D,) float32")
    return out


def _frames_equal(a: Frame, b: Frame) -> bool:
    for name in ("c2w", "tcp", "rgb", "depth", "segmentation", "latent"):
        x, y = getattr(a, name), getattr(b, name)
        if (x is None) != (y is None):
            return False
        if x is not None and not np.allclose(x, y, atol=1e-6):
            return False
    return True


def check_world_model(world_model: object, poses: Sequence[NDArray[np.float64]]) -> None:
    """Check a world model against the frame contract on these camera poses (each (4, 4)).

    Checks: it has ``render``; every frame obeys the contract of ``alp3d_core.frames``; the same
    pose gives the same frame twice (planning must be deterministic); ``render_batch``, when
    present, agrees with ``render``.

    Raises:
        ConformanceError: listing every problem found.
    """
    name = type(world_model).__name__
    if not callable(getattr(world_model, "render", None)):
        raise ConformanceError(f"{name} has no render(c2w) method")
    wm: WorldModel = world_model  # type: ignore[assignment]
    problems: list[str] = []
    frames = []
    for i, c2w in enumerate(poses):
        try:
            frame = wm.render(np.asarray(c2w, dtype=np.float64))
        except Exception as exc:
            problems.append(f"pose {i}: render raised {type(exc).__name__}: {exc}")
            continue
        problems += [f"pose {i}: {p}" for p in _problems(frame, c2w)]
        frames.append(frame)
        if isinstance(frame, Frame):
            again = wm.render(np.asarray(c2w, dtype=np.float64))
            if isinstance(again, Frame) and not _frames_equal(frame, again):
                problems.append(f"pose {i}: rendering the same pose twice gave different frames")
    if getattr(world_model, "render_batch", None) is not None and frames and not problems:
        batch = render_batch(wm, np.stack([np.asarray(p, dtype=np.float64) for p in poses]))
        if len(batch) != len(frames) or not all(_frames_equal(a, b) for a, b in zip(batch, frames)):
            problems.append("render_batch(c2ws) disagrees with render(c2w) pose by pose")
    if problems:
        raise ConformanceError(f"{name} breaks the world-model contract:\n- "
                               + "\n- ".join(problems))
