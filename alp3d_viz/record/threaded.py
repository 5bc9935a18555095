"""A sink that does its work on a thread of its own while the episode goes on.

Much of an episode is MuJoCo stepping and rendering, which release the GIL, so a sink's
Python work on another thread costs the episode little. Events are frozen values: reading
them later, on another thread, is safe.
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor
from typing import ClassVar

from alp3d_core.events import BaseSink, Event

__all__ = ["ThreadedSink"]

_QUIET_WAIT_S = 0.1  # the longest the thread waits for a search to end, per event


class ThreadedSink(BaseSink):
    """Events go to :meth:`translate` on the sink's thread, in the order they came.

    Events of a ``batched`` type (what the planner sends while it searches) only gather until
    the next event of another type, so that the thread wakes once per planning cycle and the
    search is not slowed. :meth:`handle` returns only once an event of a ``barriers`` type has
    been translated (a recorder's step end: the step is on disk). What fails on the thread is
    raised in the caller's thread at its next event, or at :meth:`close`.
    """

    batched: ClassVar[frozenset[type[Event]]] = frozenset()
    barriers: ClassVar[tuple[type[Event], ...]] = ()
    # The thread waits from an event of the first type to one of the second (the planner's
    # search), so that its Python work does not take the GIL from the search.
    quiet: ClassVar[tuple[type[Event], type[Event]] | None] = None

    def __init__(self, thread_name: str) -> None:
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix=thread_name)
        self._batch: list[Event] = []  # not yet handed to the thread
        self._failure: BaseException | None = None
        self._closed = False
        self._loud = threading.Event()  # cleared while the caller is in a quiet stretch
        self._loud.set()

    def translate(self, event: Event) -> None:
        """On the sink's thread: one event."""
        raise NotImplementedError

    def finish(self) -> None:
        """On the sink's thread, after the last event: flush and release."""

    def handle(self, event: Event) -> None:
        """Take one event (translated later, on the sink's thread)."""
        if self._failure is not None:
            raise self._failure
        self._batch.append(event)
        if self.quiet is not None:
            if type(event) is self.quiet[0]:
                self._loud.clear()
            elif type(event) is self.quiet[1]:
                self._loud.set()
        if type(event) in self.batched:
            return
        batch, self._batch = self._batch, []
        done = self._worker.submit(self._run, batch)
        if isinstance(event, self.barriers):
            done.result()
            if self._failure is not None:
                raise self._failure

    def close(self) -> None:
        """Translate what is left, then :meth:`finish`; raises what failed on the thread."""
        if self._closed:
            return
        self._closed = True
        self._loud.set()
        batch, self._batch = self._batch, []
        try:
            self._worker.submit(self._last, batch).result()
        finally:
            self._worker.shutdown()
        if self._failure is not None:
            raise self._failure

    def _run(self, events: list[Event]) -> None:
        if self._failure is not None:
            return
        try:
            for event in events:
                # At most a short wait: a caller whose search never ends (it failed, or it
                # was left unclosed mid-cycle) must not hold the thread, nor the exit, forever.
                self._loud.wait(_QUIET_WAIT_S)  # at once when no search runs
                self.translate(event)
        except BaseException as exc:  # raised in the caller's thread at its next event
            self._failure = exc

    def _last(self, events: list[Event]) -> None:
        self._run(events)
        try:
            self.finish()
        except BaseException as exc:
            if self._failure is None:
                self._failure = exc
