"""Building an E3 agent from its config: registries of world models, scorers and agents by
the names configs use, and the factories that assemble them."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from alp3d_core.config import SCORERS, VARIANTS, WORLD_MODELS, AgentConfig
from alp3d_core.errors import ConfigError, choices
from alp3d_core.events import Emitter
from alp3d_core.perception import AnchorMemory
from alp3d_core.planning.agents import Agent, CEMAgent, GreedyAgent, MCTSAgent
from alp3d_core.planning.samplers import make_sampler
from alp3d_core.robot import CollisionChecker, E3Scene, KinematicBridge
from alp3d_core.scorers import ExactScorer, HybridScorer, LatentScorer, Scorer, SemanticScorer
from alp3d_core.world_models import GeometricOracle, MuJoCoWorldModel, WorldModel
from alp3d_core.world_models.latent import load_latent_world_model

__all__ = ["AGENTS", "SCORER_FACTORIES", "WORLD_MODEL_FACTORIES", "make_agent", "make_scorer",
           "make_world_model"]

WORLD_MODEL_FACTORIES: dict[str, Callable[[E3Scene], WorldModel]] = {
    "geometric": lambda scene: GeometricOracle(scene.T_cam_tcp),
    "mujoco": MuJoCoWorldModel,
    "latent": load_latent_world_model,  # the shipped checkpoint; torch is loaded on first use
}
SCORER_FACTORIES: dict[str, Callable[[WorldModel], Scorer]] = {
    "exact": lambda wm: ExactScorer(),
    "semantic": lambda wm: SemanticScorer(),
    "hybrid": lambda wm: HybridScorer(),
    "latent": LatentScorer,  # reads the latent world model it scores for
}
AGENTS: dict[str, type[GreedyAgent | CEMAgent | MCTSAgent]] = {
    "greedy": GreedyAgent,
    "greedy-memory": GreedyAgent,  # the episode loop gives it the anchor memory
    "cem-memory": CEMAgent,
    "mcts-d1": MCTSAgent,  # with D=1
    "3d-alp": MCTSAgent,
}
assert set(WORLD_MODEL_FACTORIES) == set(WORLD_MODELS)
assert set(SCORER_FACTORIES) == set(SCORERS)
assert set(AGENTS) == set(VARIANTS)


def make_world_model(name: str, scene: E3Scene) -> WorldModel:
    """The world model called ``name``."""
    factory = WORLD_MODEL_FACTORIES.get(name)
    if factory is None:
        raise ConfigError("AgentConfig", "world_model", name, choices(WORLD_MODEL_FACTORIES))
    return factory(scene)


def make_scorer(name: str, world_model: WorldModel) -> Scorer:
    """The scorer called ``name``, for ``world_model``."""
    factory = SCORER_FACTORIES.get(name)
    if factory is None:
        raise ConfigError("AgentConfig", "scorer", name, choices(SCORER_FACTORIES))
    return factory(world_model)


def make_agent(config: AgentConfig, *, scene: E3Scene, bridge: KinematicBridge,
               rng: np.random.Generator, emitter: Emitter | None = None,
               world_model: WorldModel | None = None, memory: AnchorMemory | None = None,
               collision: CollisionChecker | None = None) -> tuple[Agent, WorldModel]:
    """The agent of ``config.variant`` with its sampler, world model and scorer; agents with
    memory get ``memory`` (their candidates may return to its anchors). ``collision``
    (E3-O) checks every agent's candidates alike."""
    wm = world_model or make_world_model(config.world_model, scene)
    sampler = make_sampler(config.sampler, bridge, memory if config.uses_memory else None)
    if config.variant == "mcts-d1":
        config = dataclasses.replace(config, mcts=dataclasses.replace(config.mcts, depth=1))
    agent = AGENTS[config.variant](config, bridge=bridge, sampler=sampler, world_model=wm,
                                   scorer=make_scorer(config.scorer, wm), rng=rng,
                                   emitter=emitter, collision=collision)
    return agent, wm
