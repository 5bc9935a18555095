"""The search tree in 3D, drawn so that redraw cost follows what changed, not the tree size.

What is drawn (all under ``/tree``):

* every visible node as a point, coloured by Q (viridis on a range that only widens within
  an episode; unvisited grey), in point clouds of :data:`CHUNK` node ids each. Node ids are
  stable and only grow, so a chunk is sent again only when one of its points changed: a
  planning cycle touches the newest chunks, the chunks of nodes whose Q changed and those of
  nodes the root moved past. A node never moves, so a chunk whose nodes are the same sends
  its colours alone;
* the nodes created in the current cycle as small white points on top (only they are sent);
* E3-O: nodes whose motion hits an obstacle as magenta diamonds (they score 0 and are never
  expanded);
* a *focus* layer of larger points: the most-visited and the highest-Q nodes (at most
  :data:`FOCUS` each), so the busy and the promising regions stand out among thousands;
* edges only where they carry meaning: the principal variation (white), the chosen action
  (gold), the edges into the most-visited nodes (at most :data:`EDGES`), and around the
  selected node its parent and children. In software WebGL a few thousand line segments cost
  seconds; points are nearly free.

Picking is exact and independent of what is drawn: a click's ray is tested against every
visible node (the nearest within a small angle wins). Reads
:class:`~alp3d_core.planning.tree.TreeSnapshot` copies only.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import viser
from numpy.typing import NDArray

from alp3d_core.planning import TreeSnapshot
from alp3d_viz.colors import BLOCKED, GOLD, q_colors

__all__ = ["CHUNK", "EDGES", "FOCUS", "DrawStats", "TreeOptions", "TreeView", "pick_node",
           "principal_variation", "visible_nodes"]

CHUNK = 256  # node ids per base point cloud
FOCUS = 128  # most-visited and highest-Q nodes drawn large
EDGES = 128  # edges into the most-visited nodes
POINT_M = 0.009  # base point size (m): visible at the default zoom
I64 = NDArray[np.int64]


@dataclass(frozen=True)
class TreeOptions:
    """What the user chose to see."""

    min_visits: int = 0
    whole_tree: bool = True  # False: only nodes created in the current cycle (and the root)
    max_depth: int | None = None  # below the root; None: every depth


@dataclass(frozen=True)
class DrawStats:
    """What one redraw did."""

    nodes: int  # visible nodes
    chunks_sent: int
    chunks_total: int
    bytes_sent: int  # array payload sent to the browser in this redraw
    bytes_full: int  # what sending the whole tree would have cost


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


def _cloud_bytes(n: int) -> int:
    return n * (3 * 2 + 3)  # float16 positions, uint8 colours


def _colour_bytes(n: int) -> int:
    return n * 3  # uint8 colours


def _segment_bytes(n: int) -> int:
    return n * 2 * (3 * 4 + 3)  # float32 end points, uint8 colours


class TreeView:
    """Draws snapshots under ``/tree``; calls ``on_pick(node_id)`` when a node is clicked."""

    def __init__(self, server: viser.ViserServer, on_pick: Callable[[int], None]) -> None:
        self.server = server
        self.on_pick = on_pick
        self._drawn: I64 = np.zeros(0, dtype=np.int64)
        self._snap: TreeSnapshot | None = None
        # chunk -> (digest of its node ids, digest of its colours, its cloud)
        self._chunks: dict[int, tuple[bytes, bytes, viser.PointCloudHandle]] = {}
        self._layer_digest: dict[str, bytes] = {}
        self._q_seen: tuple[float, float] | None = None  # Q range of this episode so far
        self.last = DrawStats(0, 0, 0, 0, 0)

        @server.scene.on_click()
        def _(event: viser.SceneClickEvent) -> None:
            snap = self._snap
            if snap is None:
                return
            node = pick_node(snap, self._drawn, np.asarray(event.ray_origin),
                             np.asarray(event.ray_direction))
            if node is not None:
                self.on_pick(node)

    def reset(self) -> None:
        """Forget what was drawn (a new episode: its node ids mean other nodes)."""
        for _, _, handle in self._chunks.values():
            handle.remove()
        self._chunks.clear()
        self._layer_digest.clear()
        self._q_seen = None

    def draw(self, snap: TreeSnapshot, opts: TreeOptions, chosen: int | None,
             selected: int | None = None) -> DrawStats:
        """Redraw from a snapshot, sending only what changed."""
        ids = visible_nodes(snap, opts)
        self._snap, self._drawn = snap, ids
        colors = self._colors(snap, ids)
        sent, chunks_sent = 0, 0
        chunk_of = ids // CHUNK
        bounds: list[int] = (np.searchsorted(chunk_of, np.arange(int(chunk_of[-1]) + 2)).tolist()
                             if ids.size else [])
        wanted = set()
        for k in range(len(bounds) - 1):
            lo, hi = int(bounds[k]), int(bounds[k + 1])
            if lo == hi:
                continue
            wanted.add(k)
            members, cols = ids[lo:hi], colors[lo:hi]
            # A node's position never changes: the same members mean the same points.
            who = hashlib.blake2b(members.tobytes(), digest_size=16).digest()
            hue = hashlib.blake2b(cols.tobytes(), digest_size=16).digest()
            old = self._chunks.get(k)
            if old is not None and old[0] == who:
                if old[1] != hue:  # only colours changed (Q, a first visit): send them alone
                    old[2].colors = cols
                    self._chunks[k] = (who, hue, old[2])
                    sent += _colour_bytes(hi - lo)
                    chunks_sent += 1
                continue
            handle = self.server.scene.add_point_cloud(  # replaces the chunk's old cloud
                f"/tree/nodes/c{k}", snap.tcp[members].astype(np.float16), cols,
                point_size=POINT_M, point_shape="circle", precision="float16",
                point_shading="flat")
            self._chunks[k] = (who, hue, handle)
            sent += _cloud_bytes(hi - lo)
            chunks_sent += 1
        for k in set(self._chunks) - wanted:
            self._chunks.pop(k)[2].remove()
        chunk_bytes = sent
        sent += self._layers(snap, ids, colors, chosen, selected)
        full = _cloud_bytes(ids.size) + sent - chunk_bytes  # every chunk, the same layers
        self.last = DrawStats(int(ids.size), chunks_sent, len(wanted), sent, full)
        return self.last

    def _layers(self, snap: TreeSnapshot, ids: I64, colors: NDArray[np.uint8],
                chosen: int | None, selected: int | None) -> int:
        """The small layers redrawn every time: focus, new nodes, edges. Returns bytes."""
        sent = self._draw_focus(snap, ids, colors)
        new = ids[snap.created_cycle[ids] == snap.cycle]
        if 0 < new.size <= ids.size // 2:  # when most nodes are new, marking them says nothing
            pts = snap.tcp[new].astype(np.float16)
            if not self._unchanged("/tree/new", pts):
                self.server.scene.add_point_cloud(
                    "/tree/new", pts, (255, 255, 255), point_size=POINT_M * 0.45,
                    point_shape="circle", precision="float16", point_shading="flat")
                sent += _cloud_bytes(new.size)
        else:
            self._empty("/tree/new")
        blocked = ids[snap.blocked[ids]]
        if blocked.size:
            pts = snap.tcp[blocked].astype(np.float16)
            if not self._unchanged("/tree/blocked", pts):
                self.server.scene.add_point_cloud(
                    "/tree/blocked", pts, BLOCKED, point_size=POINT_M * 2.2,
                    point_shape="diamond", precision="float16", point_shading="flat")
                sent += _cloud_bytes(blocked.size)
        else:
            self._empty("/tree/blocked")
        sent += self._draw_edges(snap, ids, chosen, selected)
        return sent

    def _colors(self, snap: TreeSnapshot, ids: I64) -> NDArray[np.uint8]:
        """Q colours on a range that only widens within an episode, so that one new value
        does not recolour (and resend) every chunk."""
        q = snap.q_value[ids]
        finite = q[np.isfinite(q)]
        if finite.size:
            lo, hi = float(finite.min()), float(finite.max())
            if self._q_seen is not None:
                lo, hi = min(lo, self._q_seen[0]), max(hi, self._q_seen[1])
            self._q_seen = (lo, hi)
        return q_colors(q, *self.q_range)

    @property
    def q_range(self) -> tuple[float, float]:
        """The Q range the colours map (0 to 1 before any node was visited)."""
        return self._q_seen if self._q_seen is not None else (0.0, 1.0)

    def _unchanged(self, name: str, *arrays: NDArray[Any]) -> bool:
        """Whether layer ``name`` would show what it shows (else remember the new content)."""
        digest = hashlib.blake2b(b"".join(np.ascontiguousarray(a).tobytes() for a in arrays),
                                 digest_size=16).digest()
        if self._layer_digest.get(name) == digest:
            return True
        self._layer_digest[name] = digest
        return False

    def _empty(self, name: str) -> int:
        if not self._unchanged(name):
            self.server.scene.add_frame(name, show_axes=False)
        return 0

    def _draw_focus(self, snap: TreeSnapshot, ids: I64, colors: NDArray[np.uint8]) -> int:
        visited = ids[snap.visits[ids] > 0]
        if visited.size == 0:
            return self._empty("/tree/focus")
        by_visits = visited[np.argsort(-snap.visits[visited], kind="stable")[:FOCUS]]
        by_q = visited[np.argsort(-snap.q_value[visited], kind="stable")[:FOCUS]]
        focus = np.union1d(by_visits, by_q)
        pos = np.searchsorted(ids, focus)
        pts = snap.tcp[focus].astype(np.float16)
        if self._unchanged("/tree/focus", pts, colors[pos]):
            return 0
        self.server.scene.add_point_cloud(
            "/tree/focus", pts, colors[pos],
            point_size=POINT_M * 1.9, point_shape="circle", precision="float16",
            point_shading="gradient")
        return _cloud_bytes(focus.size)

    def _draw_edges(self, snap: TreeSnapshot, ids: I64, chosen: int | None,
                    selected: int | None) -> int:
        shown = np.zeros(snap.size, dtype=bool)
        shown[ids] = True
        child = ids[snap.parent[ids] >= 0]
        child = child[shown[snap.parent[child]]]
        top = child[np.argsort(-snap.visits[child], kind="stable")[:EDGES]]
        top = top[snap.visits[top] > 0]
        sent = self._segments("/tree/edges", snap, snap.parent[top], top, (190, 190, 190), 1.5)
        pv = principal_variation(snap)
        cut = next((k for k, n in enumerate(pv) if not shown[n]), len(pv))
        pv = pv[:cut]  # the filters hide its deeper part: no edge into a hidden node
        sent += self._segments("/tree/principal_variation", snap, np.array(pv[:-1]),
                               np.array(pv[1:]), (255, 255, 255), 3.0)
        if chosen is not None and chosen >= 0 and chosen < snap.size:
            sent += self._segments("/tree/chosen", snap, np.array([snap.root]),
                                   np.array([chosen]), GOLD, 7.0)
        else:
            self._empty("/tree/chosen")
        near: list[tuple[int, int]] = []
        if selected is not None and selected < snap.size and shown[selected]:
            p = int(snap.parent[selected])
            if p >= 0 and shown[p]:
                near.append((p, selected))
            near += [(selected, int(k)) for k in snap.children(selected) if shown[k]]
        a = np.array([e[0] for e in near], dtype=np.int64)
        b = np.array([e[1] for e in near], dtype=np.int64)
        sent += self._segments("/tree/selected_edges", snap, a, b, GOLD, 2.5)
        return sent

    def _segments(self, name: str, snap: TreeSnapshot, a: I64, b: I64,
                  color: tuple[int, int, int], width: float) -> int:
        if a.size == 0:
            return self._empty(name)
        pts = np.stack([snap.tcp[a], snap.tcp[b]], axis=1).astype(np.float32)
        if self._unchanged(name, pts, np.array(color)):
            return 0
        self.server.scene.add_line_segments(name, pts, np.full((a.size, 2, 3), color, np.uint8),
                                            thickness=width, thickness_units="screen")
        return _segment_bytes(int(a.size))
