"""The E3 scene compiles cleanly, steps, and its targets obey every sampling rule."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from alp3d_core.e3.targets import EpisodeTargets, sample_targets
from alp3d_core.frames import SEG_LABELS
from alp3d_core.robot import Simulator
from alp3d_core.robot.bridge import KinematicBridge
from alp3d_core.robot.meshes import body_collision_meshes, body_visual_meshes
from alp3d_core.robot.scene import LABELS, E3Scene


def test_scene_compiles_and_steps_without_warnings(scene: E3Scene) -> None:
    model = scene.copy_model()
    data = scene.new_data(model)
    data.ctrl[:] = scene.home_ctrl
    mujoco.mj_step(model, data, nstep=500)
    assert all(w.number == 0 for w in data.warning), [w.number for w in data.warning]
    assert np.all(np.isfinite(data.qpos))
    for name in ("wrist", "workspace", "left", "right", "low", "imagined"):
        assert model.camera(name).id >= 0
    assert model.site("tcp").id >= 0
    assert scene.cameras == ("wrist", "workspace", "left", "right", "low")


def test_every_fixed_camera_sees_the_targets_at_home(scene: E3Scene,
                                                    targets: EpisodeTargets) -> None:
    sim = Simulator(scene, targets.positions)
    frames = sim.observe()
    assert set(frames) == set(scene.cameras)
    for cam in ("workspace", "left", "right", "low"):
        seg = frames[cam].segmentation
        assert all((seg == SEG_LABELS[lab]).sum() > 0 for lab in targets.positions), cam
    with pytest.raises(ValueError, match=r"unknown camera 'top'.*'wrist', 'workspace'"):
        sim.observe(["top"])


def test_tcp_offset_is_rigid(scene: E3Scene) -> None:
    data = scene.new_data()
    np.testing.assert_allclose(scene.home_tcp(), data.site("tcp").xpos, atol=1e-12)
    np.testing.assert_allclose(scene.T_cam_tcp[:3, 3] @ scene.T_cam_tcp[:3, 3],
                               (scene.config.tcp_offset_m - 0.07) ** 2, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_targets_obey_sampling_rules(scene: E3Scene, bridge: KinematicBridge, seed: int) -> None:
    cfg = scene.config
    lo, hi = np.array(cfg.target_box_min), np.array(cfg.target_box_max)
    home = scene.home_tcp()
    for episode in range(6):
        t = sample_targets(scene, seed, episode, bridge)
        pos = [t.positions[k] for k in LABELS]
        for p in pos:
            assert np.all(p >= lo) and np.all(p <= hi)
            assert np.linalg.norm(p - home) >= cfg.min_home_distance_m
        for i in range(3):
            for j in range(i + 1, 3):
                assert np.linalg.norm(pos[i] - pos[j]) >= cfg.min_separation_m
        assert max(t.ik_error_m.values()) <= cfg.reach_tolerance_m
        assert min(t.pixels_at_home.values()) >= cfg.min_visible_pixels


def test_targets_depend_only_on_seed_and_episode(scene: E3Scene, bridge: KinematicBridge) -> None:
    a = sample_targets(scene, 7, 3, bridge)
    b = sample_targets(scene, 7, 3, KinematicBridge(scene))
    c = sample_targets(scene, 7, 4, bridge)
    for k in LABELS:
        np.testing.assert_array_equal(a.positions[k], b.positions[k])
    assert any(not np.allclose(a.positions[k], c.positions[k]) for k in LABELS)


def test_recording_meshes_are_the_visual_meshes_in_their_colours(scene: E3Scene) -> None:
    visual = {m.name: m for m in body_visual_meshes(scene)}
    collision = {m.name: m for m in body_collision_meshes(scene)}
    assert set(visual) == set(collision)
    assert 5_000 < sum(len(m.faces) for m in visual.values()) < 15_000
    for name, v in visual.items():
        c = collision[name]
        # The same part in the same (body) frame: the boxes around them agree within 2 cm.
        np.testing.assert_allclose(v.vertices.min(0), c.vertices.min(0), atol=0.02, err_msg=name)
        np.testing.assert_allclose(v.vertices.max(0), c.vertices.max(0), atol=0.02, err_msg=name)
        assert v.vertex_rgb is not None and v.vertex_rgb.shape == (len(v.vertices), 3)
        assert v.faces.min() >= 0 and v.faces.max() < len(v.vertices)
    colours = np.unique(np.concatenate([v.vertex_rgb for v in visual.values()
                                        if v.vertex_rgb is not None]), axis=0)
    assert (colours.min(axis=1) > 220).any() and (colours.max(axis=1) < 80).any()  # white, black
    with pytest.raises(ValueError, match="keep"):
        body_visual_meshes(scene, 0.0)
