"""alp3d_core: 3D-Anchored Lookahead Planning for a MuJoCo Franka Panda.

Layers, each importing only those below it: ``config``, ``errors``, ``frames``, ``geometry``
and ``events`` (the vocabulary); ``robot`` (model, scene, simulator, rendering, kinematic
bridge); ``perception``, ``world_models`` and ``scorers``; ``planning`` (tree, selection,
MCTS, agents; no E3); ``e3`` (the benchmark); ``training``. The core imports no
visualisation library; ``alp3d_viz`` builds on it, never the reverse.
"""

import os as _os

# Offscreen rendering must pick its GL backend before MuJoCo is imported. Without a display,
# EGL renders on the CPU (Mesa llvmpipe); an explicit MUJOCO_GL always wins.
if "MUJOCO_GL" not in _os.environ and not _os.environ.get("DISPLAY"):
    _os.environ["MUJOCO_GL"] = "egl"

from alp3d_core.config import AgentConfig, MCTSConfig, SamplerConfig, SceneConfig
from alp3d_core.e3 import (
    PRESETS,
    STEPS,
    EpisodeResult,
    EpisodeRunner,
    StepResult,
    preset,
    run_episode,
    sample_targets,
)
from alp3d_core.errors import Alp3dError, AssetError, ConfigError, ConformanceError
from alp3d_core.events import BaseSink, Event, EventSink, ListSink, event_from_dict, stream_hash
from alp3d_core.frames import Frame
from alp3d_core.planning import Decision, MCTSPlanner, Rule
from alp3d_core.robot import E3Scene, KinematicBridge, Simulator, build_scene
from alp3d_core.scorers import (
    ExactScorer,
    Goal,
    HybridScorer,
    Scorer,
    SemanticScorer,
    check_scorer,
)
from alp3d_core.world_models import (
    GeometricOracle,
    MuJoCoWorldModel,
    WorldModel,
    check_world_model,
)

__all__ = [
    "PRESETS",
    "STEPS",
    "AgentConfig",
    "Alp3dError",
    "AssetError",
    "BaseSink",
    "ConfigError",
    "ConformanceError",
    "Decision",
    "E3Scene",
    "EpisodeResult",
    "EpisodeRunner",
    "Event",
    "EventSink",
    "ExactScorer",
    "Frame",
    "GeometricOracle",
    "Goal",
    "HybridScorer",
    "KinematicBridge",
    "ListSink",
    "MCTSConfig",
    "MCTSPlanner",
    "MuJoCoWorldModel",
    "Rule",
    "SamplerConfig",
    "SceneConfig",
    "Scorer",
    "SemanticScorer",
    "Simulator",
    "StepResult",
    "WorldModel",
    "build_scene",
    "check_scorer",
    "check_world_model",
    "event_from_dict",
    "preset",
    "run_episode",
    "sample_targets",
    "stream_hash",
]
