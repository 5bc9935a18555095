"""The latent scorer: a node's latent similarity to the goal, for the learned world model."""

from __future__ import annotations

from typing import Any

import numpy as np

from alp3d_core.errors import Alp3dError, ConfigError
from alp3d_core.frames import Frame
from alp3d_core.world_models.latent.model import LatentWorldModel

__all__ = ["LatentScorer"]


class LatentScorer:
    """``(1 + cos(z_node, z_goal)) / 2``: latent similarity to the goal, in [0, 1].

    The goal latent of a node is predicted at the node's own camera orientation moved so that
    its TCP sits at the goal: the two latents then differ by where the camera is, not by
    where it looks, so their similarity measures the distance to the goal in latent space.
    """

    needs_pixels = False

    def __init__(self, world_model: Any) -> None:
        if not isinstance(world_model, LatentWorldModel):
            raise ConfigError("AgentConfig", "scorer", "latent",
                              "used with world_model='latent'")
        self.world_model = world_model

    def score(self, frame: Frame, goal: Any) -> float:
        """Similarity of the frame's latent to the goal's."""
        return self.score_batch([frame], goal)[0]

    def score_batch(self, frames: list[Frame], goal: Any) -> list[float]:
        """Similarities of many frames at once."""
        if any(f.latent is None for f in frames):
            raise Alp3dError("LatentScorer needs frames with a latent (world_model='latent')")
        z = np.stack([f.latent for f in frames])  # type: ignore[misc]
        c2w = np.stack([f.c2w for f in frames])
        tcp = np.stack([f.tcp for f in frames])
        return self.world_model.goal_similarity(z, c2w, tcp, goal.position).tolist()
