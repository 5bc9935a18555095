"""Where a camera looks from to frame the workspace: the live page's first view and a
recording's default 3D view use the same framing."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from alp3d_core.robot import E3Scene

__all__ = ["frame_camera", "target_box"]

_VIEW_DIRECTION = np.array([0.75, -0.6, 0.45])  # from the workspace towards the camera


def target_box(scene: E3Scene) -> NDArray[np.float64]:
    """(2, 3): two opposite corners of the box targets are drawn in."""
    return np.array([scene.config.target_box_min, scene.config.target_box_max])


def frame_camera(points: NDArray[np.float64], fov_rad: float = 1.3
                 ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """(camera position, look-at) that frame ``points`` (N, 3) from the front right, above."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = (lo + hi) / 2
    radius = max(0.15, float(np.linalg.norm(hi - lo)) / 2)
    d = _VIEW_DIRECTION / np.linalg.norm(_VIEW_DIRECTION)
    eye = centre + d * radius / np.sin(fov_rad / 2) * 1.3
    return (float(eye[0]), float(eye[1]), float(eye[2])), (float(centre[0]),
                                                           float(centre[1]),
                                                           float(centre[2]))


