"""The event stream: how the planner talks to the outside world.

Every event is a frozen, slotted dataclass of plain values (numbers, strings, tuples and numpy
arrays copied at emit time), never a live planner object. ``to_dict``/``from_dict`` round-trip
each event exactly (arrays travel as dtype, shape and raw bytes), so a recording can be read
back into the same events, and :func:`stream_hash` fingerprints a whole stream.

Sinks (:mod:`alp3d_core.events.sinks`) take events one by one; with no sink attached the
planner builds no event at all. The encoding lives in :mod:`alp3d_core.events.codec`.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from alp3d_core.events.codec import decode_value, event_to_dict

__all__ = [
    "EVENT_TYPES",
    "ActionChosen",
    "AnchorUpdated",
    "Backups",
    "EpisodeEnded",
    "EpisodeStarted",
    "Event",
    "ImaginedFrame",
    "MemoryUpdated",
    "NodeEvaluated",
    "NodeExpanded",
    "Perceived",
    "PlanningEnded",
    "PlanningStarted",
    "RealFrame",
    "RootAdvanced",
    "StatsReset",
    "StepEnded",
    "StepStarted",
    "event_from_dict",
    "stream_hash",
]

F64 = NDArray[np.float64]


class Event:
    """Base of all events. ``kind`` is the stable name used in recordings."""

    __slots__ = ()
    kind: ClassVar[str] = "event"

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict that :func:`event_from_dict` turns back into this event."""
        return event_to_dict(self)


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class EpisodeStarted(Event):
    kind: ClassVar[str] = "episode_started"
    seed: int
    episode: int
    variant: str
    labels: tuple[str, ...]
    targets: F64  # (3, 3) true positions of A, B, C (the debugger draws them as ghosts)
    config_json: str  # every setting that produced the run
    # E3-O's plates, each (x, y, z, nx, ny, nz, radius, half-thickness, step); none on E3.
    obstacles: tuple[tuple[float, ...], ...] = ()


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class EpisodeEnded(Event):
    kind: ClassVar[str] = "episode_ended"
    seed: int
    episode: int
    success: tuple[bool, ...]  # per step, at the run's threshold
    final_distance_m: tuple[float, ...]
    min_distance_m: tuple[float, ...]


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class StepStarted(Event):
    kind: ClassVar[str] = "step_started"
    step: int  # 1..5
    goal_label: str  # "A", "B", "C" or "AB-mid"
    memory_required: bool
    goal_true: F64  # (3,) ground truth, for drawing only; agents never read it


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class StepEnded(Event):
    kind: ClassVar[str] = "step_ended"
    step: int
    success: bool
    final_distance_m: float
    min_distance_m: float
    actions: int
    goal_known: bool  # whether the agent had any estimate of the goal at the end
    contacts: int = 0  # E3-O: physics checks that found the arm touching an obstacle


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class PlanningStarted(Event):
    kind: ClassVar[str] = "planning_started"
    cycle: int
    root: int
    goal: F64  # (3,) the goal the planner plans for (the agent's estimate)
    nodes_alive: int


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class PlanningEnded(Event):
    kind: ClassVar[str] = "planning_ended"
    cycle: int
    root: int
    simulations: int
    nodes_total: int
    nodes_new: int
    best_q: float
    max_depth: int  # deepest node below the root, counted from the root


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class NodeExpanded(Event):
    kind: ClassVar[str] = "node_expanded"
    node: int
    parent: int
    depth: int
    cycle: int
    action: F64  # (7,) joint change from the parent
    q: F64  # (7,) predicted configuration
    c2w: F64  # (4, 4) predicted camera pose = FK(q) @ T_cam_wrist
    tcp: F64  # (3,)


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class NodeEvaluated(Event):
    kind: ClassVar[str] = "node_evaluated"
    node: int
    score: float
    has_frame: bool  # an ImaginedFrame event with this node id carries the pixels
    # E3-O: the motion to this node hits an obstacle, so it scores 0; ``free_score`` is what
    # the scorer gave it (NaN when not blocked).
    blocked: bool = False
    free_score: float = float("nan")


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class ImaginedFrame(Event):
    kind: ClassVar[str] = "imagined_frame"
    node: int
    rgb: NDArray[np.uint8] | None  # (H, W, 3)
    depth: NDArray[np.float32] | None  # (H, W)
    segmentation: NDArray[np.int16] | None  # (H, W)


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class Backups(Event):
    """Every backup of one planning cycle, in simulation order, sent as the cycle ends.

    One event per simulation would cost about as much as the simulation itself, so the
    planner collects them. Each backup adds one visit to every node on its path, so visit
    counts along a path follow from the stream
    (:class:`~alp3d_core.planning.replay.TreeRebuilder` keeps them);
    :func:`~alp3d_core.planning.replay.split_backups` gives one event per simulation."""

    kind: ClassVar[str] = "backups"
    cycle: int
    first_simulation: int  # the planner's running simulation count at the first backup here
    paths: tuple[tuple[int, ...], ...]  # one per simulation, each root first
    values: tuple[float, ...]  # the leaf value backed up along each path

    @property
    def last_simulation(self) -> int:
        """The running simulation count after the last backup here."""
        return self.first_simulation + len(self.paths) - 1


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class StatsReset(Event):
    kind: ClassVar[str] = "stats_reset"
    root: int
    nodes: tuple[int, ...]  # kept nodes whose visits and values start afresh (goal moved)


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class ActionChosen(Event):
    kind: ClassVar[str] = "action_chosen"
    cycle: int
    root: int
    children: tuple[int, ...]
    q: tuple[float, ...]
    visits: tuple[int, ...]
    explore: tuple[float, ...]  # c * sqrt(ln N_root / N_child); inf for unvisited
    total: tuple[float, ...]  # q + explore: the UCB value
    zero: tuple[bool, ...]  # which children are the zero action
    chosen: int  # node id, or -1 when no child could be chosen
    action: F64  # (7,)
    rule: str  # "max-q" (F1), "most-visited" (no F1), "hold", "greedy", "random", "cem", "stay"
    # E3-O, per child: its own (immediate) score, whether its motion hits an obstacle, and the
    # score it would have had without the obstacle (NaN when not blocked). Empty on E3.
    immediate: tuple[float, ...] = ()
    blocked: tuple[bool, ...] = ()
    free_score: tuple[float, ...] = ()


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class RootAdvanced(Event):
    kind: ClassVar[str] = "root_advanced"
    old_root: int
    new_root: int
    nodes_kept: int
    nodes_dropped: int
    depths_reset: bool
    q: F64  # (7,) the new root's configuration: the measured one
    c2w: F64  # (4, 4) its anchor, FK(q)
    tcp: F64  # (3,)
    children_cleared: bool  # after a "hold", the root draws fresh candidates


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class AnchorUpdated(Event):
    kind: ClassVar[str] = "anchor_updated"
    action_index: int  # physical actions so far in the episode
    q_command: F64  # (7,)
    q_measured: F64  # (7,)
    c2w_before: F64  # (4, 4)
    c2w_after: F64  # (4, 4) = FK(q_measured) @ T_cam_wrist (paper Eq. 1)
    tcp: F64  # (3,) FK TCP of q_measured
    contacts: int = 0  # E3-O: physics checks during the action that found an obstacle touched
    penetration_m: float = 0.0  # the deepest of those contacts


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class RealFrame(Event):
    kind: ClassVar[str] = "real_frame"
    camera: str
    c2w: F64  # (4, 4)
    intrinsics: F64  # (3, 3)
    rgb: NDArray[np.uint8] | None
    depth: NDArray[np.float32] | None
    segmentation: NDArray[np.int16] | None


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class Perceived(Event):
    kind: ClassVar[str] = "perceived"
    labels: tuple[str, ...]
    positions: F64  # (k, 3) estimates
    pixels: tuple[int, ...]


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class MemoryUpdated(Event):
    kind: ClassVar[str] = "memory_updated"
    entry: str  # "target" or "step"
    label: str  # target label, or the step's goal label
    position: F64  # (3,)
    c2w: F64  # (4, 4)
    sightings: int  # for targets; the step number for step anchors
    lookup_missed: bool = False  # a memory step asked for a target memory does not hold


EVENT_TYPES: dict[str, type[Event]] = {
    cls.kind: cls for cls in (
        EpisodeStarted, EpisodeEnded, StepStarted, StepEnded, PlanningStarted, PlanningEnded,
        NodeExpanded, NodeEvaluated, ImaginedFrame, Backups, StatsReset, ActionChosen, RootAdvanced,
        AnchorUpdated, RealFrame, Perceived, MemoryUpdated)
}


def event_from_dict(data: dict[str, Any], blob: bytes = b"") -> Event:
    """Rebuild an event from :func:`event_to_dict` output (``blob``: the bytes its arrays
    were appended to, when they were; see :func:`~alp3d_core.events.codec.encode_value`).

    Raises:
        ValueError: the kind is unknown or fields are missing.
    """
    kind = data.get("kind")
    cls = EVENT_TYPES.get(str(kind))
    if cls is None:
        raise ValueError(f"unknown event kind {kind!r}; expected one of {sorted(EVENT_TYPES)}")
    kwargs = {k: decode_value(v, blob) for k, v in data.items() if k != "kind"}
    try:
        return cls(**kwargs)
    except TypeError as exc:
        raise ValueError(f"bad fields for event {kind!r}: {exc}") from exc


def stream_hash(events: Iterable[Event]) -> str:
    """SHA-256 of a canonical serialisation of the events, in order."""
    h = hashlib.sha256()
    for e in events:
        h.update(json.dumps(event_to_dict(e), sort_keys=True, separators=(",", ":")).encode())
        h.update(b"\n")
    return h.hexdigest()
