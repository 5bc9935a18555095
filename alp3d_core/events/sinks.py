"""Sinks: where events go. A sink implements :class:`EventSink`; the planner sends through
an :class:`Emitter`, which builds nothing when no sink listens."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Protocol, runtime_checkable

from alp3d_core.errors import ConformanceError
from alp3d_core.events.types import Event

__all__ = ["BaseSink", "Emitter", "EventSink", "ListSink", "check_sink"]


@runtime_checkable
class EventSink(Protocol):
    """Receives every event, in order. Sinks draw or record; they compute no planner state.

    Capabilities are declared, not guessed: ``wants_frames`` (camera pixels of real frames,
    asked at every observation, so a live view may want them only now and then) and
    ``wants_imagined_frames`` (the pixels of frames the world model imagined). ``close`` ends
    the sink's work (flush a file); the episode's owner calls it. :class:`BaseSink` gives the
    defaults: no pixels, nothing to close.
    """

    @property
    def wants_frames(self) -> bool:
        """Whether real camera pixels should be rendered and sent now."""
        ...

    @property
    def wants_imagined_frames(self) -> bool:
        """Whether imagined frames' pixels should be sent."""
        ...

    def handle(self, event: Event) -> None:
        """Take one event."""
        ...

    def close(self) -> None:
        """No more events will come."""
        ...


class BaseSink:
    """Defaults for :class:`EventSink`: wants no pixels, has nothing to close."""

    wants_frames: bool = False
    wants_imagined_frames: bool = False

    def handle(self, event: Event) -> None:
        """Take one event (override)."""
        raise NotImplementedError

    def close(self) -> None:
        """Nothing to flush."""


def check_sink(sink: object) -> None:
    """Raise :class:`~alp3d_core.errors.ConformanceError` unless ``sink`` implements
    :class:`EventSink` (derive from :class:`BaseSink` for the defaults)."""
    missing = [name for name in ("wants_frames", "wants_imagined_frames", "handle", "close")
               if not hasattr(sink, name)]
    if missing:
        raise ConformanceError(f"{type(sink).__name__} is not an EventSink: it lacks "
                               f"{', '.join(missing)} (derive from alp3d_core.events.BaseSink "
                               "for the defaults)")


class ListSink(BaseSink):
    """Keeps every event in a list (tests, notebooks)."""

    wants_frames = True
    wants_imagined_frames = True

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
        for sink in sinks:
            check_sink(sink)
        self.sinks = tuple(sinks)
        self.active = bool(self.sinks)
        self.emit: Callable[[Event], None] = (
            self.sinks[0].handle if len(self.sinks) == 1 else self._fan_out)

    @property
    def frames_wanted(self) -> bool:
        """Whether any sink wants camera pixels now (asked at every observation: a live view
        may want them only a few times a second)."""
        return any(s.wants_frames for s in self.sinks)

    @property
    def imagined_frames_wanted(self) -> bool:
        """Whether any sink wants the pixels of imagined frames (a recorder may want real
        frames alone)."""
        return any(s.wants_imagined_frames for s in self.sinks)

    def _fan_out(self, event: Event) -> None:
        for s in self.sinks:
            s.handle(event)
