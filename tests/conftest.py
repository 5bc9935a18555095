"""Shared fixtures. Rendering is offscreen (EGL on the CPU); rerun writes into a temp home."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from alp3d_core.e3.targets import EpisodeTargets, sample_targets
from alp3d_core.robot.bridge import KinematicBridge
from alp3d_core.robot.scene import E3Scene, build_scene


@pytest.fixture(scope="session")
def scene() -> E3Scene:
    return build_scene()


@pytest.fixture(scope="session")
def bridge(scene: E3Scene) -> KinematicBridge:
    return KinematicBridge(scene)


@pytest.fixture(scope="session")
def targets(scene: E3Scene, bridge: KinematicBridge) -> EpisodeTargets:
    return sample_targets(scene, 0, 0, bridge)


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
