"""Which nodes of a tree snapshot to draw, the line the planner believes in, and which node
a click's ray meant: questions about a snapshot, independent of how it is drawn."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from alp3d_core.planning import TreeSnapshot

__all__ = ["TreeOptions", "pick_node", "principal_variation", "visible_nodes"]

I64 = NDArray[np.int64]


@dataclass(frozen=True)
class TreeOptions:
    """What the user chose to see."""

    min_visits: int = 0
    whole_tree: bool = True  # False: only nodes created in the current cycle (and the root)
    max_depth: int | None = None  # below the root; None: every depth


def principal_variation(snap: TreeSnapshot) -> list[int]:
    """Root, then the max-Q child again and again: the line the planner believes in."""
    path = [snap.root]
    children = _children_index(snap)
    while True:
        kids = [k for k in children.get(path[-1], []) if snap.visits[k] > 0]
        if not kids:
            return path
        path.append(max(kids, key=lambda k: (snap.q_value[k], snap.visits[k])))


def _children_index(snap: TreeSnapshot) -> dict[int, list[int]]:
    out: dict[int, list[int]] = {}
    alive = np.nonzero(snap.alive)[0]
    for i, p in zip(alive.tolist(), snap.parent[alive].tolist()):
        if p >= 0:
            out.setdefault(p, []).append(i)
    return out


def visible_nodes(snap: TreeSnapshot, opts: TreeOptions) -> I64:
    """Ids of the nodes to draw under the options (the root always)."""
    mask = snap.alive.copy()
    if not opts.whole_tree:
        mask &= snap.created_cycle == snap.cycle
    mask &= snap.visits >= opts.min_visits
    if opts.max_depth is not None:
        mask &= (snap.depth - snap.depth[snap.root]) <= opts.max_depth
    mask[snap.root] = True
    return np.nonzero(mask)[0]


def pick_node(snap: TreeSnapshot, nodes: I64, origin: NDArray[np.float64],
              direction: NDArray[np.float64], tolerance_rad: float = 0.015,
              radius: float = 0.006) -> int | None:
    """The node nearest a click ray: within ``tolerance_rad`` of it as seen from the camera
    (or ``radius`` metres), the most central first, then the nearest."""
    if nodes.size == 0:
        return None
    d = direction / np.linalg.norm(direction)
    rel = snap.tcp[nodes] - origin
    t = rel @ d
    dist = np.linalg.norm(rel - np.outer(t, d), axis=1)
    ok = (t > 0) & ((dist < radius) | (dist < tolerance_rad * np.maximum(t, 1e-9)))
    if not ok.any():
        return None
    cand = np.nonzero(ok)[0]
    best = cand[np.lexsort((t[cand], dist[cand] / t[cand]))[0]]
    return int(nodes[best])
