"""Perception from real frames only.

A target is observed when at least ``min_visible_pixels`` of it show in the segmentation of the
current frames together (each frame counted when it shows at least ``min_frame_pixels``): a
target the arm half hides from one camera may be half seen by another. Its centre is estimated
from each such frame alone: the segmented pixels are back-projected with their depth, the
camera intrinsics and the camera's c2w. Those points lie on the sphere's visible cap, whose mean
sits 2/3 of a radius in front of the centre (the mean of sqrt(r^2 - rho^2) over the projected
disk), so the estimate moves that far along the viewing ray.
Estimates of several cameras are fused, weighted by pixel count.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from alp3d_core.frames import SEG_LABELS, Frame, backproject
from alp3d_core.robot.scene import LABELS

__all__ = ["Percept", "perceive"]


@dataclass(frozen=True, slots=True)
class Percept:
    """One target as seen in the current frames."""

    label: str
    position: NDArray[np.float64]  # (3,) world frame, estimated
    pixels: int  # segmented pixels over all cameras
    cameras: tuple[str, ...]  # which cameras saw it
    c2w: NDArray[np.float64]  # (4, 4) pose of the camera that saw most of it


def _estimate(frame: Frame, label: str, min_pixels: int,
              radius: float) -> tuple[NDArray[np.float64], int] | None:
    seg, depth, K = frame.segmentation, frame.depth, frame.intrinsics
    if seg is None or depth is None or K is None:
        return None
    rows, cols = np.nonzero((seg == SEG_LABELS[label]) & (depth > 0))
    if rows.size < min_pixels:
        return None
    return _centre(rows, cols, depth, K, frame, radius)


def _centre(rows: NDArray[np.intp], cols: NDArray[np.intp], depth: NDArray[np.float32],
            K: NDArray[np.float64], frame: Frame, radius: float) -> tuple[NDArray[np.float64], int]:
    pts = backproject(rows, cols, depth[rows, cols].astype(np.float64), K, frame.c2w)
    mean = pts.mean(axis=0)
    ray = mean - frame.c2w[:3, 3]
    ray /= np.linalg.norm(ray)
    return mean + (2.0 / 3.0) * radius * ray, int(rows.size)


def perceive(frames: Iterable[Frame], *, min_pixels: int, radius: float,
             min_frame_pixels: int | None = None) -> dict[str, Percept]:
    """Targets observed in these frames, by label: those with at least ``min_pixels``
    segmented pixels over the frames that each show at least ``min_frame_pixels`` of them
    (by default ``min_pixels``: every frame must pass on its own)."""
    per_frame = min_pixels if min_frame_pixels is None else min(min_frame_pixels, min_pixels)
    frames = list(frames)
    # One histogram per frame tells which labels can pass the pixel threshold at all.
    counts = [np.bincount(f.segmentation.ravel(), minlength=8) if f.segmentation is not None
              else np.zeros(8, dtype=np.int64) for f in frames]
    out: dict[str, Percept] = {}
    for label in LABELS:
        code = SEG_LABELS[label]
        found = [(f, est) for f, n in zip(frames, counts) if n[code] >= per_frame
                 and (est := _estimate(f, label, per_frame, radius)) is not None]
        weights = np.array([n for _, (_, n) in found], dtype=np.float64)
        if not found or weights.sum() < min_pixels:
            continue
        pos = np.sum([p * n for _, (p, n) in found], axis=0) / weights.sum()
        best = found[int(np.argmax(weights))][0]
        out[label] = Percept(label, pos, int(weights.sum()), tuple(f.camera for f, _ in found),
                             best.c2w.copy())
    return out
