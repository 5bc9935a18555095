"""The paper's hybrid scorer (Eq. 1): semantic x ``max(0, 1 - d_3D)``."""

from __future__ import annotations

from alp3d_core.frames import Frame
from alp3d_core.scorers.base import Goal, Scorer, geometric_score
from alp3d_core.scorers.semantic import SemanticScorer

__all__ = ["HybridScorer"]


class HybridScorer:
    """Paper Eq. 1: ``S_semantic * max(0, 1 - d_3D)``; the kinematic term fixes depth blindness."""

    needs_pixels = True

    def __init__(self, semantic: Scorer | None = None) -> None:
        self.semantic = semantic or SemanticScorer()

    def score(self, frame: Frame, goal: Goal) -> float:
        """Semantic score discounted by the 3D distance of TCP and goal."""
        return self.semantic.score(frame, goal) * geometric_score(frame, goal)
