"""The E3 benchmark: its protocol, the factories that build an agent from a config, the
episode loop, target sampling, the benchmark runner with its statistics and tables, the
paper's Phase 0-1 checks, and the named presets."""

from alp3d_core.e3.benchmark import run_e3, variant_configs
from alp3d_core.e3.episode import EpisodeResult, EpisodeRunner, StepResult, run_episode
from alp3d_core.e3.factories import make_agent, make_scorer, make_world_model
from alp3d_core.e3.presets import PRESETS, preset
from alp3d_core.e3.protocol import STEPS
from alp3d_core.e3.targets import EpisodeTargets, sample_targets

__all__ = ["PRESETS", "STEPS", "EpisodeResult", "EpisodeRunner", "EpisodeTargets", "StepResult",
           "make_agent", "make_scorer", "make_world_model", "preset", "run_e3", "run_episode",
           "sample_targets", "variant_configs"]
