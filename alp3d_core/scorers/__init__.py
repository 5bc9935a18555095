"""Scorers behind one Protocol, ``score(frame, goal) -> [0, 1]``: the paper's S_exact, the
depth-blind semantic term, their hybrid (Eq. 1), and the latent scorer."""

from alp3d_core.scorers.base import (
    BatchScoring,
    Goal,
    Scorer,
    batch_scorer,
    check_scorer,
    geometric_score,
)
from alp3d_core.scorers.exact import ExactScorer
from alp3d_core.scorers.hybrid import HybridScorer
from alp3d_core.scorers.latent import LatentScorer
from alp3d_core.scorers.semantic import SemanticScorer

__all__ = ["BatchScoring", "ExactScorer", "Goal", "HybridScorer", "LatentScorer", "Scorer",
           "SemanticScorer", "batch_scorer", "check_scorer", "geometric_score"]
