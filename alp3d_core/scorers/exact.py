"""S_exact, the paper's Eq. 3: ``max(0, 1 - d_3D)``, d_3D the distance (m) between the frame's
TCP and the goal. The paper writes the distance between c2w translations; E3 measures
reaching at the TCP, which is rigidly tied to the c2w."""

from __future__ import annotations

import numpy as np

from alp3d_core.frames import Frame
from alp3d_core.scorers.base import Goal, geometric_score

__all__ = ["ExactScorer"]


class ExactScorer:
    """S_exact (paper Eq. 3): ``max(0, 1 - ||tcp - goal||)``."""

    needs_pixels = False

    def score(self, frame: Frame, goal: Goal) -> float:
        """Geometric score of the frame's TCP against the goal position."""
        return geometric_score(frame, goal)

    def score_batch(self, frames: list[Frame], goal: Goal) -> list[float]:
        """Scores of many frames at once."""
        if not frames:
            return []
        tcps = np.stack([f.tcp for f in frames])
        d = np.linalg.norm(tcps - goal.position, axis=1)
        return np.maximum(0.0, 1.0 - d).tolist()
