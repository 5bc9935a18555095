"""World models behind one Protocol, ``render(c2w) -> Frame``."""

from alp3d_core.world_models.base import (
    Belief,
    WorldModel,
    check_world_model,
    observe,
    render_batch,
)
from alp3d_core.world_models.geometric import GeometricOracle
from alp3d_core.world_models.mujoco_render import MuJoCoWorldModel

__all__ = [
    "Belief",
    "GeometricOracle",
    "MuJoCoWorldModel",
    "WorldModel",
    "check_world_model",
    "observe",
    "render_batch",
]
