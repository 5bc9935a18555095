"""A recorded episode as a session the debugger can drive, forwards and backwards.

It offers the same commands as :class:`~alp3d_viz.session.planner.PlannerSession` (play, pause,
step at every granularity, restart) plus :meth:`RecordedSession.step_back`, by feeding the
recording's events to the UI's sinks and rebuilding the tree from them
(:class:`~alp3d_core.planning.replay.TreeRebuilder`).

Jumps (back steps, the scrub bar) start from the nearest *keyframe* at or before the target,
not from the start: on its first way forward the session keeps, at a planning cycle's end
at least :data:`KEYFRAME_EVERY` events after the last one, a copy of the rebuilt tree and of
each sink's state (sinks that offer ``checkpoint()``/``restore()``, as the debugger's view
state does). A jump then costs one keyframe plus the events after it. A sink without those
methods, or the learned world model's latent reference, makes jumps replay from the start.
"""

from __future__ import annotations

import bisect
import copy
import json
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from alp3d_core.config import AgentConfig, SceneConfig, config_from_dict
from alp3d_core.events import (
    ActionChosen,
    AnchorUpdated,
    Backups,
    EpisodeEnded,
    EpisodeStarted,
    Event,
    EventSink,
    RealFrame,
    StepEnded,
    StepStarted,
)
from alp3d_core.planning import TreeRebuilder, TreeSnapshot, split_backups
from alp3d_core.robot import build_scene
from alp3d_core.world_models.latent import LatentWorldModel, load_latent_world_model
from alp3d_viz.session.base import (
    GRANULARITIES,
    STOPS,
    PointCounts,
    SessionStatus,
    Waitable,
    cycle_budget,
)

__all__ = ["KEYFRAME_EVERY", "RecordedSession", "point_of"]

KEYFRAME_EVERY = 400  # events at least between two keyframes


@dataclass(frozen=True)
class _Keyframe:
    position: int  # events applied
    episode: int
    tree: TreeRebuilder
    sinks: tuple[Any, ...]  # one checkpoint per attached sink


def point_of(event: Event) -> str | None:
    """The pause point an event closes, if any."""
    if isinstance(event, Backups):
        return "simulation"
    if isinstance(event, ActionChosen):
        return "cycle"
    if isinstance(event, AnchorUpdated):
        return "action"
    if isinstance(event, StepEnded):
        return "step"
    if isinstance(event, EpisodeEnded):
        return "episode"
    return None


def _notify(callback: Callable[[], None] | None) -> None:
    if callback is not None:
        callback()


def _marks_of(events: Sequence[Event]) -> tuple[tuple[int, str], ...]:
    """Where each E3 step of ``events`` starts (the position after its StepStarted), labelled
    by its step number; with several episodes, where each starts instead (at most 40)."""
    if len({e.episode for e in events if isinstance(e, EpisodeStarted)}) > 1:
        out = [(i, f"e{e.episode}") for i, e in enumerate(events)
               if isinstance(e, EpisodeStarted)]
        return tuple(out[:: max(1, len(out) // 40 + (len(out) % 40 > 0))])
    return tuple((i + 1, str(e.step)) for i, e in enumerate(events)
                 if isinstance(e, StepStarted))[:40]


def _counts_at(events: Sequence[Event], points: Sequence[str | None]) -> np.ndarray:
    """The status line's counters at every position (row = events applied): cycles,
    simulations, the simulations of the last or current cycle, all simulations, and whether
    a cycle is under way; counted as a live session counts them (per episode)."""
    counts = PointCounts()
    out = np.zeros((len(events) + 1, 5), dtype=np.int64)
    for i, (e, p) in enumerate(zip(events, points)):
        if isinstance(e, EpisodeStarted):
            counts.new_episode()
        if p:
            counts.count(p)
        out[i + 1] = (counts.cycles, counts.simulations, counts.cycle_simulations,
                      counts.total_simulations, counts.in_cycle)
    return out


class RecordedSession(Waitable):
    """Plays a list of events into sinks under UI commands."""

    def __init__(self, events: Sequence[Event], keyframe_every: int = KEYFRAME_EVERY) -> None:
        # A cycle's backups arrive as one event; split them so that stepping (and positions)
        # go simulation by simulation, as in the live debugger.
        self.events: list[Event] = [x for e in events for x in (
            split_backups(e) if isinstance(e, Backups) and len(e.paths) > 1 else (e,))]
        starts = [e for e in self.events if isinstance(e, EpisodeStarted)]
        if not starts:
            raise ValueError("the recording has no episode start")
        self._first = starts[0]
        cfg = json.loads(self._first.config_json)["agent"]
        self._config = config_from_dict(AgentConfig, cfg)
        self.seed, self.episode = self._first.seed, self._first.episode
        self._points = [point_of(e) for e in self.events]
        self._counts_at = _counts_at(self.events, self._points)
        step_of = np.array([e.step if isinstance(e, StepStarted) else 0 for e in self.events])
        self._step_at = np.concatenate([[-1], np.maximum.accumulate(np.where(
            step_of > 0, np.arange(len(step_of)), -1))])  # index of the last StepStarted
        self._keyframe_every = keyframe_every
        self._keyframes: list[_Keyframe] = []
        self._keyframed_to = 0  # keyframes cover positions up to here
        # With the learned world model, its latent reference is rebuilt from the recorded
        # real wrist frames (Eq. 2 replayed), so the inspector can read the latent space.
        self._latent: LatentWorldModel | None = None
        if self._config.world_model == "latent":
            scene_cfg = json.loads(self._first.config_json)["scene"]
            self._latent = load_latent_world_model(
                build_scene(config_from_dict(SceneConfig, scene_cfg)))
        self._lock = threading.RLock()
        self._sinks: list[EventSink] = []
        self._resetters: list[Callable[[], None]] = []
        self._tree = TreeRebuilder()
        self._pos = 0  # events applied so far
        self._serial = 0
        self._playing = False
        self._delay = 0.5
        self._reason = "recording loaded"
        # Called once a command (a step, a jump, a restart) has moved the session: a UI
        # redraws then, not at its next tick. Playing leaves it to the UI's cadence.
        self.on_point: Callable[[], None] | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._play_loop, name="alp3d-replay", daemon=True)
        self._thread.start()

    def attach(self, sink: EventSink, reset: Callable[[], None] | None = None) -> None:
        """Feed events to ``sink``; ``reset`` clears it before a backwards seek."""
        with self._lock:
            self._sinks.append(sink)
            if reset is not None:
                self._resetters.append(reset)

    # -- the session interface -----------------------------------------------------------
    @property
    def config(self) -> AgentConfig:
        """The recorded run's settings."""
        return self._config

    def _apply_until(self, predicate: Callable[[int], bool]) -> None:
        while self._pos < len(self.events):
            e = self.events[self._pos]
            self._tree.handle(e)
            if self._latent is not None:
                if isinstance(e, EpisodeStarted):
                    self._latent.reset()
                elif isinstance(e, RealFrame) and e.camera == "wrist" and e.rgb is not None:
                    self._latent.anchor_on(e.rgb, e.c2w)
            for s in self._sinks:
                s.handle(e)
            self._pos += 1
            if isinstance(e, EpisodeStarted):
                self.episode = e.episode
            if self._points[self._pos - 1] == "cycle":
                self._maybe_keyframe()
            if predicate(self._pos - 1):
                break
        self._serial += 1

    def _keyframes_usable(self) -> bool:
        return self._latent is None and all(
            callable(getattr(s, "checkpoint", None)) and callable(getattr(s, "restore", None))
            for s in self._sinks)

    def _maybe_keyframe(self) -> None:
        if self._pos <= self._keyframed_to or not self._keyframes_usable():
            return
        last = self._keyframes[-1].position if self._keyframes else 0
        if self._pos - last >= self._keyframe_every:
            self._keyframes.append(_Keyframe(self._pos, self.episode, copy.deepcopy(self._tree),
                                             tuple(s.checkpoint() for s in self._sinks)))  # type: ignore[attr-defined]
        self._keyframed_to = self._pos

    def step(self, granularity: str) -> None:
        """Forward to the next pause point of this granularity."""
        if granularity not in GRANULARITIES:
            raise ValueError(f"unknown granularity {granularity!r}; expected one of "
                             f"{GRANULARITIES}")
        stops = STOPS[granularity]
        with self._lock:
            self._playing = False
            self._apply_until(lambda i: self._points[i] in stops)
            self._reason = f"stepped one {granularity}"
        _notify(self.on_point)

    def step_back(self, granularity: str) -> None:
        """Back to the previous pause point of this granularity (replays from the start)."""
        stops = STOPS[granularity]
        with self._lock:
            self._playing = False
            marks = [i for i in range(self._pos - 1) if self._points[i] in stops]
            self._seek(marks[-1] + 1 if marks else 0)
            self._reason = f"back one {granularity}"
        _notify(self.on_point)

    def seek(self, position: int) -> None:
        """Show the state after the first ``position`` events (0 to :attr:`length`): from
        where the session is when that is the nearest point before it, else from the nearest
        keyframe at or before it, else from the start."""
        self._seek(position)
        _notify(self.on_point)

    def _seek(self, position: int) -> None:
        if not 0 <= position <= len(self.events):
            raise ValueError(f"position {position} is outside the recording (0 to "
                             f"{len(self.events)} events)")
        with self._lock:
            k = bisect.bisect_right([f.position for f in self._keyframes], position) - 1
            if self._pos <= position and (k < 0 or self._keyframes[k].position <= self._pos):
                pass  # forwards, with no keyframe nearer: go on from here
            elif k >= 0 and self._keyframes_usable():
                kf = self._keyframes[k]
                self._tree = copy.deepcopy(kf.tree)
                for sink, state in zip(self._sinks, kf.sinks):
                    sink.restore(state)  # type: ignore[attr-defined]
                self._pos, self.episode = kf.position, kf.episode
            else:
                for r in self._resetters:
                    r()
                self._tree = TreeRebuilder()
                if self._latent is not None:
                    self._latent.reset()
                self._pos = 0
            if position > self._pos:
                self._apply_until(lambda i: i + 1 >= position)
            self._reason = ""
            self._serial += 1

    @property
    def keyframes(self) -> list[int]:
        """Positions that have a keyframe so far."""
        with self._lock:
            return [k.position for k in self._keyframes]

    @property
    def length(self) -> int:
        """Events in the recording (the last position)."""
        return len(self.events)

    def marks(self) -> tuple[tuple[int, str], ...]:
        """The position at which each E3 step starts, labelled by its step number; when the
        recording holds several episodes, where each starts instead (at most 40)."""
        return _marks_of(self.events)

    def play(self) -> None:
        """Replay at the set speed."""
        with self._lock:
            self._playing, self._reason = True, ""

    def pause(self, reason: str = "paused") -> None:
        """Stop replaying."""
        with self._lock:
            self._playing, self._reason = False, reason

    def set_speed(self, actions_per_second: float) -> None:
        """Physical actions per second while playing (0: as fast as possible)."""
        self._delay = 0.0 if actions_per_second <= 0 else 1.0 / actions_per_second

    def restart(self, *, seed: int | None = None, episode: int | None = None,
                pause_at_step: int | None = None) -> None:
        """Back to the start (or to the start of a recorded step)."""
        del seed, episode
        with self._lock:
            self._seek(0)
            if pause_at_step is not None:
                self._apply_until(lambda i: isinstance(self.events[i], StepStarted)
                                  and self.events[i].step == pause_at_step)  # type: ignore[attr-defined]
            self._playing, self._reason = False, "restarted"
        _notify(self.on_point)

    def configure(self, config: AgentConfig, *, seed: int | None = None,
                  episode: int | None = None) -> str:
        """A recording's settings are fixed."""
        del config, seed, episode
        self._reason = "a recording's settings are fixed; run `alp3d live` to change them"
        return self._reason

    def latent_model(self) -> LatentWorldModel | None:
        """The learned world model as the agent had it at this point of the recording
        (rebuilt from the recorded wrist frames), or None: another world model, or no real
        wrist frame recorded yet."""
        with self._lock:
            wm = self._latent
            return wm if wm is not None and wm.anchored else None

    def snapshot(self) -> tuple[int, TreeSnapshot | None]:
        """(serial, the tree after the events applied so far)."""
        with self._lock:
            return self._serial, self._tree.snapshot()

    def status(self) -> SessionStatus:
        """Where the replay stands."""
        with self._lock:
            pos, n = self._pos, len(self.events)
            last_start = int(self._step_at[pos])
            step = self.events[last_start].step if last_start >= 0 else 0  # type: ignore[attr-defined]
            last = next((p for p in reversed(self._points[max(0, pos - 200):pos]) if p),
                        "start")
            cycles, sims, cycle_sims, total, in_cycle = (int(x) for x in self._counts_at[pos])
            return SessionStatus(self._config.variant, self.seed, self.episode, step,
                                 self._playing, pos >= n, last, cycles, sims, self._reason,
                                 total_simulations=total, planning=bool(in_cycle),
                                 cycle_simulations=cycle_sims,
                                 budget=cycle_budget(self._config.mcts),
                                 position=f"event {pos} of {n}")

    @property
    def position(self) -> int:
        """Events applied so far."""
        return self._pos

    def close(self) -> None:
        """Stop the replay thread."""
        self._stop.set()
        self._thread.join(timeout=5)

    def _play_loop(self) -> None:
        while not self._stop.wait(0.02):
            with self._lock:
                if not self._playing:
                    continue
                if self._pos >= len(self.events):
                    self._playing, self._reason = False, "end of recording"
                    continue
                self._apply_until(lambda i: self._points[i] in ("action", "step", "episode"))
            if self._delay:
                time.sleep(self._delay)
