"""A recorded episode as a session the debugger can drive, forwards and backwards.

It offers the same commands as :class:`~alp3d_viz.session.planner.PlannerSession` (play, pause,
step at every granularity, restart) plus :meth:`RecordedSession.step_back`, by feeding the
recording's events to the UI's sinks and rebuilding the tree from them
(:class:`~alp3d_core.planning.replay.TreeRebuilder`). Going backwards replays from the start
up to the target point, which takes milliseconds.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable, Sequence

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
from alp3d_viz.session.base import GRANULARITIES, STOPS, SessionStatus, Waitable

__all__ = ["RecordedSession", "point_of"]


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


class RecordedSession(Waitable):
    """Plays a list of events into sinks under UI commands."""

    def __init__(self, events: Sequence[Event]) -> None:
        # A cycle's backups arrive as one event; split them so that stepping (and positions)
        # go simulation by simulation, as in the live debugger.
        self.events: list[Event] = []
        for e in events:
            if isinstance(e, Backups) and len(e.paths) > 1:
                self.events.extend(split_backups(e))
            else:
                self.events.append(e)
        starts = [e for e in self.events if isinstance(e, EpisodeStarted)]
        if not starts:
            raise ValueError("the recording has no episode start")
        self._first = starts[0]
        cfg = json.loads(self._first.config_json)["agent"]
        self._config = config_from_dict(AgentConfig, cfg)
        self.seed, self.episode = self._first.seed, self._first.episode
        self._points = [point_of(e) for e in self.events]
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
            if predicate(self._pos - 1):
                break
        self._serial += 1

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

    def step_back(self, granularity: str) -> None:
        """Back to the previous pause point of this granularity (replays from the start)."""
        stops = STOPS[granularity]
        with self._lock:
            self._playing = False
            marks = [i for i in range(self._pos - 1) if self._points[i] in stops]
            self.seek(marks[-1] + 1 if marks else 0)
            self._reason = f"back one {granularity}"

    def seek(self, position: int) -> None:
        """Show the state after the first ``position`` events."""
        with self._lock:
            for r in self._resetters:
                r()
            self._tree = TreeRebuilder()
            if self._latent is not None:
                self._latent.reset()
            self._pos = 0
            if position > 0:
                self._apply_until(lambda i: i + 1 >= position)
            self._serial += 1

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
            self.seek(0)
            if pause_at_step is not None:
                self._apply_until(lambda i: isinstance(self.events[i], StepStarted)
                                  and self.events[i].step == pause_at_step)  # type: ignore[attr-defined]
            self._playing, self._reason = False, "restarted"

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
            applied = self.events[:self._pos]
            cycles = sum(p == "cycle" for p in self._points[:self._pos])
            sims = sum(p == "simulation" for p in self._points[:self._pos])
            steps = [e.step for e in applied if isinstance(e, StepStarted)]
            last = next((p for p in reversed(self._points[:self._pos]) if p), "start")
            return SessionStatus(self._config.variant, self.seed, self.episode,
                                 steps[-1] if steps else 0, self._playing,
                                 self._pos >= len(self.events), last, cycles, sims,
                                 self._reason or f"event {self._pos}/{len(self.events)}")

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
