"""The frame contract shared by real cameras and world models.

A :class:`Frame` is what a camera (real) or a world model (imagined) returns for one camera
pose. Conventions, fixed for the whole project:

* ``c2w`` is (4, 4) float64, camera-to-world, MuJoCo/OpenGL camera axes: the camera looks
  down its -z axis, +y is up in the image, +x to the right.
* ``tcp`` is (3,) float64, the tool-centre point (world frame) that rigidly belongs to this
  camera pose (``c2w @ T_cam_tcp``); scorers measure reaching with it.
* Pixel arrays are row-major, row 0 at the top of the image:
  ``rgb`` (H, W, 3) uint8, ``depth`` (H, W) float32 metres along the optical axis (0 where
  nothing was hit), ``segmentation`` (H, W) int16 labels from :data:`SEG_LABELS`.
* ``intrinsics`` is (3, 3) float64 pinhole K for (H, W) when any pixel array is present.
* ``latent`` is (D,) float32 when the world model works in a latent space.
Any array may be ``None`` when the producer does not make it (the geometric oracle has none).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]

__all__ = ["SEG_LABELS", "Frame", "backproject", "intrinsics", "project"]

# Segmentation labels: 0 nothing, 1..3 targets A, B, C, then the robot and the rest.
SEG_LABELS = {"background": 0, "A": 1, "B": 2, "C": 3, "robot": 4, "floor": 5,
              "obstacle": 6}


@dataclass(frozen=True, slots=True, eq=False)
class Frame:
    """One camera frame, real or imagined (see the module docstring for the contract)."""

    c2w: NDArray[np.float64]  # (4, 4)
    tcp: NDArray[np.float64]  # (3,)
    rgb: NDArray[np.uint8] | None = None  # (H, W, 3)
    depth: NDArray[np.float32] | None = None  # (H, W) metres
    segmentation: NDArray[np.int16] | None = None  # (H, W) SEG_LABELS
    intrinsics: NDArray[np.float64] | None = None  # (3, 3)
    latent: NDArray[np.float32] | None = None  # (D,)
    camera: str = "imagined"

    @property
    def hw(self) -> tuple[int, int] | None:
        """(height, width) of the pixel arrays, or None for a pose-only frame."""
        for arr in (self.depth, self.segmentation, self.rgb):
            if arr is not None:
                return int(arr.shape[0]), int(arr.shape[1])
        return None


def intrinsics(fovy_deg: float, height: int, width: int) -> NDArray[np.float64]:
    """(3, 3) pinhole K of a MuJoCo camera: square pixels, principal point at the centre."""
    f = 0.5 * height / math.tan(math.radians(fovy_deg) / 2.0)
    return np.array([[f, 0.0, width / 2.0], [0.0, f, height / 2.0], [0.0, 0.0, 1.0]])


def backproject(rows: NDArray[np.integer], cols: NDArray[np.integer], depth: NDArray[np.floating],
                K: NDArray[np.float64], c2w: NDArray[np.float64]) -> NDArray[np.float64]:
    """World points (N, 3) of pixels (rows, cols) with their depths (N,) metres.

    Pixel centres are at +0.5; image rows grow downward while camera +y is up, and the camera
    looks down -z, so a pixel at depth d sits at z = -d in camera coordinates.
    """
    x = (cols + 0.5 - K[0, 2]) * depth / K[0, 0]
    y = -(rows + 0.5 - K[1, 2]) * depth / K[1, 1]
    pts_cam = np.stack([x, y, -depth], axis=-1)
    return pts_cam @ c2w[:3, :3].T + c2w[:3, 3]


def project(points_world: NDArray[np.float64], K: NDArray[np.float64],
            c2w: NDArray[np.float64]) -> tuple[F64, F64, F64]:
    """(rows, cols, depths), each (N,), of world points (N, 3); pixel centres at integers."""
    R, t = c2w[:3, :3], c2w[:3, 3]
    pc = (np.atleast_2d(points_world) - t) @ R
    d = -pc[:, 2]
    safe = np.where(d > 1e-9, d, np.nan)
    cols = pc[:, 0] / safe * K[0, 0] + K[0, 2] - 0.5
    rows = -pc[:, 1] / safe * K[1, 1] + K[1, 2] - 0.5
    return rows, cols, d
