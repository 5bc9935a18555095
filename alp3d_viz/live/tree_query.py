"""Which nodes of a tree snapshot to draw, the line the planner believes in, and which node
a click's ray meant: questions about a snapshot, independent of how it is drawn."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from alp3d_core.planning import TreeSnapshot

__all__ = ["TreeOptions", "edges_around", "focus_nodes", "line_shown", "pick_node",
           "principal_variation", "sticky", "top_edges", "visible_nodes"]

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


def sticky(shown: I64, rankings: tuple[I64, ...], k: int) -> I64:
    """Sorted ids to draw of a top-k layer: the top ``k`` of every ranking, and of what is
    shown already, whatever still ranks within the top ``2k`` of one of them. Nodes swapping
    places around rank k then leave the layer as it was, instead of resending it."""
    top = np.unique(np.concatenate([r[:k] for r in rankings]))
    near = np.unique(np.concatenate([r[:2 * k] for r in rankings]))
    return np.union1d(top, np.intersect1d(shown, near))


def edges_around(snap: TreeSnapshot, shown: NDArray[np.bool_],
                 selected: int | None) -> tuple[I64, I64]:
    """(parents, children) of the drawn edges at the selected node: into it and out of it."""
    near: list[tuple[int, int]] = []
    if selected is not None and selected < snap.size and shown[selected]:
        p = int(snap.parent[selected])
        if p >= 0 and shown[p]:
            near.append((p, selected))
        near += [(selected, int(k)) for k in snap.children(selected) if shown[k]]
    return (np.array([e[0] for e in near], dtype=np.int64),
            np.array([e[1] for e in near], dtype=np.int64))


def focus_nodes(snap: TreeSnapshot, ids: I64, before: I64, k: int) -> I64:
    """The nodes drawn large: the ``k`` most-visited and the ``k`` highest-Q of ``ids``, and
    of ``before``, those still near the top (:func:`sticky`)."""
    visited = ids[snap.visits[ids] > 0]
    by_visits = visited[np.argsort(-snap.visits[visited], kind="stable")]
    by_q = visited[np.argsort(-snap.q_value[visited], kind="stable")]
    return sticky(before, (by_visits, by_q), k)


def top_edges(snap: TreeSnapshot, ids: I64, shown: NDArray[np.bool_], before: I64,
              k: int) -> I64:
    """Children of the edges into the ``k`` most-visited shown nodes (:func:`sticky`)."""
    child = ids[snap.parent[ids] >= 0]
    child = child[shown[snap.parent[child]] & (snap.visits[child] > 0)]
    return sticky(before, (child[np.argsort(-snap.visits[child], kind="stable")],), k)


def line_shown(snap: TreeSnapshot, shown: NDArray[np.bool_]) -> tuple[I64, I64]:
    """(parents, children) of the principal variation's edges, up to its first node hidden
    by the filters (no edge into a hidden node)."""
    pv = principal_variation(snap)
    cut = next((k for k, n in enumerate(pv) if not shown[n]), len(pv))
    return np.array(pv[:cut - 1], np.int64), np.array(pv[1:cut], np.int64)
