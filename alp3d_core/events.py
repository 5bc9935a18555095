"""The event stream: how the planner talks to the outside world.

Every event is a frozen, slotted dataclass of plain values (numbers, strings, tuples and numpy
arrays copied at emit time), never a live planner object. ``to_dict``/``from_dict`` round-trip
each event exactly (arrays travel as dtype, shape and raw bytes), so a recording can be read
back into the same events, and :func:`stream_hash` fingerprints a whole stream.

Sinks implement one method, ``handle(event)``. With no sink attached the planner builds no
event at all.
"""

from __future__ import annotations

import base64
import dataclasses
import hashlib
import json
from collections.abc import Callable, Iterable, Sequence
from dataclasses import MISSING, dataclass
from typing import Any, ClassVar, Protocol, TypeVar, runtime_checkable

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "EVENT_TYPES",
    "ActionChosen",
    "AnchorUpdated",
    "Backups",
    "EpisodeEnded",
    "EpisodeStarted",
    "Event",
    "EventSink",
    "ImaginedFrame",
    "ListSink",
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
    "event_to_dict",
    "positional_constructor",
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
    counts along a path follow from the stream (:class:`~alp3d_core.replay.TreeRebuilder`
    keeps them); :func:`~alp3d_core.replay.split_backups` gives one event per simulation."""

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


def _encode(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        arr = np.ascontiguousarray(value)
        data = base64.b64encode(arr.tobytes()).decode()
        return {"__nd__": [arr.dtype.str, list(arr.shape), data]}
    if isinstance(value, tuple):
        return [_encode(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return {"__float__": repr(value)}
    return value


def _decode(value: Any) -> Any:
    if isinstance(value, dict) and "__nd__" in value:
        dtype, shape, data = value["__nd__"]
        return np.frombuffer(base64.b64decode(data), dtype=np.dtype(dtype)).reshape(shape).copy()
    if isinstance(value, dict) and "__float__" in value:
        return float(value["__float__"])
    if isinstance(value, list):
        return tuple(_decode(v) for v in value)
    return value


def event_to_dict(event: Event) -> dict[str, Any]:
    """``{"kind": ..., field: value, ...}`` with arrays encoded losslessly."""
    out: dict[str, Any] = {"kind": event.kind}
    for f in dataclasses.fields(event):  # type: ignore[arg-type]
        out[f.name] = _encode(getattr(event, f.name))
    return out


def event_from_dict(data: dict[str, Any]) -> Event:
    """Rebuild an event from :func:`event_to_dict` output.

    Raises:
        ValueError: the kind is unknown or fields are missing.
    """
    kind = data.get("kind")
    cls = EVENT_TYPES.get(str(kind))
    if cls is None:
        raise ValueError(f"unknown event kind {kind!r}; expected one of {sorted(EVENT_TYPES)}")
    kwargs = {k: _decode(v) for k, v in data.items() if k != "kind"}
    try:
        return cls(**kwargs)
    except TypeError as exc:
        raise ValueError(f"bad fields for event {kind!r}: {exc}") from exc


E = TypeVar("E", bound=Event)


def positional_constructor(cls: type[E]) -> Callable[..., E]:
    """A constructor of the event class ``cls`` that takes its fields positionally, in
    declaration order, and builds the same frozen event as ``cls(**fields)``.

    It exists for the events the planner sends once per node: a frozen
    dataclass's keyword ``__init__`` sets each field through ``object.__setattr__`` and costs
    about 2.5x more, which a sink attached to the planner would otherwise pay millions of times.
    Like the dataclass machinery itself, the constructor is generated as source, so that it is
    one plain function call with a fixed signature.
    """
    fields = dataclasses.fields(cls)  # type: ignore[arg-type]
    namespace: dict[str, Any] = {"_new": object.__new__, "_cls": cls}
    params, body = [], []
    for f in fields:
        if f.default_factory is not MISSING:
            raise TypeError(f"{cls.__name__}.{f.name}: default factories are not supported")
        namespace[f"_set_{f.name}"] = getattr(cls, f.name).__set__  # the slot's own setter
        if f.default is not MISSING:
            namespace[f"_default_{f.name}"] = f.default
            params.append(f"{f.name}=_default_{f.name}")
        else:
            params.append(f.name)
        body.append(f"    _set_{f.name}(obj, {f.name})\n")
    source = (f"def make_{cls.__name__}({', '.join(params)}):\n    obj = _new(_cls)\n"
              + "".join(body) + "    return obj\n")
    exec(source, namespace)  # the source is built above from the field names alone
    made: Callable[..., E] = namespace[f"make_{cls.__name__}"]
    made.__doc__ = f"{cls.__name__}({', '.join(f.name for f in fields)}), positionally."
    return made


def stream_hash(events: Iterable[Event]) -> str:
    """SHA-256 of a canonical serialisation of the events, in order."""
    h = hashlib.sha256()
    for e in events:
        h.update(json.dumps(event_to_dict(e), sort_keys=True, separators=(",", ":")).encode())
        h.update(b"\n")
    return h.hexdigest()


@runtime_checkable
class EventSink(Protocol):
    """Receives every event, in order. Sinks draw or record; they compute no planner state."""

    def handle(self, event: Event) -> None:
        """Take one event."""
        ...


class ListSink:
    """Keeps every event in a list (tests, notebooks)."""

    wants_frames = True

    def __init__(self) -> None:
        self.events: list[Event] = []

    def handle(self, event: Event) -> None:
        """Append the event."""
        self.events.append(event)

    def of(self, cls: type[Event]) -> list[Any]:
        """The events of one type, in order."""
        return [e for e in self.events if isinstance(e, cls)]


class Emitter:
    """Fans events out to sinks. ``active`` is False when nobody listens: callers then skip
    building the event altogether, so planning without sinks costs nothing extra.

    The sinks are fixed at construction; ``emit`` is then the sink's own ``handle`` when there
    is only one (the usual case), which saves a call per event on the planner's hot path."""

    __slots__ = ("active", "emit", "sinks")

    def __init__(self, sinks: Sequence[EventSink] = ()) -> None:
        self.sinks = tuple(sinks)
        self.active = bool(self.sinks)
        self.emit: Callable[[Event], None] = (
            self.sinks[0].handle if len(self.sinks) == 1 else self._fan_out)

    @property
    def frames_wanted(self) -> bool:
        """Whether any sink wants camera pixels now (asked at every observation: a live view
        may want them only a few times a second)."""
        return any(getattr(s, "wants_frames", False) for s in self.sinks)

    @property
    def imagined_frames_wanted(self) -> bool:
        """Whether any sink wants the pixels of imagined frames: its ``wants_imagined_frames``,
        or ``wants_frames`` when it does not say (a recorder may want real frames alone)."""
        return any(getattr(s, "wants_imagined_frames", getattr(s, "wants_frames", False))
                   for s in self.sinks)

    def _fan_out(self, event: Event) -> None:
        for s in self.sinks:
            s.handle(event)
