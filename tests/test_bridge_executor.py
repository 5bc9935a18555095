"""The bridge's FK matches MuJoCo's camera, and the executor reaches its command."""

from __future__ import annotations

import numpy as np

from alp3d_core.e3.targets import EpisodeTargets
from alp3d_core.geometry import so3_angle_deg
from alp3d_core.robot.bridge import KinematicBridge
from alp3d_core.robot.scene import E3Scene
from alp3d_core.robot.simulator import Simulator


def test_fk_matches_mujoco_camera_pose(scene: E3Scene, bridge: KinematicBridge,
                                       targets: EpisodeTargets, rng: np.random.Generator) -> None:
    sim = Simulator(scene, targets.positions)
    for _ in range(50):
        q = rng.uniform(scene.q_low, scene.q_high)
        sim.set_q(q)
        truth = sim.camera_c2w("wrist")
        c2w, tcp = bridge.c2w_tcp(q)
        assert so3_angle_deg(truth[:3, :3], c2w[:3, :3]) < 1e-3
        np.testing.assert_allclose(c2w[:3, 3], truth[:3, 3], atol=1e-9)
        np.testing.assert_allclose(tcp, sim.tcp(), atol=1e-9)
        np.testing.assert_allclose(bridge.tcp_from_c2w(c2w), tcp, atol=1e-12)


def test_jacobian_matches_finite_differences(bridge: KinematicBridge, scene: E3Scene) -> None:
    q = scene.home_q + 0.1
    tcp, J = bridge.tcp_jacobian(q)
    eps = 1e-6
    for j in range(7):
        dq = np.zeros(7)
        dq[j] = eps
        np.testing.assert_allclose((bridge.tcp(q + dq) - tcp) / eps, J[:, j], atol=1e-5)


def test_executor_reaches_commanded_configuration(scene: E3Scene, targets: EpisodeTargets,
                                                  bridge: KinematicBridge) -> None:
    sim = Simulator(scene, targets.positions)
    dq = np.array([0.2, -0.15, 0.1, 0.2, -0.1, 0.15, 0.3])
    ex = sim.execute(dq)
    assert ex.settled
    np.testing.assert_allclose(ex.q_measured, ex.q_command, atol=5e-3)
    np.testing.assert_allclose(ex.q_command, bridge.clip(ex.q_before + dq), atol=1e-12)
    # The anchor comes from the measured q, which is what the simulator really holds.
    np.testing.assert_allclose(bridge.c2w(ex.q_measured), sim.camera_c2w("wrist"), atol=1e-9)


def test_ik_reaches_a_target(bridge: KinematicBridge, scene: E3Scene,
                             targets: EpisodeTargets) -> None:
    q, err = bridge.solve_ik(targets.positions["B"], scene.home_q)
    assert err < 1e-3
    assert np.all(q >= scene.q_low) and np.all(q <= scene.q_high)
