"""alp3d_core: 3D-Anchored Lookahead Planning for a MuJoCo Franka Panda.

The core imports no visualisation library; ``alp3d_viz`` builds on it, never the reverse.
"""

import os as _os

# Offscreen rendering must pick its GL backend before MuJoCo is imported. Without a display,
# EGL renders on the CPU (Mesa llvmpipe); an explicit MUJOCO_GL always wins.
if "MUJOCO_GL" not in _os.environ and not _os.environ.get("DISPLAY"):
    _os.environ["MUJOCO_GL"] = "egl"

from alp3d_core.bridge import KinematicBridge
from alp3d_core.config import AgentConfig, MCTSConfig, SamplerConfig, SceneConfig
from alp3d_core.errors import Alp3dError, AssetError, ConfigError, ConformanceError
from alp3d_core.frames import Frame
from alp3d_core.scene import E3Scene, build_scene
from alp3d_core.simulator import Simulator
from alp3d_core.targets import sample_targets

__all__ = [
    "AgentConfig",
    "Alp3dError",
    "AssetError",
    "ConfigError",
    "ConformanceError",
    "E3Scene",
    "Frame",
    "KinematicBridge",
    "MCTSConfig",
    "SamplerConfig",
    "SceneConfig",
    "Simulator",
    "build_scene",
    "sample_targets",
]
