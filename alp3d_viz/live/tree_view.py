"""The search tree in 3D: nodes at their predicted TCP, coloured by Q, sized by visits.

Everything is batched: one instanced mesh per node class (new this cycle, kept from earlier
cycles) and one line-segment set per edge-width tier, so a tree of 10,000 nodes is a handful of
scene nodes. Reads :class:`~alp3d_core.planning.tree.TreeSnapshot` copies only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import trimesh
import viser
from numpy.typing import NDArray

from alp3d_core.planning.tree import TreeSnapshot
from alp3d_viz.colors import GOLD, q_colors

__all__ = ["TreeOptions", "TreeView", "pick_node", "principal_variation"]

_WIDTHS = (1.0, 2.0, 3.5, 6.0)  # screen pixels, by visit tier


@dataclass
class TreeOptions:
    """What the user chose to see."""

    min_visits: int = 0
    whole_tree: bool = True  # False: only nodes created in the current cycle (and the root)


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
    for i, p in enumerate(snap.parent.tolist()):
        if p >= 0:
            out.setdefault(p, []).append(i)
    return out


def visible_nodes(snap: TreeSnapshot, opts: TreeOptions) -> NDArray[np.int64]:
    """Ids of the nodes to draw under the options."""
    mask = snap.alive.copy()
    if not opts.whole_tree:
        mask &= snap.created_cycle == snap.cycle
    mask &= snap.visits >= opts.min_visits
    mask[snap.root] = True
    return np.nonzero(mask)[0]


def pick_node(snap: TreeSnapshot, nodes: NDArray[np.int64], origin: NDArray[np.float64],
              direction: NDArray[np.float64], radius: float = 0.02) -> int | None:
    """The drawn node closest to a click ray (within ``radius`` metres of it), nearest first."""
    if nodes.size == 0:
        return None
    d = direction / np.linalg.norm(direction)
    rel = snap.tcp[nodes] - origin
    t = rel @ d
    dist = np.linalg.norm(rel - np.outer(t, d), axis=1)
    ok = (t > 0) & (dist < radius)
    if not ok.any():
        return None
    cand = np.nonzero(ok)[0]
    best = cand[np.lexsort((t[cand], dist[cand]))[0]]
    return int(nodes[best])


class TreeView:
    """Draws snapshots under ``/tree``; calls ``on_pick(node_id)`` when a node is clicked."""

    def __init__(self, server: viser.ViserServer, on_pick: Callable[[int], None]) -> None:
        self.server = server
        self.on_pick = on_pick
        ico = trimesh.creation.icosphere(subdivisions=1, radius=1.0)
        self._verts = np.asarray(ico.vertices, dtype=np.float32)
        self._faces = np.asarray(ico.faces, dtype=np.int32)
        self._drawn: NDArray[np.int64] = np.zeros(0, dtype=np.int64)
        self._snap: TreeSnapshot | None = None
        self.q_range = (0.0, 1.0)

    def _add_nodes(self, name: str, snap: TreeSnapshot, ids: NDArray[np.int64],
                   colors: NDArray[np.uint8], scales: NDArray[np.float32],
                   opacity: float) -> None:
        if ids.size == 0:
            self.server.scene.add_frame(name, show_axes=False)  # replaces an old node set
            return
        handle = self.server.scene.add_batched_meshes_simple(
            name, self._verts, self._faces,
            batched_wxyzs=np.tile(np.array([1.0, 0.0, 0.0, 0.0], np.float32), (ids.size, 1)),
            batched_positions=snap.tcp[ids].astype(np.float32),
            batched_scales=scales, batched_colors=colors,
            batched_opacities=np.full(ids.size, opacity, np.float32),
            cast_shadow=False, receive_shadow=False, lod="off")

        @handle.on_click
        def _(event: viser.SceneNodePointerEvent[viser.BatchedMeshHandle]) -> None:
            if self._snap is None:
                return
            node = pick_node(self._snap, self._drawn, np.asarray(event.ray_origin),
                             np.asarray(event.ray_direction))
            if node is not None:
                self.on_pick(node)

    def draw(self, snap: TreeSnapshot, opts: TreeOptions, chosen: int | None) -> int:
        """Redraw from a snapshot; returns the number of nodes drawn."""
        ids = visible_nodes(snap, opts)
        self._snap, self._drawn = snap, ids
        q = snap.q_value[ids]
        finite = q[np.isfinite(q)]
        lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
        self.q_range = (lo, hi)
        colors = q_colors(q, lo, hi)
        scales = (0.006 + 0.003 * np.log1p(snap.visits[ids])).astype(np.float32)
        kept = snap.created_cycle[ids] < snap.cycle
        kept[ids == snap.root] = False
        self._add_nodes("/tree/nodes_new", snap, ids[~kept], colors[~kept], scales[~kept], 1.0)
        self._add_nodes("/tree/nodes_kept", snap, ids[kept], (colors[kept] * 0.55).astype(
            np.uint8), scales[kept], 0.45)
        self._draw_edges(snap, ids, chosen)
        return int(ids.size)

    def _draw_edges(self, snap: TreeSnapshot, ids: NDArray[np.int64], chosen: int | None) -> None:
        shown = np.zeros(snap.size, dtype=bool)
        shown[ids] = True
        child = ids[(snap.parent[ids] >= 0)]
        child = child[shown[snap.parent[child]]]
        parent = snap.parent[child]
        visits = snap.visits[child]
        vmax = max(1, int(visits.max())) if visits.size else 1
        tier = np.minimum((np.log1p(visits) / np.log1p(vmax) * len(_WIDTHS)).astype(int),
                          len(_WIDTHS) - 1)
        for k, width in enumerate(_WIDTHS):
            sel = tier == k
            name = f"/tree/edges/w{k}"
            if not sel.any():
                self.server.scene.add_frame(name, show_axes=False)
                continue
            pts = np.stack([snap.tcp[parent[sel]], snap.tcp[child[sel]]], axis=1)
            self.server.scene.add_line_segments(
                name, pts.astype(np.float32), np.full((int(sel.sum()), 2, 3), 200, np.uint8),
                thickness=width, thickness_units="screen")
        pv = principal_variation(snap)
        self._path("/tree/principal_variation", snap, pv, (255, 255, 255), 3.0)
        gold = [snap.root, chosen] if chosen is not None and chosen >= 0 else [snap.root]
        self._path("/tree/chosen", snap, gold, GOLD, 8.0)

    def _path(self, name: str, snap: TreeSnapshot, path: list[int], color: tuple[int, int, int],
              width: float) -> None:
        if len(path) < 2:
            self.server.scene.add_frame(name, show_axes=False)
            return
        p = snap.tcp[path]
        pts = np.stack([p[:-1], p[1:]], axis=1).astype(np.float32)
        self.server.scene.add_line_segments(name, pts, np.full((len(path) - 1, 2, 3), color,
                                                               np.uint8),
                                            thickness=width, thickness_units="screen")
