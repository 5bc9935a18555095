"""The debugger's event sink: keeps the latest drawable facts, fires breakpoints.

It computes no planner state: it remembers what the events said (targets, anchor, frames,
percepts, memory, the last choice, step results) so that the drawing thread can show it.
``handle`` is called on the planner thread and only stores references under a lock; all
drawing happens elsewhere, throttled.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from collections import OrderedDict, defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from alp3d_core.e3.protocol import targets_hidden_during
from alp3d_core.events import (
    ActionChosen,
    AnchorUpdated,
    EpisodeEnded,
    EpisodeStarted,
    Event,
    ImaginedFrame,
    MemoryUpdated,
    Perceived,
    PlanningEnded,
    PlanningStarted,
    RealFrame,
    StepEnded,
    StepStarted,
)

__all__ = ["BREAKPOINTS", "ViewState"]

BREAKPOINTS = {
    "step_failed": "a step fails",
    "zero_action": "the chosen action is the zero action",
    "flat_q": "all root children have equal Q",
    "memory_miss": "a memory lookup misses",
}


@dataclass
class _Episode:
    seed: int = 0
    episode: int = 0
    variant: str = ""
    labels: tuple[str, ...] = ()
    targets: NDArray[np.float64] | None = None
    obstacles: tuple[tuple[float, ...], ...] = ()  # E3-O plates (Obstacle.row() each)
    contacts: int = 0  # E3-O: physics checks in the episode that found a plate touched
    step: int = 0
    goal_label: str = ""
    goal_true: NDArray[np.float64] | None = None
    memory_required: bool = False
    occluded: set[str] = field(default_factory=set)
    trajectory: list[tuple[NDArray[np.float64], int, bool]] = field(default_factory=list)
    anchor_c2w: NDArray[np.float64] | None = None
    q_measured: NDArray[np.float64] | None = None
    perceived: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    remembered: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    steps: list[StepEnded] = field(default_factory=list)
    last_choice: ActionChosen | None = None
    last_planning: PlanningEnded | None = None
    planning_goal: NDArray[np.float64] | None = None  # (3,) the goal the planner plans for
    actions: int = 0
    # What identifies the episode's tree: the same key means the same node ids mean the same
    # nodes (runs are deterministic); another key means another tree.
    key: tuple[object, ...] = ()


def _copy_episode(ep: _Episode) -> _Episode:
    """A copy whose containers are its own (their contents are immutable)."""
    return dataclasses.replace(ep, occluded=set(ep.occluded), trajectory=list(ep.trajectory),
                               perceived=dict(ep.perceived), remembered=dict(ep.remembered),
                               steps=list(ep.steps))


class ViewState:
    """Event sink for the live UI. ``version`` grows whenever something drawable changed."""

    def __init__(self, on_break: Callable[[str], None] | None = None,
                 max_imagined: int = 4000, frame_interval_s: float = 0.3) -> None:
        self._lock = threading.Lock()
        self.version = 0
        self.ep = _Episode()
        self.frames: dict[str, RealFrame] = {}
        self.imagined: OrderedDict[int, ImaginedFrame] = OrderedDict()
        self._max_imagined = max_imagined
        # variant -> list of per-episode step success tuples, for the session's chart.
        self.history: dict[str, list[tuple[bool, ...]]] = defaultdict(list)
        self.breakpoints = dict.fromkeys(BREAKPOINTS, False)
        self.on_break = on_break
        self.last_break = ""
        self.frame_interval_s = frame_interval_s
        self._last_frame_t = -math.inf

    @property
    def wants_frames(self) -> bool:
        """Camera pixels a few times a second: a person cannot follow more, and rendering them
        costs more than planning. (So with this sink attached, which observations carry
        RealFrame events depends on timing; nothing else in the stream does.)"""
        return time.monotonic() - self._last_frame_t >= self.frame_interval_s

    @property
    def wants_imagined_frames(self) -> bool:
        """Imagined frames' pixels with the real ones: the inspector shows them per node."""
        return self.wants_frames

    def close(self) -> None:
        """Nothing to flush: the view only keeps the latest facts."""

    def reset(self) -> None:
        """Forget everything (a recording is about to be replayed from its start)."""
        with self._lock:
            self.ep = _Episode()
            self.frames.clear()
            self.imagined.clear()
            self.history.clear()
            self.version += 1

    def checkpoint(self) -> tuple[Any, ...]:
        """A copy of what the events built so far, for :meth:`restore` (a recording's
        keyframes). Event arrays are never written to, so they are shared, not copied."""
        with self._lock:
            return (_copy_episode(self.ep), dict(self.frames), OrderedDict(self.imagined),
                    {k: list(v) for k, v in self.history.items()})

    def restore(self, state: tuple[Any, ...]) -> None:
        """Go back to a :meth:`checkpoint` (it stays valid for another restore)."""
        ep, frames, imagined, history = state
        with self._lock:
            self.ep = _copy_episode(ep)  # a new object: the UI sees another episode state
            self.frames, self.imagined = dict(frames), OrderedDict(imagined)
            self.history = defaultdict(list, {k: list(v) for k, v in history.items()})
            self.version += 1

    def _fire(self, name: str, detail: str) -> None:
        if self.breakpoints.get(name) and self.on_break is not None:
            self.last_break = f"breakpoint: {BREAKPOINTS[name]} ({detail})"
            self.on_break(self.last_break)

    def handle(self, event: Event) -> None:
        """Store what the event says (planner thread)."""
        fire: tuple[str, str] | None = None
        with self._lock:
            ep = self.ep
            if isinstance(event, EpisodeStarted):
                self.ep = _Episode(seed=event.seed, episode=event.episode,
                                   variant=event.variant, labels=event.labels,
                                   targets=event.targets, obstacles=event.obstacles,
                                   key=(event.seed, event.episode, event.config_json))
                self.imagined.clear()
            elif isinstance(event, StepStarted):
                ep.step, ep.goal_label = event.step, event.goal_label
                ep.goal_true, ep.memory_required = event.goal_true, event.memory_required
            elif isinstance(event, AnchorUpdated):
                ep.anchor_c2w, ep.q_measured = event.c2w_after, event.q_measured
                ep.trajectory.append((event.tcp, ep.step, ep.memory_required))
                ep.actions = event.action_index
                ep.contacts += event.contacts
            elif isinstance(event, RealFrame):
                self.frames[event.camera] = event
                self._last_frame_t = time.monotonic()
            elif isinstance(event, Perceived):
                ep.perceived = {k: event.positions[i] for i, k in enumerate(event.labels)}
            elif isinstance(event, MemoryUpdated):
                if event.entry == "target":
                    ep.remembered[event.label] = event.position
                elif event.lookup_missed:
                    fire = ("memory_miss", f"no memory of {event.label}")
            elif isinstance(event, ActionChosen):
                ep.last_choice = event
                if event.chosen >= 0 and event.zero and event.root >= 0:
                    k = event.children.index(event.chosen)
                    if event.zero[k]:
                        fire = ("zero_action", f"node {event.chosen}")
                finite = [q for q in event.q if not math.isnan(q)]
                if len(finite) > 1 and max(finite) - min(finite) < 1e-12:
                    fire = ("flat_q", f"Q = {finite[0]:.4f} for all {len(finite)} children")
            elif isinstance(event, PlanningStarted):
                ep.planning_goal = event.goal
            elif isinstance(event, PlanningEnded):
                ep.last_planning = event
            elif isinstance(event, StepEnded):
                ep.steps.append(event)
                ep.occluded |= set(targets_hidden_during(event.step + 1))
                if not event.success:
                    fire = ("step_failed", f"step {event.step}, "
                            f"{event.final_distance_m * 100:.1f} cm from the goal")
            elif isinstance(event, EpisodeEnded):
                self.history[ep.variant].append(event.success)
            elif isinstance(event, ImaginedFrame):
                self.imagined[event.node] = event
                while len(self.imagined) > self._max_imagined:
                    self.imagined.popitem(last=False)
            else:
                return
            self.version += 1
        if fire is not None:
            self._fire(*fire)


    def read(self) -> tuple[int, _Episode, dict[str, RealFrame]]:
        """(version, episode facts, latest real frames) for drawing."""
        with self._lock:
            return self.version, self.ep, dict(self.frames)

    def imagined_frame(self, node: int) -> ImaginedFrame | None:
        """The imagined frame recorded for a node during planning, if any."""
        with self._lock:
            return self.imagined.get(node)

    def step_success_table(self) -> dict[str, list[float]]:
        """Variant -> per-step success rate over the episodes finished this session."""
        with self._lock:
            return {v: np.mean(np.array(rows, dtype=float), axis=0).tolist()
                    for v, rows in self.history.items() if rows}
