"""Named planner settings: the paper's E3 configuration and the project's defaults.

``paper`` is 3D-ALP as §4.1 describes it: D=2, B=4, c=0.02, F1-F4 on, the paper's Gaussian
joint-delta sampler (with its "stay still" candidate), S_exact on the geometric oracle, and
always 10 physical actions per step (no early stop).

``alp3d`` (the default) keeps the planner (D=2, B=4, c=0.02, F1-F4, persistent tree, S_exact)
and changes what E3.md identified as the bound on success: candidates come from the
``directed`` sampler (damped-least-squares steps toward the believed goal at full and half
scale, plus a Gaussian variation), and a step ends once the agent's own TCP (FK of the measured
q) is within 1 cm of its goal estimate, so it does not wander off a reached goal.
"""

from __future__ import annotations

import dataclasses

from alp3d_core.config import AgentConfig, MCTSConfig, SamplerConfig
from alp3d_core.errors import ConfigError, choices

__all__ = ["PRESETS", "preset"]

PRESETS: dict[str, AgentConfig] = {
    "alp3d": AgentConfig(),
    "paper": AgentConfig(
        mcts=MCTSConfig(depth=2, branching=4, c=0.02),
        sampler=SamplerConfig(kind="joint", sigma_rad=0.1, include_zero_action=True),
        world_model="geometric", scorer="exact", actions_per_step=10, stop_radius_m=0.0),
}


def preset(name: str, variant: str | None = None) -> AgentConfig:
    """The preset ``name``, optionally for another variant."""
    if name not in PRESETS:
        raise ConfigError("preset", "name", name, choices(PRESETS))
    cfg = PRESETS[name]
    return dataclasses.replace(cfg, variant=variant) if variant else cfg
