"""The event stream: how the planner talks to the outside world.

``types``: the events, frozen dataclasses of plain values; ``codec``: their lossless plain-data
form; ``sinks``: the :class:`EventSink` Protocol, the :class:`Emitter` the planner sends
through, and a list sink.
"""

from alp3d_core.events.codec import event_to_dict, positional_constructor
from alp3d_core.events.sinks import BaseSink, Emitter, EventSink, ListSink, check_sink
from alp3d_core.events.types import (
    EVENT_TYPES,
    ActionChosen,
    AnchorUpdated,
    Backups,
    EpisodeEnded,
    EpisodeStarted,
    Event,
    ImaginedFrame,
    MemoryUpdated,
    NodeEvaluated,
    NodeExpanded,
    Perceived,
    PlanningEnded,
    PlanningStarted,
    RealFrame,
    RootAdvanced,
    StatsReset,
    StepEnded,
    StepStarted,
    event_from_dict,
    stream_hash,
)

__all__ = [
    "EVENT_TYPES",
    "ActionChosen",
    "AnchorUpdated",
    "Backups",
    "BaseSink",
    "Emitter",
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
    "check_sink",
    "event_from_dict",
    "event_to_dict",
    "positional_constructor",
    "stream_hash",
]
