"""Colour maps shared by the live UI and the recordings: a perceptual map for Q-values."""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import NDArray

__all__ = ["BLOCKED", "GOLD", "UNVISITED", "legend_html", "q_colors"]

GOLD = (245, 158, 11)
UNVISITED = (200, 200, 200)  # light: unvisited nodes recede behind the visited ones
BLOCKED = (220, 40, 220)  # E3-O: blocked nodes (magenta: no target or plate has it)


@functools.lru_cache(maxsize=1)
def _viridis() -> NDArray[np.uint8]:
    from matplotlib import colormaps  # noqa: PLC0415 - ~0.3 s to import, used once, cached

    return (colormaps["viridis"](np.linspace(0.0, 1.0, 256))[:, :3] * 255).astype(np.uint8)


def q_colors(q: NDArray[np.float64], lo: float, hi: float) -> NDArray[np.uint8]:
    """(N, 3) uint8 viridis colours of Q in [lo, hi]; NaN (unvisited) is grey."""
    lut = _viridis()
    span = hi - lo if hi > lo else 1.0
    idx = np.clip(((np.nan_to_num(q, nan=lo) - lo) / span * 255).round(), 0, 255).astype(int)
    out = lut[idx].copy()
    out[np.isnan(q)] = UNVISITED
    return out


def legend_html(lo: float, hi: float, title: str = "Q") -> str:
    """A small horizontal colour bar with its range, for a GUI panel."""
    stops = ", ".join(f"rgb{tuple(int(c) for c in _viridis()[i])}" for i in range(0, 256, 32))
    return (f'<div style="font-size:0.8em">{title}<div style="height:10px;border-radius:3px;'
            f'background:linear-gradient(to right, {stops})"></div>'
            f'<div style="display:flex;justify-content:space-between"><span>{lo:.4f}</span>'
            f'<span>{hi:.4f}</span></div></div>')
