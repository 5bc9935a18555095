"""Rigid transforms. ``T_ab`` maps points in frame b to frame a; quaternions are ``wxyz``."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["lookat_xyaxes", "mat_to_quat", "pose", "quat_to_mat", "so3_angle_deg"]

F64 = NDArray[np.float64]


def quat_to_mat(quat_wxyz: F64 | tuple[float, ...]) -> F64:
    """(4,) unit quaternion ``wxyz`` -> (3, 3) rotation matrix."""
    w, x, y, z = np.asarray(quat_wxyz, dtype=np.float64) / np.linalg.norm(quat_wxyz)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def mat_to_quat(rot: F64) -> F64:
    """(3, 3) rotation matrix -> (4,) unit quaternion ``wxyz`` with w >= 0."""
    m = np.asarray(rot, dtype=np.float64)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = np.array([0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s,
                      (m[1, 0] - m[0, 1]) / s])
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = np.array([(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s,
                      (m[0, 2] + m[2, 0]) / s])
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = np.array([(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s,
                      (m[1, 2] + m[2, 1]) / s])
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = np.array([(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s,
                      (m[1, 2] + m[2, 1]) / s, 0.25 * s])
    q /= np.linalg.norm(q)
    return -q if q[0] < 0 else q


def pose(pos: F64 | tuple[float, ...], quat_wxyz: F64 | tuple[float, ...]) -> F64:
    """(4, 4) homogeneous transform from a position and a ``wxyz`` quaternion."""
    T = np.eye(4)
    T[:3, :3] = quat_to_mat(quat_wxyz)
    T[:3, 3] = pos
    return T


def lookat_xyaxes(pos: tuple[float, ...], target: tuple[float, ...]) -> list[float]:
    """MuJoCo ``xyaxes`` of a camera at ``pos`` looking at ``target`` with world +z up.

    MuJoCo cameras look down their -z axis with +y up (the OpenGL convention).
    """
    forward = np.asarray(target, float) - np.asarray(pos, float)
    forward /= np.linalg.norm(forward)
    x = np.cross(forward, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(x, forward)
    return [*x.tolist(), *y.tolist()]


def so3_angle_deg(rot_a: F64, rot_b: F64) -> float:
    """Geodesic angle between two rotations, in degrees."""
    cos = (np.trace(rot_a.T @ rot_b) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))
