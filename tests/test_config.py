"""Bad configuration values raise ConfigError naming the field and what is allowed."""

from __future__ import annotations

import pytest

from alp3d_core import AgentConfig, ConfigError, MCTSConfig, SamplerConfig, SceneConfig
from alp3d_core.config import config_from_dict, config_to_dict


@pytest.mark.parametrize(("factory", "field", "needle"), [
    (lambda: SceneConfig(wrist_fovy_deg=-10.0), "wrist_fovy_deg", "> 0"),
    (lambda: SceneConfig(target_box_min=(0.5, 0.0, 0.1), target_box_max=(0.4, 0.1, 0.2)),
     "target_box_max", "empty"),
    (lambda: SamplerConfig(kind="sobol"), "kind", "'joint'"),
    (lambda: SceneConfig(side_cameras=(("wrist", (1, 0, 1), (0, 0, 0)),)), "side_cameras",
     "distinct names"),
    (lambda: SceneConfig(side_cameras=(("top", (1, 0), (0, 0, 0)),)), "side_cameras[top] position",
     "3 finite numbers"),
    (lambda: AgentConfig(candidates=0), "candidates", "'capacity', 'branching' or an integer"),
    (lambda: MCTSConfig(depth=0), "depth", "integer >= 1"),
    (lambda: MCTSConfig(branching=0), "branching", "integer >= 1"),
    (lambda: MCTSConfig(c=-0.1), "c", ">= 0"),
    (lambda: MCTSConfig(budget_sims=0), "budget_sims", "integer >= 1"),
    (lambda: MCTSConfig(budget_seconds=0.0), "budget_seconds", "> 0"),
    (lambda: AgentConfig(variant="alphago"), "variant", "'3d-alp'"),
    (lambda: AgentConfig(scorer="florence"), "scorer", "'exact'"),
    (lambda: AgentConfig(world_model="nerf"), "world_model", "'geometric'"),
    (lambda: AgentConfig(scorer="hybrid"), "scorer", "world_model='mujoco'"),
])
def test_bad_values_name_field_and_choices(factory, field: str, needle: str) -> None:
    with pytest.raises(ConfigError) as info:
        factory()
    assert info.value.field == field
    assert field in str(info.value) and needle in str(info.value)


def test_config_round_trips_through_dict() -> None:
    cfg = AgentConfig(variant="mcts-d1", mcts=MCTSConfig(depth=1, c=0.5),
                      sampler=SamplerConfig(kind="joint", scales=(1.0,)))
    assert config_from_dict(AgentConfig, config_to_dict(cfg)) == cfg


def test_unknown_key_is_refused() -> None:
    with pytest.raises(ConfigError, match="budget"):
        config_from_dict(MCTSConfig, {"budget": 3})
