"""What the agent knows of the world: targets found in real frames, and the anchor memory
that keeps them in the world frame through occlusion."""

from alp3d_core.perception.detect import Percept, perceive
from alp3d_core.perception.memory import AnchorMemory, StepAnchor, TargetAnchor

__all__ = ["AnchorMemory", "Percept", "StepAnchor", "TargetAnchor", "perceive"]
