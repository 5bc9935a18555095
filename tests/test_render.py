"""Rendering: a frame depends on the state it shows alone; the light visual meshes change
no physics and look like the visual ones; RGB drawn on the RGB thread equals RGB drawn here."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from alp3d_core.config import SceneConfig
from alp3d_core.e3.targets import EpisodeTargets
from alp3d_core.errors import Alp3dError
from alp3d_core.robot import Simulator
from alp3d_core.robot.bridge import KinematicBridge
from alp3d_core.robot.lite import LITE_GROUP, VISUAL_GROUP, decimate, decimated
from alp3d_core.robot.render import FrameRenderer, renderer_for, scene_option
from alp3d_core.robot.scene import E3Scene, _build_spec


def _pose(scene: E3Scene, bridge: KinematicBridge, rng: np.random.Generator,
          model: mujoco.MjModel, data: mujoco.MjData) -> None:
    data.qpos[scene.qpos_adr] = bridge.clip(scene.home_q + rng.normal(0.0, 0.3, 7))
    mujoco.mj_forward(model, data)


def test_a_frame_does_not_depend_on_what_the_renderer_drew_before(
        scene: E3Scene, bridge: KinematicBridge) -> None:
    model = scene.copy_model()
    data = scene.new_data(model)
    busy, fresh = FrameRenderer(scene), FrameRenderer(scene)
    geometry = scene_option(robot="collision")
    rng = np.random.default_rng(3)
    for _ in range(8):
        # Another camera, size and look drawn just before, in the same context: the floor's
        # placement once followed that previous camera and moved depth by an ulp.
        _pose(scene, bridge, rng, model, data)
        busy.render(model, data, scene.workspace_cam, scene_option(robot="lite"),
                    hw=scene.config.real_hw, rgb=True, depth=True)
        _pose(scene, bridge, rng, model, data)
        got = busy.render(model, data, scene.wrist_cam, geometry, hw=scene.config.wrist_hw,
                          rgb=True, depth=True, segmentation=True)
        want = FrameRenderer.render(fresh, model, data, scene.wrist_cam, geometry,
                                    hw=scene.config.wrist_hw, rgb=True, depth=True,
                                    segmentation=True)
        for a, b in zip(got, want, strict=True):
            np.testing.assert_array_equal(a, b)
    with pytest.raises(Alp3dError, match="exceeds the offscreen buffer"):
        busy.render(model, data, scene.wrist_cam, geometry, hw=(10_000, 10), depth=True)


def test_light_visual_meshes_change_no_physics_and_keep_the_look(
        scene: E3Scene, targets: EpisodeTargets) -> None:
    plain = _build_spec(SceneConfig()).compile()  # the same scene without the light copies
    m = scene.model
    for name in ("body_mass", "body_inertia", "body_ipos", "body_iquat"):
        np.testing.assert_array_equal(getattr(m, name), getattr(plain, name), err_msg=name)
    lite = [g for g in range(m.ngeom) if m.geom_group[g] == LITE_GROUP]
    visual = [g for g in range(m.ngeom) if m.geom_group[g] == VISUAL_GROUP]
    assert len(lite) == len(visual) > 0
    assert all(m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0 for g in lite)

    def triangles(geoms: list[int]) -> int:
        return int(sum(m.mesh_facenum[m.geom_dataid[g]] for g in geoms))

    assert triangles(lite) < triangles(visual) / 5
    d0, d1 = mujoco.MjData(plain), mujoco.MjData(m)
    for mm, dd in ((plain, d0), (m, d1)):
        mujoco.mj_resetDataKeyframe(mm, dd, 0)
        dd.ctrl[:] = mm.key_ctrl[0]
        dd.ctrl[0] += 0.4
        mujoco.mj_step(mm, dd, nstep=300)
    np.testing.assert_array_equal(d0.qpos, d1.qpos)

    sim = Simulator(scene, targets.positions)
    for cam in ("workspace", "wrist"):
        full = sim.observe([cam], rgb=True, look="visual")[cam].rgb
        light = sim.observe([cam], rgb=True, look="lite")[cam].rgb
        robot = sim.observe([cam], rgb=True, look=None)[cam].rgb
        assert full is not None and light is not None and robot is not None
        diff = np.abs(full.astype(int) - light.astype(int)).max(axis=2)
        changed = np.abs(full.astype(int) - robot.astype(int)).max(axis=2) > 0
        if changed.any():  # where the arm is drawn, the two looks mostly agree
            assert np.mean(diff[changed] > 40) < 0.05, cam
        assert np.mean(diff > 40) < 0.01, cam


def test_rgb_from_the_rgb_thread_equals_rgb_drawn_here(scene: E3Scene,
                                                      targets: EpisodeTargets,
                                                      bridge: KinematicBridge) -> None:
    sim = Simulator(scene, targets.positions)
    sim.set_q(bridge.clip(scene.home_q + 0.2))
    frames = sim.observe(rgb=["wrist", "workspace"], look="lite")
    assert frames["left"].rgb is None and frames["wrist"].rgb is not None
    here = renderer_for(scene)
    for cam in ("wrist", "workspace"):
        hw = scene.config.wrist_hw if cam == "wrist" else scene.config.real_hw
        rgb = here.render(sim.model, sim.data, scene.camera_id(cam),
                          scene_option(robot="lite"), hw=hw, rgb=True)[0]
        np.testing.assert_array_equal(frames[cam].rgb, rgb)
    with pytest.raises(ValueError, match=r"RGB asked of cameras \['top'\]"):
        sim.observe(["wrist"], rgb=["top"])
    with pytest.raises(ValueError, match="unknown robot look 'shiny'"):
        sim.observe(["wrist"], rgb=True, look="shiny")


def test_a_decimated_mesh_is_made_once_and_cannot_be_changed(scene: E3Scene) -> None:
    m = scene.model
    g = next(g for g in range(m.ngeom) if m.geom_group[g] == LITE_GROUP
             and m.mesh_facenum[m.geom_dataid[g]] > 1000)
    mid = m.geom_dataid[g]
    v = m.mesh_vert[m.mesh_vertadr[mid]:m.mesh_vertadr[mid] + m.mesh_vertnum[mid]]
    f = m.mesh_face[m.mesh_faceadr[mid]:m.mesh_faceadr[mid] + m.mesh_facenum[mid]]
    first = decimated(v, f, 0.3)
    again = decimated(v.copy(), f.copy(), 0.3)
    assert again[0] is first[0] and again[1] is first[1]  # the same mesh: made once
    assert decimated(v, f, 0.5)[1] is not first[1]  # another fraction is another mesh
    fresh = decimate(v, f, 0.3)
    np.testing.assert_array_equal(first[0], fresh[0])
    np.testing.assert_array_equal(first[1], fresh[1])
    assert len(first[1]) < 0.4 * len(f)
    with pytest.raises(ValueError, match="read-only"):
        first[0][0, 0] = 1.0
