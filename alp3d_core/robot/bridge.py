"""The kinematic bridge: joint configuration -> camera anchor (c2w) and TCP.

It uses MuJoCo's own kinematics on the ``hand`` body and the fixed wrist-camera offset
``T_hand_cam`` (the paper's Phase 1 fix: MuJoCo's ``cam_xpos`` of a camera can be stale when
only kinematics ran, the hand body's ``xpos/xmat`` never is). ``c2w = T_world_hand(q) @
T_hand_cam`` with MuJoCo/OpenGL camera axes (looks down -z, +y up); ``tcp = c2w @ T_cam_tcp``.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from alp3d_core.robot.scene import E3Scene

__all__ = ["KinematicBridge"]

F64 = NDArray[np.float64]


class KinematicBridge:
    """FK, TCP, Jacobians, joint limits and inverse kinematics for the E3 Panda.

    Holds its own :class:`mujoco.MjData`; not thread-safe (make one per thread).
    """

    def __init__(self, scene: E3Scene) -> None:
        self.scene = scene
        self._model = scene.model
        self._data = scene.new_data()
        self._adr = scene.qpos_adr
        # The arm's 7 joints are the first qpos entries in the menagerie model: a slice
        # assignment is several times cheaper than fancy indexing on this hot path.
        lo = int(scene.qpos_adr[0])
        contiguous = np.array_equal(scene.qpos_adr, np.arange(lo, lo + 7))
        self._qslice: slice | None = slice(lo, lo + 7) if contiguous else None
        self._qpos = self._data.qpos
        self._hand = scene.hand_body
        self._p_ht = scene.T_hand_tcp[:3, 3].copy()
        self._p_ct = scene.T_cam_tcp[:3, 3].copy()
        self._jacp = np.zeros((3, self._model.nv))
        self._T_hc = scene.T_hand_cam.copy()
        self._bottom = np.array([0.0, 0.0, 0.0, 1.0])
        self.q_low = scene.q_low
        self.q_high = scene.q_high
        self._xpos = self._data.xpos
        self._xmat = self._data.xmat

    def _kinematics(self, q: F64) -> None:
        if self._qslice is not None:
            self._qpos[self._qslice] = q
        else:
            self._qpos[self._adr] = q
        mujoco.mj_kinematics(self._model, self._data)

    def c2w(self, q: F64) -> F64:
        """(4, 4) camera-to-world pose of the wrist camera at arm configuration q (7,)."""
        self._kinematics(q)
        T = np.empty((4, 4))
        T[:3, :3] = self._xmat[self._hand].reshape(3, 3)
        T[:3, 3] = self._xpos[self._hand]
        T[3] = self._bottom
        return T @ self._T_hc

    def c2w_tcp(self, q: F64) -> tuple[F64, F64]:
        """(c2w (4, 4), tcp (3,)) at q (7,), from one kinematics pass."""
        c2w = self.c2w(q)
        return c2w, c2w[:3, :3] @ self._p_ct + c2w[:3, 3]

    def tcp(self, q: F64) -> F64:
        """(3,) TCP position (world) at q (7,)."""
        self._kinematics(q)
        return self._xmat[self._hand].reshape(3, 3) @ self._p_ht + self._xpos[self._hand]

    def tcp_from_c2w(self, c2w: F64) -> F64:
        """(3,) TCP of a camera pose (the rigid offset ``T_cam_tcp``)."""
        return (c2w @ self.scene.T_cam_tcp)[:3, 3]

    def tcp_jacobian(self, q: F64) -> tuple[F64, F64]:
        """(tcp (3,), J (3, 7)): the TCP and its positional Jacobian w.r.t. the arm joints."""
        self._kinematics(q)
        mujoco.mj_comPos(self._model, self._data)
        tcp = self._xmat[self._hand].reshape(3, 3) @ self._p_ht + self._xpos[self._hand]
        mujoco.mj_jac(self._model, self._data, self._jacp, None, tcp, self._hand)
        return tcp, self._jacp[:, self.scene.dof_adr].copy()

    def clip(self, q: F64) -> F64:
        """q (7,) clipped into the joint limits."""
        return np.minimum(np.maximum(q, self.q_low), self.q_high)

    def dls_step(self, q: F64, goal: F64, *, damping: float, max_step: float) -> F64:
        """A damped-least-squares joint change (7,) moving the TCP from q toward goal (3,).

        The step is scaled so that its largest joint change is at most ``max_step`` rad.
        """
        tcp, J = self.tcp_jacobian(q)
        err = goal - tcp
        dq = J.T @ np.linalg.solve(J @ J.T + (damping**2) * np.eye(3), err)
        peak = float(np.max(np.abs(dq)))
        if peak > max_step:
            dq *= max_step / peak
        return self.clip(q + dq) - q

    def solve_ik(self, goal: F64, q0: F64, *, tol: float = 1e-3, iters: int = 300,
                 damping: float = 0.02) -> tuple[F64, float]:
        """(q, error_m): a configuration putting the TCP at goal (3,), from q0, within limits."""
        q = self.clip(np.asarray(q0, float).copy())
        err = float("inf")
        for _ in range(iters):
            tcp = self.tcp(q)
            err = float(np.linalg.norm(goal - tcp))
            if err < tol:
                break
            q = q + self.dls_step(q, goal, damping=damping, max_step=0.2)
        return q, err
