"""Anchor memory: 3D-ALP's persistent scene memory, in the world frame.

Every perceived target position is stored with the c2w it was seen from; repeated sightings
are fused by a running mean (perception noise averages out). At the end of each step the c2w
(and TCP) reached is stored with that step's goal. Nothing here resets on occlusion: a target
that stops appearing keeps its last fused position.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from alp3d_core.perception.detect import Percept

__all__ = ["AnchorMemory", "StepAnchor", "TargetAnchor"]


@dataclass(slots=True)
class TargetAnchor:
    """Where a target was seen, fused over sightings."""

    label: str
    position: NDArray[np.float64]  # (3,) running mean of the estimates
    c2w: NDArray[np.float64]  # (4, 4) the camera pose of the latest sighting
    sightings: int = 1


@dataclass(frozen=True, slots=True)
class StepAnchor:
    """The anchor reached at the end of a step, stored with that step's goal."""

    step: int
    goal_label: str | None
    goal_position: NDArray[np.float64]  # (3,) as the agent believed it
    c2w: NDArray[np.float64]  # (4, 4)
    tcp: NDArray[np.float64]  # (3,)
    q: NDArray[np.float64]  # (7,) the measured configuration that reached this anchor


@dataclass(slots=True)
class AnchorMemory:
    """World-frame anchors that survive occlusion."""

    targets: dict[str, TargetAnchor] = field(default_factory=dict)
    steps: list[StepAnchor] = field(default_factory=list)

    def update(self, percepts: dict[str, Percept]) -> list[TargetAnchor]:
        """Fuse the current percepts; returns the anchors that changed."""
        changed = []
        for label, p in percepts.items():
            a = self.targets.get(label)
            if a is None:
                a = TargetAnchor(label, p.position.copy(), p.c2w.copy())
                self.targets[label] = a
            else:
                a.sightings += 1
                a.position = a.position + (p.position - a.position) / a.sightings
                a.c2w = p.c2w.copy()
            changed.append(a)
        return changed

    def lookup(self, label: str) -> NDArray[np.float64] | None:
        """The remembered position (3,) of a target, or None if it was never seen."""
        a = self.targets.get(label)
        return None if a is None else a.position.copy()

    def store_step(self, anchor: StepAnchor) -> None:
        """Remember where a step ended."""
        self.steps.append(anchor)

    def belief(self) -> dict[str, NDArray[np.float64]]:
        """Label -> remembered position (3,), for world models."""
        return {k: a.position.copy() for k, a in self.targets.items()}
