"""World models behind one Protocol, ``render(c2w) -> Frame``: the geometric oracle, the
MuJoCo-rendered model, and (in ``latent/``) the learned latent model."""

from alp3d_core.world_models.base import (
    BatchRendering,
    Belief,
    Closable,
    CountingRenderer,
    Observing,
    SceneGeometry,
    WorldModel,
    batch_renderer,
    check_world_model,
    close_world_model,
    observe,
    place_scene_obstacles,
    render_batch,
    wants_real_rgb,
)
from alp3d_core.world_models.geometric import GeometricOracle
from alp3d_core.world_models.mujoco_render import MuJoCoWorldModel

__all__ = [
    "BatchRendering",
    "Belief",
    "Closable",
    "CountingRenderer",
    "GeometricOracle",
    "MuJoCoWorldModel",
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
