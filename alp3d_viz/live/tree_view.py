"""The search tree in 3D, drawn so that redraw cost follows what changed, not the tree size.

What is drawn (all under ``/tree``):

* every visible node as a point, coloured by Q (viridis on a range that only widens within
  an episode; unvisited grey), in point clouds of :data:`CHUNK` node ids each. Node ids are
  stable and only grow, so a chunk is sent again only when one of its points changed: a
  planning cycle touches the newest chunks, the chunks of nodes whose Q changed and those of
  nodes the root moved past. A node never moves, so a chunk whose nodes are the same sends
  nothing for colours within :data:`COLOUR_STEP` of what it shows; a node whose colour is
  further off is *patched*: drawn again, a little larger, in its colour, over the chunk; a
  chunk with more than :data:`PATCH_MAX` such nodes sends its colours instead;
* the nodes created in the current cycle as small white points on top (only they are sent);
* E3-O: nodes whose motion hits an obstacle as magenta diamonds (they score 0 and are never
  expanded);
* a *focus* layer of larger points: the most-visited and the highest-Q nodes (at least
  :data:`FOCUS` each), so the busy and the promising regions stand out among thousands;
* edges only where they carry meaning: the principal variation (white), the chosen action
  (gold), the edges into the most-visited nodes (at least :data:`EDGES`), and around the
  selected node its parent and children. In software WebGL a few thousand line segments cost
  seconds; points are nearly free.

The focus points and the top edges are sticky (a node drawn stays while it ranks within
twice the count, so nodes swapping places around the cut change nothing) and split into
layers by node id (about two nodes a layer, at most :data:`BUCKETS`), so that a change
resends one small layer, not all.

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
from alp3d_viz.live.tree_query import TreeOptions, pick_node, principal_variation, visible_nodes

__all__ = ["BUCKETS", "CHUNK", "COLOUR_STEP", "EDGES", "FOCUS", "PATCH_MAX", "DrawStats",
           "TreeOptions", "TreeView", "pick_node", "principal_variation", "visible_nodes"]

CHUNK = 64  # node ids per base point cloud
FOCUS = 128  # most-visited and highest-Q nodes drawn large
EDGES = 128  # edges into the most-visited nodes
BUCKETS = 64  # at most this many layers for the focus points, edges and patches, by node id
PATCH_MAX = CHUNK // 8  # more recoloured nodes than this in a chunk: it sends its colours
POINT_M = 0.009  # base point size (m): visible at the default zoom
# Colours shown may lag the Q they encode by this much per channel (of 255): a cycle's
# backups move the Q of thousands of nodes a little, and resending each chunk they touch
# would cost more than everything else a redraw sends. 12 is about 1/20 of viridis's range.
COLOUR_STEP = 12
I64 = NDArray[np.int64]


@dataclass(frozen=True)
class DrawStats:
    """What one redraw did."""

    nodes: int  # visible nodes
    chunks_sent: int
    chunks_total: int
    bytes_sent: int  # array payload sent to the browser in this redraw
    bytes_full: int  # what sending the whole tree would have cost


def _off(shown: NDArray[np.uint8], colors: NDArray[np.uint8]) -> NDArray[np.bool_]:
    """(N,) which points showing ``shown`` should show ``colors`` instead: some channel is off
    by more than :data:`COLOUR_STEP` (a node's first visit always is)."""
    if shown.shape != colors.shape:
        return np.ones(len(colors), dtype=bool)
    diff = np.abs(shown.astype(np.int16) - colors.astype(np.int16))
    return diff.max(axis=1, initial=0) > COLOUR_STEP


def _sticky(shown: I64, rankings: tuple[I64, ...], k: int) -> I64:
    """Sorted ids to draw of a top-k layer: the top ``k`` of every ranking, and of what is
    shown already, whatever still ranks within the top ``2k`` of one of them. Nodes swapping
    places around rank k then leave the layer as it was, instead of resending it."""
    top = np.unique(np.concatenate([r[:k] for r in rankings]))
    near = np.unique(np.concatenate([r[:2 * k] for r in rankings]))
    return np.union1d(top, np.intersect1d(shown, near))


def _edges_around(snap: TreeSnapshot, shown: NDArray[np.bool_],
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


def _split_count(before: int, n: int) -> int:
    """How many layers to split ``n`` items of a layer into: about two items a layer, a power
    of two up to :data:`BUCKETS`, kept while within a factor of two of that (a layer whose size
    wobbles is not reshuffled each time). A change of the count resends the layer whole."""
    want = min(BUCKETS, 1 << max(0, (max(n, 1) // 2).bit_length() - 1))
    return before if want // 2 <= before <= want * 2 else want


def _cloud_bytes(n: int, *, one_colour: bool = False) -> int:
    # float16 positions; uint8 colours, one per point or one for the cloud
    return n * 3 * 2 + (3 if one_colour else n * 3)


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
        # chunk -> (digest of its node ids, the colours it shows, its cloud)
        self._chunks: dict[int, tuple[bytes, NDArray[np.uint8], viser.PointCloudHandle]] = {}
        # The focus nodes and edge children drawn, and what each focus bucket shows.
        self._focus_set: I64 = np.zeros(0, dtype=np.int64)
        self._edge_set: I64 = np.zeros(0, dtype=np.int64)
        self._focus_shown: dict[int, tuple[I64, NDArray[np.uint8]]] = {}
        self._patches_shown: dict[int, tuple[I64, NDArray[np.uint8]]] = {}
        self._nb: dict[str, int] = {}  # layers each bucketed layer is split into now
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
        for prefix, nb in self._nb.items():  # the split layers go empty
            for b in range(nb):
                self._layer_digest.pop(f"{prefix}/b{b}", None)
                self._empty(f"{prefix}/b{b}")
        self._layer_digest.clear()
        self._focus_set = self._edge_set = np.zeros(0, dtype=np.int64)
        self._focus_shown.clear()
        self._patches_shown.clear()
        self._nb.clear()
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
        patched: list[I64] = []  # nodes whose chunk shows a colour off by more than a step
        patch_cols: list[NDArray[np.uint8]] = []
        for k in range(len(bounds) - 1):
            lo, hi = int(bounds[k]), int(bounds[k + 1])
            if lo == hi:
                continue
            wanted.add(k)
            members, cols = ids[lo:hi], colors[lo:hi]
            # A node's position never changes: the same members mean the same points.
            who = hashlib.blake2b(members.tobytes(), digest_size=16).digest()
            old = self._chunks.get(k)
            if old is not None and old[0] == who:
                # Only colours changed. A few nodes off: they are patched over the chunk;
                # many: the chunk sends its colours (and needs no patches).
                off = _off(old[1], cols)
                if np.count_nonzero(off) > PATCH_MAX:
                    old[2].colors = cols
                    self._chunks[k] = (who, cols, old[2])
                    sent += _colour_bytes(hi - lo)
                    chunks_sent += 1
                    off[:] = False
                patched.append(members[off])
                patch_cols.append(cols[off])
                continue
            handle = self.server.scene.add_point_cloud(  # replaces the chunk's old cloud
                f"/tree/nodes/c{k}", snap.tcp[members].astype(np.float16), cols,
                point_size=POINT_M, point_shape="circle", precision="float16",
                point_shading="flat")
            self._chunks[k] = (who, cols, handle)
            sent += _cloud_bytes(hi - lo)
            chunks_sent += 1
        for k in set(self._chunks) - wanted:
            self._chunks.pop(k)[2].remove()
        sent += self._bucketed(
            "/tree/patches", snap, np.concatenate([np.zeros(0, np.int64), *patched]),
            np.concatenate([np.zeros((0, 3), np.uint8), *patch_cols]), self._patches_shown,
            point_size=POINT_M * 1.2, shading="flat")
        layers_sent, layers_full = self._layers(snap, ids, colors, chosen, selected)
        # What sending everything would cost: every chunk and every layer in full.
        full = _cloud_bytes(ids.size) + layers_full
        self.last = DrawStats(int(ids.size), chunks_sent, len(wanted), sent + layers_sent, full)
        return self.last

    def _layers(self, snap: TreeSnapshot, ids: I64, colors: NDArray[np.uint8],
                chosen: int | None, selected: int | None) -> tuple[int, int]:
        """The layers over the chunks: focus, new and blocked nodes, edges. Returns (bytes
        sent, bytes of all of them in full)."""
        sent, full = self._draw_focus(snap, ids, colors)
        new = ids[snap.created_cycle[ids] == snap.cycle]
        if 0 < new.size <= ids.size // 2:  # when most nodes are new, marking them says nothing
            pts = snap.tcp[new].astype(np.float16)
            full += _cloud_bytes(new.size, one_colour=True)
            if not self._unchanged("/tree/new", pts):
                self.server.scene.add_point_cloud(
                    "/tree/new", pts, (255, 255, 255), point_size=POINT_M * 0.45,
                    point_shape="circle", precision="float16", point_shading="flat")
                sent += _cloud_bytes(new.size, one_colour=True)
        else:
            self._empty("/tree/new")
        blocked = ids[snap.blocked[ids]]
        if blocked.size:
            pts = snap.tcp[blocked].astype(np.float16)
            full += _cloud_bytes(blocked.size, one_colour=True)
            if not self._unchanged("/tree/blocked", pts):
                self.server.scene.add_point_cloud(
                    "/tree/blocked", pts, BLOCKED, point_size=POINT_M * 2.2,
                    point_shape="diamond", precision="float16", point_shading="flat")
                sent += _cloud_bytes(blocked.size, one_colour=True)
        else:
            self._empty("/tree/blocked")
        edges_sent, edges_full = self._draw_edges(snap, ids, chosen, selected)
        return sent + edges_sent, full + edges_full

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

    def _draw_focus(self, snap: TreeSnapshot, ids: I64,
                    colors: NDArray[np.uint8]) -> tuple[int, int]:
        visited = ids[snap.visits[ids] > 0]
        by_visits = visited[np.argsort(-snap.visits[visited], kind="stable")]
        by_q = visited[np.argsort(-snap.q_value[visited], kind="stable")]
        focus = _sticky(self._focus_set, (by_visits, by_q), FOCUS)
        self._focus_set = focus
        cols = colors[np.searchsorted(ids, focus)]
        sent = self._bucketed("/tree/focus", snap, focus, cols, self._focus_shown,
                              point_size=POINT_M * 1.9, shading="gradient")
        return sent, _cloud_bytes(focus.size)

    def _bucket_count(self, prefix: str, n: int) -> tuple[int, int]:
        """(layers to split ``n`` items of a layer into now, layers it had)."""
        before = self._nb.get(prefix, 1)
        self._nb[prefix] = _split_count(before, n)
        return self._nb[prefix], before

    def _bucketed(self, prefix: str, snap: TreeSnapshot, nodes: I64,
                  colors: NDArray[np.uint8], shown: dict[int, tuple[I64, NDArray[np.uint8]]],
                  *, point_size: float, shading: str) -> int:
        """Points of ``nodes`` (sorted) in :data:`BUCKETS` clouds by node id; a cloud is sent
        only when its nodes changed or a colour is off by more than a step. Returns bytes."""
        sent, nb, before = 0, *self._bucket_count(prefix, nodes.size)
        for b in range(nb, before):  # fewer layers than before: empty the others
            shown.pop(b, None)
            self._layer_digest.pop(f"{prefix}/b{b}", None)
            self._empty(f"{prefix}/b{b}")
        for b in range(nb):
            mine = nodes % nb == b
            members, c = nodes[mine], colors[mine]
            old = shown.get(b)
            if old is not None and np.array_equal(old[0], members) and not _off(old[1], c).any():
                continue
            shown[b] = (members, c)
            name = f"{prefix}/b{b}"
            self._layer_digest.pop(name, None)
            if members.size == 0:
                self._empty(name)
                continue
            self.server.scene.add_point_cloud(
                name, snap.tcp[members].astype(np.float16), c, point_size=point_size,
                point_shape="circle", precision="float16", point_shading=shading)  # type: ignore[arg-type]
            sent += _cloud_bytes(members.size)
        return sent

    def _draw_edges(self, snap: TreeSnapshot, ids: I64, chosen: int | None,
                    selected: int | None) -> tuple[int, int]:
        shown = np.zeros(snap.size, dtype=bool)
        shown[ids] = True
        child = ids[snap.parent[ids] >= 0]
        child = child[shown[snap.parent[child]] & (snap.visits[child] > 0)]
        ranked = child[np.argsort(-snap.visits[child], kind="stable")]
        top = _sticky(self._edge_set, (ranked,), EDGES)
        self._edge_set = top
        sent, full = 0, _segment_bytes(int(top.size))
        nb, before = self._bucket_count("/tree/edges", top.size)
        for b in range(max(nb, before)):
            into = top[top % nb == b] if b < nb else top[:0]
            sent += self._segments(f"/tree/edges/b{b}", snap, snap.parent[into], into,
                                   (190, 190, 190), 1.5)
        pv = principal_variation(snap)
        cut = next((k for k, n in enumerate(pv) if not shown[n]), len(pv))
        pv = pv[:cut]  # the filters hide its deeper part: no edge into a hidden node
        sent += self._segments("/tree/principal_variation", snap, np.array(pv[:-1]),
                               np.array(pv[1:]), (255, 255, 255), 3.0)
        full += _segment_bytes(len(pv) - 1)
        if chosen is not None and chosen >= 0 and chosen < snap.size:
            sent += self._segments("/tree/chosen", snap, np.array([snap.root]),
                                   np.array([chosen]), GOLD, 7.0)
            full += _segment_bytes(1)
        else:
            self._empty("/tree/chosen")
        a, b_ = _edges_around(snap, shown, selected)
        sent += self._segments("/tree/selected_edges", snap, a, b_, GOLD, 2.5)
        return sent, full + _segment_bytes(a.size)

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
