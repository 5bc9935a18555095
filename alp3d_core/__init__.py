"""alp3d_core: 3D-Anchored Lookahead Planning for a MuJoCo Franka Panda.

The core imports no visualisation library; ``alp3d_viz`` builds on it, never the reverse.
"""

import os as _os

# Offscreen rendering must pick its GL backend before MuJoCo is imported. Without a display,
# EGL renders on the CPU (Mesa llvmpipe); an explicit MUJOCO_GL always wins.
if "MUJOCO_GL" not in _os.environ and not _os.environ.get("DISPLAY"):
    _os.environ["MUJOCO_GL"] = "egl"

from alp3d_core.agents import oracle_calls_per_action
from alp3d_core.bridge import KinematicBridge
from alp3d_core.config import AgentConfig, MCTSConfig, SamplerConfig, SceneConfig
from alp3d_core.episode import STEPS, EpisodeResult, EpisodeRunner, StepResult, run_episode
from alp3d_core.errors import Alp3dError, AssetError, ConfigError, ConformanceError
from alp3d_core.events import Event, EventSink, ListSink, event_from_dict, stream_hash
from alp3d_core.frames import Frame
from alp3d_core.mcts import Decision, MCTSPlanner
from alp3d_core.presets import PRESETS, preset
from alp3d_core.scene import E3Scene, build_scene
from alp3d_core.scorers import ExactScorer, Goal, HybridScorer, Scorer, SemanticScorer
from alp3d_core.simulator import Simulator
from alp3d_core.targets import sample_targets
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
    "SamplerConfig",
    "SceneConfig",
    "Scorer",
    "SemanticScorer",
    "Simulator",
    "StepResult",
    "WorldModel",
    "build_scene",
    "check_world_model",
    "event_from_dict",
    "oracle_calls_per_action",
    "preset",
    "run_episode",
    "sample_targets",
    "stream_hash",
]
