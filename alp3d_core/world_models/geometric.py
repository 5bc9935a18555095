"""The geometric oracle: the paper's E3 world model. Pose only, no pixels, near-zero cost."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from alp3d_core.frames import Frame

__all__ = ["GeometricOracle"]


class GeometricOracle:
    """Predicts the camera pose it is asked about and the TCP rigidly attached to it.

    It renders no pixels: scorers that need only geometry (S_exact, Eq. 3) work with it, which
    isolates the planner from perception quality as the paper's E3 does.
    """

    def __init__(self, T_cam_tcp: NDArray[np.float64]) -> None:
        self._R = np.ascontiguousarray(T_cam_tcp[:3, :3])
        self._p = T_cam_tcp[:3, 3].copy()

    def render(self, c2w: NDArray[np.float64]) -> Frame:
        """A pose-only frame at c2w (4, 4)."""
        return Frame(c2w=c2w, tcp=c2w[:3, :3] @ self._p + c2w[:3, 3])

    def render_batch(self, c2ws: NDArray[np.float64]) -> list[Frame]:
        """Pose-only frames for (N, 4, 4) poses in one vectorised pass."""
        tcps = np.einsum("nij,j->ni", c2ws[:, :3, :3], self._p) + c2ws[:, :3, 3]
        return [Frame(c2w=c, tcp=t) for c, t in zip(c2ws, tcps)]
