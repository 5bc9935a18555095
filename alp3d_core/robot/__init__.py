"""The robot and its world: the Panda model, the compiled E3 scene, the simulator that
executes actions, offscreen rendering and the kinematic bridge (q -> c2w, TCP)."""

from alp3d_core.robot.bridge import KinematicBridge
from alp3d_core.robot.obstacles import CollisionChecker, Obstacle
from alp3d_core.robot.scene import LABELS, TARGET_RGBA, E3Scene, build_scene
from alp3d_core.robot.simulator import CAMERAS, Execution, Simulator

__all__ = ["CAMERAS", "LABELS", "TARGET_RGBA", "CollisionChecker", "E3Scene", "Execution",
           "KinematicBridge", "Obstacle", "Simulator", "build_scene"]
