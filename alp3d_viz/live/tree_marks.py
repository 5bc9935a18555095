"""How the tree's marks are sized and shaped: point sizes that shrink as the tree grows,
edges as rows of dots, and what each mark costs to send."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["DOT_SPACING", "EDGE_DOT_M", "EDGE_RGB", "POINT_M", "PV_DOT_M", "PV_RGB",
           "SIZE_BANDS", "cloud_bytes", "colour_bytes", "dotted", "segment_bytes",
           "size_scale"]

POINT_M = 0.009  # base point size (m): visible at the default zoom
# Points shrink as the tree grows, so that thousands of them do not merge into one blob:
# (largest node count, scale of the point sizes). A tree keeps its scale while it is within
# a quarter of its band, so that a size that wobbles around a bound does not resend it all.
SIZE_BANDS = ((1500, 1.0), (4000, 0.5), (1 << 62, 0.25))
EDGE_DOT_M = 0.0025  # dot size of the top edges (m)
EDGE_RGB = (120, 120, 120)  # darker than the unvisited nodes
PV_DOT_M = 0.006  # dot size of the principal variation and the selected node's edges (m):
# larger than the nodes of a large tree, so that the line shows through them
PV_RGB = (25, 25, 25)  # near black: apart from viridis, the grey nodes and the light floor
DOT_SPACING = 1.5  # dots of an edge are this many dot sizes apart at most


def size_scale(before: float | None, n: int) -> float:
    """The scale of the point sizes for a tree of ``n`` live nodes (see :data:`SIZE_BANDS`),
    kept at ``before`` while ``n`` is within a quarter of that band."""
    lo = 0
    for hi, scale in SIZE_BANDS:
        if scale == before and lo * 0.75 <= n <= hi * 1.25:
            return scale
        lo = hi
    return next(scale for hi, scale in SIZE_BANDS if n <= hi)


def cloud_bytes(n: int, *, one_colour: bool = False) -> int:
    """Bytes of a cloud of n points: float16 positions; uint8 colours, one per point or one
    for the cloud."""
    return n * 3 * 2 + (3 if one_colour else n * 3)


def colour_bytes(n: int) -> int:
    """Bytes of n uint8 colours."""
    return n * 3


def segment_bytes(n: int) -> int:
    """Bytes of n line segments: float32 end points, uint8 colours."""
    return n * 2 * (3 * 4 + 3)


def dotted(a: NDArray[np.float64], b: NDArray[np.float64], spacing: float) -> NDArray[np.float64]:
    """(M, 3) dots along the edges a[i] -> b[i] (N, 3), ``spacing`` apart or closer, the end
    points left out (the nodes are drawn there). In software WebGL every screen-space line
    segment costs milliseconds a frame, so the tree's edges are drawn as points."""
    if len(a) == 0:
        return np.zeros((0, 3))
    per = np.maximum(1, np.ceil(np.linalg.norm(b - a, axis=1) / spacing).astype(np.int64))
    edge = np.repeat(np.arange(len(a)), per)
    step = np.arange(edge.size) - np.repeat(np.cumsum(per) - per, per)
    t = ((step + 1) / (per[edge] + 1))[:, None]
    return a[edge] + t * (b[edge] - a[edge])
