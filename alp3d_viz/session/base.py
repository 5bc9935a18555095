"""The session a debugger drives: a live planner (:class:`~alp3d_viz.session.planner.
PlannerSession`) or a recording (:class:`~alp3d_viz.session.recorded.RecordedSession`),
behind one Protocol, so the UI is the same for both."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from alp3d_core.config import AgentConfig, MCTSConfig
from alp3d_core.events import EventSink
from alp3d_core.planning import TreeSnapshot
from alp3d_core.world_models.latent import LatentWorldModel

__all__ = ["GRANULARITIES", "STOPS", "PointCounts", "Rewindable", "Session", "SessionStatus",
           "Waitable", "change_message", "cycle_budget", "settings_change"]

# Pause points, finest first. Stepping "one X" runs until the next pause point in STOPS[X]:
# the next X (a simulation step also stops at a cycle end, since greedy agents have none).
GRANULARITIES = ("simulation", "cycle", "action", "step", "episode")
STOPS = {"simulation": ("simulation", "cycle"), "cycle": ("cycle",), "action": ("action",),
         "step": ("step",), "episode": ("episode",)}


@dataclass
class PointCounts:
    """What a session counts at pause points: this episode's and the session's (a live run
    counts as it goes; a recording counts once, for every position)."""

    cycles: int = 0
    simulations: int = 0
    total_simulations: int = 0  # all episodes of the session
    in_cycle: bool = False
    cycle_simulations: int = 0  # of the current (or last) cycle

    def count(self, point: str) -> None:
        """One more pause point."""
        if point == "simulation":
            if not self.in_cycle:
                self.in_cycle, self.cycle_simulations = True, 0
            self.cycle_simulations += 1
            self.simulations += 1
            self.total_simulations += 1
        elif point == "cycle":
            self.cycles += 1
            self.in_cycle = False

    def new_episode(self) -> None:
        """Counts of an episode start afresh; the session's go on."""
        self.cycles = self.simulations = self.cycle_simulations = 0
        self.in_cycle = False


def cycle_budget(mcts: MCTSConfig) -> int:
    """Simulations per planning cycle in force, for the status line (0: a wall-clock budget)."""
    return 0 if mcts.budget_seconds is not None else mcts.budget_sims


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
    running: bool = False  # working towards the next stop (playing or stepping)
    planning: bool = False  # inside a planning cycle
    cycle_simulations: int = 0  # simulations of the current (or last) cycle
    budget: int = 0  # simulations per cycle in force (0: a wall-clock budget)
    node_cap: int = 0  # the tree stops growing at this many nodes (0: no cap known)
    position: str = ""  # where a recording stands ("event 93 of 1407"); "" for a live run


@runtime_checkable
class Session(Protocol):
    """What the debugger's UI asks of a session. Every method is called from the UI thread
    and returns at once; the session's own thread does the work."""

    seed: int
    episode: int
    # Called (from any thread) when the session reaches a stop, its state published: a UI
    # redraws then rather than at its next tick.
    on_point: Callable[[], None] | None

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
                  episode: int | None = None) -> str:
        """Apply new settings; returns one line saying what happened (whether the episode
        restarts, and why; a recording refuses)."""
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
    """A session that can also go backwards and jump anywhere (a recording). Positions count
    events applied, from 0 (the start) to ``length`` (the end)."""

    position: int
    length: int

    def step_back(self, granularity: str) -> None:
        """Go back to the previous pause point of ``granularity``."""
        ...

    def seek(self, position: int) -> None:
        """Show the state after the first ``position`` events."""
        ...

    def marks(self) -> tuple[tuple[int, str], ...]:
        """Positions worth a tick on a scrub bar, with their labels (E3 step starts)."""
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


def settings_change(old: AgentConfig, new: AgentConfig, seed: tuple[int, int | None],
                    episode: tuple[int, int | None]) -> tuple[list[str], list[str]]:
    """What a change of settings does: (the changes that restart the episode, the planner
    settings that change in place). ``seed`` and ``episode`` are (running, asked or None)."""
    restart = [f.name for f in dataclasses.fields(AgentConfig)
               if f.name != "mcts" and getattr(old, f.name) != getattr(new, f.name)]
    for name, (now, asked) in (("seed", seed), ("episode", episode)):
        if asked is not None and asked != now:
            restart.append(f"{name} {now} -> {asked}")
    planner = [f.name for f in dataclasses.fields(MCTSConfig)
               if getattr(old.mcts, f.name) != getattr(new.mcts, f.name)]
    return restart, planner


def change_message(restart: list[str], planner: list[str], seed: int, episode: int) -> str:
    """One line for the user: whether the episode restarted and why, or what goes on."""
    if restart:
        return f"restarted seed {seed} episode {episode}: {', '.join(restart)} changed"
    if planner:
        return (f"{', '.join(planner)} changed: in force from the next planning cycle; the "
                "episode goes on")
    return "nothing changed"
