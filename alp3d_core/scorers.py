"""Scorers: ``score(frame, goal) -> [0, 1]``.

* :class:`ExactScorer` is the paper's S_exact (Eq. 3): ``max(0, 1 - d_3D)``, d_3D the distance
  (m) between the frame's TCP and the goal. The paper writes the distance between c2w
  translations; E3 measures reaching at the TCP, which is rigidly tied to the c2w.
* :class:`SemanticScorer` stands in for the paper's VLM term and shares its blindness: it
  measures the 2D overlap of the gripper and the goal target in the rendered segmentation and
  never looks at depth, so a gripper hovering 15 cm above a target, aligned with it, scores as
  high as one touching it.
* :class:`HybridScorer` is the paper's Eq. 1: semantic x ``max(0, 1 - d_3D)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from alp3d_core.errors import ConformanceError
from alp3d_core.frames import SEG_LABELS, Frame, project

__all__ = ["ExactScorer", "Goal", "HybridScorer", "Scorer", "SemanticScorer", "check_scorer"]


@dataclass(frozen=True, slots=True, eq=False)
class Goal:
    """What a step asks the TCP to reach, as the agent knows it.

    ``position`` is the agent's estimate (perceived or remembered), never ground truth.
    ``label`` names the target object ("A", "B", "C") or is None (the midpoint of step 5).
    ``c2w`` is the camera pose the goal was seen from or remembered with, when known.
    """

    position: NDArray[np.float64]  # (3,)
    label: str | None = None
    c2w: NDArray[np.float64] | None = None  # (4, 4)
    latent: NDArray[np.float32] | None = None  # (D,) the goal's latent, for latent scoring


@runtime_checkable
class Scorer(Protocol):
    """Scores how well a (real or imagined) frame achieves a goal, in [0, 1]."""

    def score(self, frame: Frame, goal: Goal) -> float:
        """A score in [0, 1]; higher is better."""
        ...


def _geometric(frame: Frame, goal: Goal) -> float:
    d = frame.tcp - goal.position
    return max(0.0, 1.0 - math.sqrt(float(d @ d)))


class ExactScorer:
    """S_exact (paper Eq. 3): ``max(0, 1 - ||tcp - goal||)``."""

    needs_pixels = False

    def score(self, frame: Frame, goal: Goal) -> float:
        """Geometric score of the frame's TCP against the goal position."""
        return _geometric(frame, goal)

    def score_batch(self, frames: list[Frame], goal: Goal) -> list[float]:
        """Scores of many frames at once."""
        if not frames:
            return []
        tcps = np.stack([f.tcp for f in frames])
        d = np.linalg.norm(tcps - goal.position, axis=1)
        return np.maximum(0.0, 1.0 - d).tolist()


class SemanticScorer:
    """Depth-blind 2D overlap of the gripper's footprint and the goal target.

    The footprint is a disk around the TCP's projection in the image, of radius
    ``footprint_frac`` of the image height: where the fingers close. The score is the share of
    the footprint covered by the goal target's pixels; a target in view but off the footprint
    scores up to 0.5 by how close it is in the image. Without a labelled goal (the midpoint of
    step 5) there is nothing to look for and the score is 0: a flat landscape, as the paper saw
    with Florence-2.
    """

    needs_pixels = True

    def __init__(self, footprint_frac: float = 0.06) -> None:
        self.footprint_frac = footprint_frac

    def score(self, frame: Frame, goal: Goal) -> float:
        """Semantic score in [0, 1] from the frame's segmentation."""
        seg, K = frame.segmentation, frame.intrinsics
        if seg is None or K is None:
            raise ConformanceError("SemanticScorer needs frames with a segmentation and "
                                   "intrinsics; use world_model='mujoco'")
        if goal.label is None or goal.label not in SEG_LABELS:
            return 0.0
        mask = seg == SEG_LABELS[goal.label]
        if not mask.any():
            return 0.0
        h, w = seg.shape
        rows, cols, depth = project(frame.tcp[None, :], K, frame.c2w)
        r0, c0 = float(rows[0]), float(cols[0])
        if not (depth[0] > 0 and np.isfinite(r0)):
            r0, c0 = h / 2 - 0.5, w / 2 - 0.5
        radius = max(1.0, self.footprint_frac * h)
        rr, cc = np.ogrid[:h, :w]
        disk = (rr - r0) ** 2 + (cc - c0) ** 2 <= radius**2
        coverage = float(np.count_nonzero(mask & disk)) / max(1, int(np.count_nonzero(disk)))
        if coverage > 0:
            return 0.5 + 0.5 * coverage
        tr, tc = np.nonzero(mask)
        dist = math.hypot(float(tr.mean()) - r0, float(tc.mean()) - c0)
        return 0.5 * math.exp(-((dist / (0.25 * h)) ** 2))


class HybridScorer:
    """Paper Eq. 1: ``S_semantic * max(0, 1 - d_3D)``; the kinematic term fixes depth blindness."""

    needs_pixels = True

    def __init__(self, semantic: Scorer | None = None) -> None:
        self.semantic = semantic or SemanticScorer()

    def score(self, frame: Frame, goal: Goal) -> float:
        """Semantic score discounted by the 3D distance of TCP and goal."""
        return self.semantic.score(frame, goal) * _geometric(frame, goal)


def check_scorer(scorer: object, frames: list[Frame], goal: Goal) -> None:
    """Check a scorer's contract on frames: a float in [0, 1], the same twice.

    Raises:
        ConformanceError: listing every problem found.
    """
    name = type(scorer).__name__
    if not callable(getattr(scorer, "score", None)):
        raise ConformanceError(f"{name} has no score(frame, goal) method")
    problems = []
    for i, frame in enumerate(frames):
        s = scorer.score(frame, goal)  # type: ignore[attr-defined]
        if not isinstance(s, (float, int)) or not 0.0 <= float(s) <= 1.0:
            problems.append(f"frame {i}: score {s!r} is not a number in [0, 1]")
        elif scorer.score(frame, goal) != s:  # type: ignore[attr-defined]
            problems.append(f"frame {i}: the same frame scored differently twice")
    if problems:
        raise ConformanceError(f"{name} breaks the scorer contract:\n- " + "\n- ".join(problems))
