"""The search tree in 3D, drawn so that redraw cost follows what changed, not the tree size.

What is drawn (all under ``/tree``):

* every visible node as a point, coloured by Q (viridis on a range that only widens within
  an episode; unvisited light grey), in point clouds of :data:`CHUNK` node ids each. Points
  shrink as the tree grows (:data:`~alp3d_viz.live.tree_marks.SIZE_BANDS`: a quarter of the
  size past 4,000 nodes), so that thousands of nodes read as a haze that the marks below show
  through. Node ids are stable and only grow, so a chunk is sent again only when one of its
  points changed: a planning cycle touches the newest chunks, the chunks of nodes whose Q
  changed and those of nodes the root moved past. A node never moves, so a chunk whose nodes
  are the same sends nothing for colours within :data:`COLOUR_STEP` of what it shows; a node
  whose colour is further off is *patched*: drawn again, a little larger, in its colour, over
  the chunk; a chunk with more than :data:`PATCH_MAX` such nodes sends its colours instead;
* the nodes created in the current cycle as small white points on top (only they are sent);
* E3-O: nodes whose motion hits an obstacle as magenta diamonds (they score 0 and are never
  expanded);
* a *focus* layer of larger points: the most-visited and the highest-Q nodes (at least
  :data:`FOCUS` each), so the busy and the promising regions stand out among thousands;
* edges only where they carry meaning, as rows of dots: the principal variation (near black,
  dots larger than a large tree's nodes), the edges into the most-visited nodes (at least
  :data:`EDGES`, small grey dots), and around the selected node its parent and children
  (gold); the chosen action is one solid gold line. In software WebGL every screen-space line
  segment costs milliseconds in every frame (128 of them about 0.7 s a frame here); points
  are nearly free.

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
from alp3d_viz.live.tree_marks import (
    DOT_SPACING,
    EDGE_DOT_M,
    EDGE_RGB,
    POINT_M,
    PV_DOT_M,
    PV_RGB,
    SIZE_BANDS,
    cloud_bytes,
    colour_bytes,
    dotted,
    segment_bytes,
    size_scale,
)
from alp3d_viz.live.tree_query import (
    TreeOptions,
    edges_around,
    focus_nodes,
    line_shown,
    pick_node,
    principal_variation,
    top_edges,
    visible_nodes,
)

__all__ = ["BUCKETS", "CHUNK", "COLOUR_STEP", "EDGES", "FOCUS", "PATCH_MAX", "SIZE_BANDS",
           "DrawStats", "TreeOptions", "TreeView", "dotted", "pick_node", "principal_variation",
           "size_scale", "visible_nodes"]

CHUNK = 128  # node ids per base point cloud
FOCUS = 128  # most-visited and highest-Q nodes drawn large
EDGES = 128  # edges into the most-visited nodes
BUCKETS = 64  # at most this many layers for the focus points, edges and patches, by node id
PATCH_MAX = CHUNK // 8  # more recoloured nodes than this in a chunk: it sends its colours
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


def _split_count(before: int, n: int) -> int:
    """How many layers to split ``n`` items of a layer into: about two items a layer, a power
    of two up to :data:`BUCKETS`, kept while within a factor of two of that (a layer whose size
    wobbles is not reshuffled each time). A change of the count resends the layer whole."""
    want = min(BUCKETS, 1 << max(0, (max(n, 1) // 2).bit_length() - 1))
    return before if want // 2 <= before <= want * 2 else want


def _widened(seen: tuple[float, float] | None,
             q: NDArray[np.float64]) -> tuple[float, float] | None:
    """The range ``seen`` widened to hold the finite values of ``q``."""
    finite = q[np.isfinite(q)]
    if not finite.size:
        return seen
    lo, hi = float(finite.min()), float(finite.max())
    return (lo, hi) if seen is None else (min(lo, seen[0]), max(hi, seen[1]))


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
        self._scale: float | None = None  # of the point sizes now (see size_scale)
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
                self._empty(f"{prefix}/b{b}", again=True)
        self._layer_digest.clear()
        self._focus_set = self._edge_set = np.zeros(0, dtype=np.int64)
        self._focus_shown.clear()
        self._patches_shown.clear()
        self._nb.clear()
        self._q_seen = None
        self._scale = None

    def draw(self, snap: TreeSnapshot, opts: TreeOptions, chosen: int | None,
             selected: int | None = None) -> DrawStats:
        """Redraw from a snapshot, sending only what changed."""
        ids = visible_nodes(snap, opts)
        scale = size_scale(self._scale, int(np.count_nonzero(snap.alive)))  # not filtered
        if scale != self._scale and self._scale is not None:  # every point is redrawn
            q_seen = self._q_seen
            self.reset()
            self._q_seen = q_seen
        self._scale = scale
        size = POINT_M * scale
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
                    sent += colour_bytes(hi - lo)
                    chunks_sent += 1
                    off[:] = False
                patched.append(members[off])
                patch_cols.append(cols[off])
                continue
            handle = self.server.scene.add_point_cloud(  # replaces the chunk's old cloud
                f"/tree/nodes/c{k}", snap.tcp[members].astype(np.float16), cols,
                point_size=size, point_shape="circle", precision="float16",
                point_shading="flat")
            self._chunks[k] = (who, cols, handle)
            sent += cloud_bytes(hi - lo)
            chunks_sent += 1
        for k in set(self._chunks) - wanted:
            self._chunks.pop(k)[2].remove()
        sent += self._bucketed(
            "/tree/patches", snap, np.concatenate([np.zeros(0, np.int64), *patched]),
            np.concatenate([np.zeros((0, 3), np.uint8), *patch_cols]), self._patches_shown,
            point_size=size * 1.2, shading="flat")
        layers_sent, layers_full = self._layers(snap, ids, colors, chosen, selected, size)
        # What sending everything would cost: every chunk and every layer in full.
        full = cloud_bytes(ids.size) + layers_full
        self.last = DrawStats(int(ids.size), chunks_sent, len(wanted), sent + layers_sent, full)
        return self.last

    def _layers(self, snap: TreeSnapshot, ids: I64, colors: NDArray[np.uint8],
                chosen: int | None, selected: int | None, size: float) -> tuple[int, int]:
        """The layers over the chunks: focus, new and blocked nodes, edges, with ``size`` the
        base point size. Returns (bytes sent, bytes of all of them in full)."""
        sent, full = self._draw_focus(snap, ids, colors, size)
        new = ids[snap.created_cycle[ids] == snap.cycle]
        if 0 < new.size <= ids.size // 2:  # when most nodes are new, marking them says nothing
            pts = snap.tcp[new].astype(np.float16)
            full += cloud_bytes(new.size, one_colour=True)
            if not self._unchanged("/tree/new", pts):
                self.server.scene.add_point_cloud(
                    "/tree/new", pts, (255, 255, 255), point_size=size * 0.45,
                    point_shape="circle", precision="float16", point_shading="flat")
                sent += cloud_bytes(new.size, one_colour=True)
        else:
            self._empty("/tree/new")
        blocked = ids[snap.blocked[ids]]
        if blocked.size:
            pts = snap.tcp[blocked].astype(np.float16)
            full += cloud_bytes(blocked.size, one_colour=True)
            if not self._unchanged("/tree/blocked", pts):
                self.server.scene.add_point_cloud(
                    "/tree/blocked", pts, BLOCKED, point_size=size * 2.2,
                    point_shape="diamond", precision="float16", point_shading="flat")
                sent += cloud_bytes(blocked.size, one_colour=True)
        else:
            self._empty("/tree/blocked")
        edges_sent, edges_full = self._draw_edges(snap, ids, chosen, selected)
        return sent + edges_sent, full + edges_full

    def _colors(self, snap: TreeSnapshot, ids: I64) -> NDArray[np.uint8]:
        """Q colours on a range that only widens within an episode, so that one new value
        does not recolour (and resend) every chunk."""
        q = snap.q_value[ids]
        self._q_seen = _widened(self._q_seen, q)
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

    def _empty(self, name: str, *, again: bool = False) -> int:
        """Layer ``name`` shows nothing (``again``: even if it was emptied before). Returns 0,
        the bytes of array payload that costs."""
        if again:
            self._layer_digest.pop(name, None)
        if not self._unchanged(name):
            self.server.scene.add_frame(name, show_axes=False)
        return 0

    def _draw_focus(self, snap: TreeSnapshot, ids: I64, colors: NDArray[np.uint8],
                    size: float) -> tuple[int, int]:
        focus = self._focus_set = focus_nodes(snap, ids, self._focus_set, FOCUS)
        cols = colors[np.searchsorted(ids, focus)]
        sent = self._bucketed("/tree/focus", snap, focus, cols, self._focus_shown,
                              point_size=max(size * 2.2, POINT_M), shading="gradient")
        return sent, cloud_bytes(focus.size)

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
            self._empty(f"{prefix}/b{b}", again=True)
        for b in range(nb):
            mine = nodes % nb == b
            members, c = nodes[mine], colors[mine]
            old = shown.get(b)
            if old is not None and np.array_equal(old[0], members) and not _off(old[1], c).any():
                continue
            shown[b] = (members, c)
            name = f"{prefix}/b{b}"
            self._layer_digest.pop(name, None)  # the cloud below is not digested
            if members.size == 0:
                self._empty(name)
                continue
            self.server.scene.add_point_cloud(
                name, snap.tcp[members].astype(np.float16), c, point_size=point_size,
                point_shape="circle", precision="float16", point_shading=shading)  # type: ignore[arg-type]
            sent += cloud_bytes(members.size)
        return sent

    def _draw_edges(self, snap: TreeSnapshot, ids: I64, chosen: int | None,
                    selected: int | None) -> tuple[int, int]:
        shown = np.zeros(snap.size, dtype=bool)
        shown[ids] = True
        top = self._edge_set = top_edges(snap, ids, shown, self._edge_set, EDGES)
        nb, before = self._bucket_count("/tree/edges", top.size)
        dots = [self._dots(f"/tree/edges/b{b}", snap, snap.parent[into], into, EDGE_RGB,
                           EDGE_DOT_M)
                for b in range(max(nb, before))
                for into in [top[top % nb == b] if b < nb else top[:0]]]
        dots.append(self._dots("/tree/principal_variation", snap, *line_shown(snap, shown),
                               PV_RGB, PV_DOT_M))
        dots.append(self._dots("/tree/selected_edges", snap,
                               *edges_around(snap, shown, selected), GOLD, PV_DOT_M))
        sent, full = sum(d[0] for d in dots), sum(d[1] for d in dots)
        if chosen is not None and chosen >= 0 and chosen < snap.size:
            # One solid line: the decision itself (a single segment costs little).
            pts = snap.tcp[[snap.root, chosen]][None].astype(np.float32)
            if not self._unchanged("/tree/chosen", pts):
                self.server.scene.add_line_segments("/tree/chosen", pts, GOLD, thickness=7.0,
                                                    thickness_units="screen")
                sent += segment_bytes(1)
            full += segment_bytes(1)
        else:
            self._empty("/tree/chosen")
        return sent, full

    def _dots(self, name: str, snap: TreeSnapshot, a: I64, b: I64,
              color: tuple[int, int, int], size: float) -> tuple[int, int]:
        """Edges a -> b as rows of dots (see :func:`dotted`). Returns (bytes sent, bytes of
        the layer in full)."""
        if a.size == 0:
            return self._empty(name), 0
        pts = dotted(snap.tcp[a], snap.tcp[b], size * DOT_SPACING).astype(np.float16)
        full = cloud_bytes(len(pts), one_colour=True)
        if self._unchanged(name, pts, np.array(color)):
            return 0, full
        self.server.scene.add_point_cloud(name, pts, color, point_size=size,
                                          point_shape="circle", precision="float16",
                                          point_shading="flat")
        return full, full
