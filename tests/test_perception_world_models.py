"""Perception from real frames, the world models' frame contract and their conformance check."""

from __future__ import annotations

import numpy as np
import pytest

from alp3d_core import ConformanceError, Frame
from alp3d_core.e3.targets import EpisodeTargets
from alp3d_core.frames import SEG_LABELS
from alp3d_core.perception.detect import perceive
from alp3d_core.robot.bridge import KinematicBridge
from alp3d_core.robot.scene import E3Scene
from alp3d_core.robot.simulator import Simulator
from alp3d_core.world_models import GeometricOracle, MuJoCoWorldModel, check_world_model


def _perceive(sim: Simulator, scene: E3Scene):
    return perceive(sim.observe().values(), min_pixels=scene.config.min_visible_pixels,
                    radius=scene.config.target_radius_m)


def test_perception_within_a_centimetre(scene: E3Scene, targets: EpisodeTargets,
                                        bridge: KinematicBridge) -> None:
    sim = Simulator(scene, targets.positions)
    seen = _perceive(sim, scene)
    assert set(seen) == {"A", "B", "C"}
    for label, p in seen.items():
        assert np.linalg.norm(p.position - targets.positions[label]) < 0.01
    # Close up, through the wrist camera as well.
    q, _ = bridge.solve_ik(targets.positions["A"] + np.array([0, 0, 0.08]), scene.home_q)
    sim.set_q(q)
    close = _perceive(sim, scene)
    assert "wrist" in close["A"].cameras
    assert np.linalg.norm(close["A"].position - targets.positions["A"]) < 0.01


def test_occluded_targets_are_absent(scene: E3Scene, targets: EpisodeTargets) -> None:
    sim = Simulator(scene, targets.positions)
    sim.occlude(["A", "B"])
    frames = sim.observe()
    for f in frames.values():
        assert f.segmentation is not None
        assert not np.isin(f.segmentation, [SEG_LABELS["A"], SEG_LABELS["B"]]).any()
    assert set(_perceive(sim, scene)) == {"C"}


def test_mujoco_world_model_equals_real_camera(scene: E3Scene, targets: EpisodeTargets,
                                               bridge: KinematicBridge,
                                               rng: np.random.Generator) -> None:
    sim = Simulator(scene, targets.positions)
    wm = MuJoCoWorldModel(scene, hw=scene.config.wrist_hw)
    wm.set_belief(targets.positions)
    compared = 0
    for _ in range(12):
        q = bridge.clip(scene.home_q + rng.normal(0.0, 0.3, 7))
        sim.set_q(q)
        real = sim.observe(["wrist"], rgb=True, look="collision")["wrist"]
        assert real.segmentation is not None
        if (real.segmentation == SEG_LABELS["robot"]).any():
            continue  # the arm itself in view: the world model does not imagine the arm
        imagined = wm.render(bridge.c2w(q))
        np.testing.assert_array_equal(imagined.segmentation, real.segmentation)
        np.testing.assert_array_equal(imagined.depth, real.depth)
        # Geometry (depth, segmentation) is exact. Shading of the lit spheres differs by a few
        # intensity levels in some pixels: the real scene holds the arm's lights and geoms
        # outside the view, which changes the renderer's lighting pass slightly.
        diff = np.abs(imagined.rgb.astype(int) - real.rgb.astype(int))
        assert diff.mean() < 0.5 and np.count_nonzero(diff.max(axis=2)) < 0.05 * diff[..., 0].size
        compared += 1
    assert compared >= 6


def test_world_model_never_sees_unknown_targets(scene: E3Scene, targets: EpisodeTargets,
                                                bridge: KinematicBridge) -> None:
    wm = MuJoCoWorldModel(scene)
    wm.set_belief({"C": targets.positions["C"]})
    frame = wm.render(bridge.c2w(scene.home_q))
    assert frame.segmentation is not None
    assert not np.isin(frame.segmentation, [SEG_LABELS["A"], SEG_LABELS["B"]]).any()


def test_conformance_accepts_the_shipped_world_models(scene: E3Scene,
                                                      bridge: KinematicBridge) -> None:
    poses = [bridge.c2w(scene.home_q), bridge.c2w(scene.home_q + 0.2)]
    check_world_model(GeometricOracle(scene.T_cam_tcp), poses)
    check_world_model(MuJoCoWorldModel(scene), poses)


class _Broken:
    """Returns a frame at the wrong pose, with a float64 depth map."""

    def render(self, c2w: np.ndarray) -> Frame:
        wrong = c2w.copy()
        wrong[0, 3] += 0.1
        return Frame(c2w=wrong, tcp=np.zeros(3), depth=np.zeros((4, 4)))


def test_conformance_rejects_broken_world_model(scene: E3Scene, bridge: KinematicBridge) -> None:
    with pytest.raises(ConformanceError) as info:
        check_world_model(_Broken(), [bridge.c2w(scene.home_q)])
    msg = str(info.value)
    assert "_Broken" in msg and "differs from the queried c2w" in msg
    assert "float32" in msg and "intrinsics" in msg
    with pytest.raises(ConformanceError, match="no render"):
        check_world_model(object(), [])
