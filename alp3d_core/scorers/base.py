"""The scorer interface: ``score(frame, goal) -> [0, 1]``, the goal it scores against, and
a conformance check users can run on their own scorers.

A scorer may also offer ``score_batch(frames, goal)`` (:class:`BatchScoring`); the planner
resolves that once (:func:`batch_scorer`) and calls it at every expansion.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from alp3d_core.errors import ConformanceError
from alp3d_core.frames import Frame

__all__ = ["BatchScoring", "Goal", "ScoreBatch", "Scorer", "batch_scorer", "check_scorer",
           "geometric_score"]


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


@runtime_checkable
class BatchScoring(Protocol):
    """A scorer that scores many frames in one call."""

    def score_batch(self, frames: list[Frame], goal: Goal) -> list[float]:
        """Scores of ``frames``, in order."""
        ...


ScoreBatch = Callable[[list[Frame], Goal], list[float]]


def batch_scorer(scorer: Scorer) -> ScoreBatch:
    """The function that scores a list of frames with ``scorer``: its own ``score_batch``
    when it has one, else ``score`` frame by frame."""
    if isinstance(scorer, BatchScoring):
        return scorer.score_batch

    def one_by_one(frames: list[Frame], goal: Goal) -> list[float]:
        return [float(scorer.score(f, goal)) for f in frames]

    return one_by_one


def geometric_score(frame: Frame, goal: Goal) -> float:
    """``max(0, 1 - ||tcp - goal||)``: the kinematic term shared by S_exact and the hybrid."""
    d = frame.tcp - goal.position
    return max(0.0, 1.0 - math.sqrt(float(d @ d)))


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
