"""The session a debugger drives: a live planner (:class:`~alp3d_viz.session.planner.
PlannerSession`) or a recording (:class:`~alp3d_viz.session.recorded.RecordedSession`),
behind one Protocol, so the UI is the same for both."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from alp3d_core.config import AgentConfig
from alp3d_core.events import EventSink
from alp3d_core.planning import TreeSnapshot
from alp3d_core.world_models.latent import LatentWorldModel

__all__ = ["GRANULARITIES", "STOPS", "Rewindable", "Session", "SessionStatus", "Waitable"]

# Pause points, finest first. Stepping "one X" runs until the next pause point in STOPS[X]:
# the next X (a simulation step also stops at a cycle end, since greedy agents have none).
GRANULARITIES = ("simulation", "cycle", "action", "step", "episode")
STOPS = {"simulation": ("simulation", "cycle"), "cycle": ("cycle",), "action": ("action",),
         "step": ("step",), "episode": ("episode",)}


@dataclass(frozen=True, slots=True)
class SessionStatus:
    """What the session is doing, for the UI."""

    variant: str
    seed: int
    episode: int
    step: int  # 1..5, 0 before the first
    playing: bool
    finished: bool
    last_point: str  # the pause point reached last
    cycles: int
    simulations: int
    paused_reason: str
    planning_seconds: float = 0.0  # time inside simulations, all episodes of the session
    total_simulations: int = 0  # all episodes of the session


@runtime_checkable
class Session(Protocol):
    """What the debugger's UI asks of a session. Every method is called from the UI thread
    and returns at once; the session's own thread does the work."""

    seed: int
    episode: int

    @property
    def config(self) -> AgentConfig:
        """The settings in force."""
        ...

    def play(self) -> None:
        """Run freely (at the set speed) until paused or a breakpoint fires."""
        ...

    def pause(self, reason: str = "paused") -> None:
        """Stop at the next pause point."""
        ...

    def step(self, granularity: str) -> None:
        """Run to the next pause point of ``granularity`` (one of GRANULARITIES), then pause."""
        ...

    def set_speed(self, actions_per_second: float) -> None:
        """Physical actions per second while playing (0: as fast as possible)."""
        ...

    def configure(self, config: AgentConfig, *, seed: int | None = None,
                  episode: int | None = None) -> None:
        """Apply new settings (a recording refuses, and says so in its status)."""
        ...

    def restart(self, *, seed: int | None = None, episode: int | None = None,
                pause_at_step: int | None = None) -> None:
        """Start the episode over, paused (optionally at the start of a step)."""
        ...

    def attach(self, sink: EventSink, reset: Callable[[], None] | None = None) -> None:
        """Feed events to ``sink``; ``reset`` clears it when the session rewinds."""
        ...

    def snapshot(self) -> tuple[int, TreeSnapshot | None]:
        """(serial, latest tree snapshot); the serial grows with every new snapshot."""
        ...

    def status(self) -> SessionStatus:
        """The session's state."""
        ...

    def latent_model(self) -> LatentWorldModel | None:
        """The learned world model as the agent has it now, or None (another world model,
        or not anchored on a real frame yet). The inspector only reads it."""
        ...

    def close(self) -> None:
        """Stop the session's thread."""
        ...


@runtime_checkable
class Rewindable(Protocol):
    """A session that can also go backwards (a recording)."""

    def step_back(self, granularity: str) -> None:
        """Go back to the previous pause point of ``granularity``."""
        ...


class Waitable:
    """``wait_for`` for sessions (tests and scripts): poll the status until it satisfies a
    predicate."""

    def status(self) -> SessionStatus:
        """The session's state (the session defines it)."""
        raise NotImplementedError

    def wait_for(self, predicate: Callable[[SessionStatus], bool], timeout: float = 30.0) -> bool:
        """Block until the status satisfies ``predicate``; False after ``timeout`` seconds."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate(self.status()):
                return True
            time.sleep(0.01)
        return False
