"""A depth-blind semantic scorer, standing in for the paper's VLM term and sharing its
blindness: it measures the 2D overlap of the gripper and the goal target in the rendered
segmentation and never looks at depth, so a gripper hovering 15 cm above a target, aligned
with it, scores as high as one touching it."""

from __future__ import annotations

import math

import numpy as np

from alp3d_core.errors import ConformanceError
from alp3d_core.frames import SEG_LABELS, Frame, project
from alp3d_core.scorers.base import Goal

__all__ = ["SemanticScorer"]


class SemanticScorer:
    """Depth-blind 2D overlap of the gripper's footprint and the goal target.

    The footprint is a disk around the TCP's projection in the image, of radius
    ``footprint_frac`` of the image height: where the fingers close. The score is the share of
    the footprint covered by the goal target's pixels; a target in view but off the footprint
    scores up to 0.5 by how close it is in the image. Without a labelled goal (the midpoint of
    step 5) there is nothing to look for and the score is 0: a flat landscape, as the paper saw
    with Florence-2.
    """

    needs_pixels = True

    def __init__(self, footprint_frac: float = 0.06) -> None:
        self.footprint_frac = footprint_frac

    def score(self, frame: Frame, goal: Goal) -> float:
        """Semantic score in [0, 1] from the frame's segmentation."""
        seg, K = frame.segmentation, frame.intrinsics
        if seg is None or K is None:
            raise ConformanceError("SemanticScorer needs frames with a segmentation and "
                                   "intrinsics; use world_model='mujoco'")
        if goal.label is None or goal.label not in SEG_LABELS:
            return 0.0
        mask = seg == SEG_LABELS[goal.label]
        if not mask.any():
            return 0.0
        h, w = seg.shape
        rows, cols, depth = project(frame.tcp[None, :], K, frame.c2w)
        r0, c0 = float(rows[0]), float(cols[0])
        if not (depth[0] > 0 and np.isfinite(r0)):
            r0, c0 = h / 2 - 0.5, w / 2 - 0.5
        radius = max(1.0, self.footprint_frac * h)
        rr, cc = np.ogrid[:h, :w]
        disk = (rr - r0) ** 2 + (cc - c0) ** 2 <= radius**2
        coverage = float(np.count_nonzero(mask & disk)) / max(1, int(np.count_nonzero(disk)))
        if coverage > 0:
            return 0.5 + 0.5 * coverage
        tr, tc = np.nonzero(mask)
        dist = math.hypot(float(tr.mean()) - r0, float(tc.mean()) - c0)
        return 0.5 * math.exp(-((dist / (0.25 * h)) ** 2))
