"""The learned latent world model (the paper's Phase 2): the model, and its checkpoint."""

from alp3d_core.world_models.latent.checkpoint import (
    CHECKPOINT,
    load_checkpoint,
    load_latent_world_model,
    save_checkpoint,
)
from alp3d_core.world_models.latent.model import (
    LatentConfig,
    LatentWorldModel,
    RealLatent,
    blend,
    cosine,
)

__all__ = ["CHECKPOINT", "LatentConfig", "LatentWorldModel", "RealLatent", "blend", "cosine",
           "load_checkpoint", "load_latent_world_model", "save_checkpoint"]
