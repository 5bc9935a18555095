"""E3-O in the debugger: the plates as one triangle mesh, and the sentence that says when an
obstacle blocked the best immediate candidate (the live view and the recordings alike)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from alp3d_core.events import ActionChosen
from alp3d_core.robot import Obstacle
from alp3d_core.robot.scene import OBSTACLE_RGBA

__all__ = ["PLATE_RGB", "blocked_note", "plate_mesh"]

PLATE_RGB = (int(255 * OBSTACLE_RGBA[0]), int(255 * OBSTACLE_RGBA[1]), int(255 * OBSTACLE_RGBA[2]))


def plate_mesh(rows: Sequence[Sequence[float]], segments: int = 40
               ) -> tuple[NDArray[np.float32], NDArray[np.uint32]]:
    """(vertices (V, 3), triangles (F, 3)) of every plate (``Obstacle.row()`` each) in world
    coordinates: two discs and the rim between them."""
    verts: list[NDArray[np.float64]] = []
    faces: list[NDArray[np.int64]] = []
    angle = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    ring = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    k = np.arange(segments)
    nxt = (k + 1) % segments
    for row in rows:
        o = Obstacle.from_row(tuple(row))
        x, y, z = o.frame().T
        rim = o.radius * (ring[:, :1] * x + ring[:, 1:] * y)
        base = sum(len(v) for v in verts)
        top, bottom = o.centre + o.half * z, o.centre - o.half * z
        # 0: top centre, 1: bottom centre, then the top ring, then the bottom ring
        verts.append(np.vstack([top, bottom, top + rim, bottom + rim]))
        t, b = 2 + k, 2 + segments + k
        tn, bn = 2 + nxt, 2 + segments + nxt
        faces.append(base + np.concatenate([
            np.stack([np.zeros_like(k), t, tn], axis=1),
            np.stack([np.ones_like(k), bn, b], axis=1),
            np.stack([t, b, bn], axis=1), np.stack([t, bn, tn], axis=1)]))
    if not verts:
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint32)
    return (np.vstack(verts).astype(np.float32), np.vstack(faces).astype(np.uint32))


def blocked_note(choice: ActionChosen) -> str:
    """E3-O: a sentence when the candidate with the best immediate score (as if there were no
    obstacles) is blocked, saying what was chosen instead and why; "" otherwise."""
    if not choice.blocked or not any(choice.blocked):
        return ""
    free = [f if b else s for s, b, f in zip(choice.immediate, choice.blocked, choice.free_score)]
    best = max(range(len(free)), key=free.__getitem__)
    if not choice.blocked[best]:
        return ""
    kids = choice.children
    out = (f"The best immediate candidate, **{kids[best]}** (own score {free[best]:.4f} without "
           "the plate), is **blocked** by an obstacle: it scores 0.")
    if choice.chosen not in kids:
        return out + " No candidate was chosen: the arm holds and new ones are drawn."
    c = kids.index(choice.chosen)
    clear = [k for k in range(len(kids)) if not choice.blocked[k]]
    if not clear:
        return out + " Every candidate is blocked."
    greedy = max(clear, key=lambda k: choice.immediate[k])
    if choice.root >= 0 and c != greedy:
        return out + (f" Lookahead chose **{kids[c]}** (own score {choice.immediate[c]:.4f}, "
                      f"below {choice.immediate[greedy]:.4f} of {kids[greedy]}) because its "
                      f"subtree reaches Q {choice.q[c]:.4f}: a detour.")
    return out + f" Chosen: **{kids[c]}**, the best unblocked candidate by its own score."
