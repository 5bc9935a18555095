"""A planning session the UI can drive: play, pause and step at every granularity.

The episode runs in a worker thread as the core's generator of pause points
(``EpisodeRunner.iter_episode``): ``simulation``, ``cycle``, ``action``, ``step``. The UI thread
only sends commands; the worker never waits for the UI, and the UI never touches the live
planner: it reads snapshots the worker publishes at pause points (``TreeSnapshot`` copies).
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Callable, Sequence

from alp3d_core.config import AgentConfig, MCTSConfig
from alp3d_core.e3 import EpisodeResult, EpisodeRunner
from alp3d_core.events import EventSink
from alp3d_core.planning import TreeSnapshot
from alp3d_core.world_models.latent import LatentWorldModel
from alp3d_viz.session.base import GRANULARITIES, STOPS, SessionStatus, Waitable

__all__ = ["PlannerSession"]

class PlannerSession(Waitable):
    """Owns one EpisodeRunner at a time and runs it in a worker thread under UI commands."""

    def __init__(self, config: AgentConfig, *, seed: int = 0, episode: int = 0,
                 sinks: Sequence[EventSink] = (), auto_next_episode: bool = True,
                 on_episode_end: Callable[[EpisodeResult], None] | None = None) -> None:
        self._lock = threading.RLock()
        self._wake = threading.Condition(self._lock)
        self._config = config
        self._pending_mcts: MCTSConfig | None = None
        self._sinks = list(sinks)
        self.seed, self.episode = seed, episode
        self.auto_next_episode = auto_next_episode
        self.on_episode_end = on_episode_end
        self._playing = False
        self._step_until: str | None = None
        self._pause_at_step: int | None = None
        self._fast_forward = False
        self._delay_s = 0.0
        self._stop = False
        self._restart = True
        self._finished = False
        self._last_point = "none"
        self._paused_reason = "ready"
        self._cycles = 0
        self._sims = 0
        self._step = 0
        self._snapshot: TreeSnapshot | None = None
        self._snapshot_serial = 0
        self._runner: EpisodeRunner | None = None
        self._planning_before = 0.0
        self._total_sims = 0
        self._thread = threading.Thread(target=self._run, name="alp3d-planner", daemon=True)
        self._thread.start()

    # -- commands (UI thread) -------------------------------------------------------------------
    def play(self) -> None:
        """Run freely (at the set speed) until paused or a breakpoint fires."""
        with self._lock:
            self._playing, self._step_until = True, None
            self._paused_reason = ""
            self._wake.notify_all()

    def pause(self, reason: str = "paused") -> None:
        """Stop at the next pause point."""
        with self._lock:
            self._playing, self._step_until = False, None
            self._paused_reason = reason
            self._wake.notify_all()

    def step(self, granularity: str) -> None:
        """Run until the next pause point of this granularity, then pause."""
        if granularity not in GRANULARITIES:
            raise ValueError(f"unknown granularity {granularity!r}; expected one of "
                             f"{GRANULARITIES}")
        with self._lock:
            self._playing, self._step_until = False, granularity
            self._paused_reason = ""
            self._wake.notify_all()

    def set_speed(self, actions_per_second: float) -> None:
        """While playing, wait so that at most this many physical actions happen per second
        (0 or less: as fast as possible)."""
        with self._lock:
            self._delay_s = 0.0 if actions_per_second <= 0 else 1.0 / actions_per_second

    def configure(self, config: AgentConfig, *, seed: int | None = None,
                  episode: int | None = None) -> None:
        """Apply new settings. Planner settings (D, B, c, budget, F1-F4) take effect at the
        next planning cycle; a new variant, scorer, world model, sampler, seed or episode
        restarts the episode."""
        with self._lock:
            old = self._config
            restart = (dataclasses.replace(old, mcts=config.mcts) != config
                       or (seed is not None and seed != self.seed)
                       or (episode is not None and episode != self.episode))
            self._config = config
            if seed is not None:
                self.seed = seed
            if episode is not None:
                self.episode = episode
            if restart:
                self._restart = True
            else:
                self._pending_mcts = config.mcts
            self._wake.notify_all()

    def restart(self, *, seed: int | None = None, episode: int | None = None,
                pause_at_step: int | None = None) -> None:
        """Start the (given) episode over, paused; optionally run fast to the start of a step
        and pause there (the failure browser's "replay this case")."""
        with self._lock:
            if seed is not None:
                self.seed = seed
            if episode is not None:
                self.episode = episode
            self._restart = True
            self._playing, self._step_until = False, None
            self._pause_at_step = pause_at_step
            self._fast_forward = pause_at_step is not None
            self._paused_reason = "restarted"
            self._wake.notify_all()

    def close(self) -> None:
        """Stop the worker thread."""
        with self._lock:
            self._stop = True
            self._wake.notify_all()
        self._thread.join(timeout=5)

    def attach(self, sink: EventSink, reset: Callable[[], None] | None = None) -> None:
        """Feed events to ``sink`` from the next episode on (``reset`` is unused here)."""
        del reset
        with self._lock:
            self._sinks.append(sink)

    # -- reading (any thread) ---------------------------------------------------------------
    @property
    def config(self) -> AgentConfig:
        """The settings in force."""
        with self._lock:
            return self._config

    def snapshot(self) -> tuple[int, TreeSnapshot | None]:
        """(serial, latest tree snapshot); the serial grows with every new snapshot."""
        with self._lock:
            return self._snapshot_serial, self._snapshot

    def status(self) -> SessionStatus:
        """The session's state."""
        with self._lock:
            runner = self._runner
            return SessionStatus(self._config.variant, self.seed, self.episode, self._step,
                                 self._playing, self._finished, self._last_point, self._cycles,
                                 self._sims, self._paused_reason,
                                 self._planning_before
                                 + (runner.planning_seconds if runner is not None else 0.0),
                                 self._total_sims)

    def latent_model(self) -> LatentWorldModel | None:
        """The learned latent world model the agent plans with, or None for another world
        model. The inspector only reads it (its latent space, the real frames it keeps)."""
        with self._lock:
            wm = self._runner.world_model if self._runner is not None else None
        return wm if isinstance(wm, LatentWorldModel) else None

    # -- worker ----------------------------------------------------------------------------------
    def _new_runner(self) -> EpisodeRunner:
        cfg = self._config
        if self._runner is not None:
            self._planning_before += self._runner.planning_seconds
        self._pending_mcts = None
        self._finished = False
        self._cycles = self._sims = self._step = 0
        self._snapshot = None
        self._snapshot_serial += 1
        return EpisodeRunner(cfg, self.seed, self.episode, sinks=self._sinks)

    def _publish(self, runner: EpisodeRunner) -> None:
        snap = runner.tree_snapshot()
        with self._lock:
            self._snapshot = snap
            self._snapshot_serial += 1

    def _gate(self, point: str) -> bool:
        """Wait at a pause point while paused. Returns False when the episode must restart."""
        with self._lock:
            self._last_point = point
            if point == "simulation":
                self._sims += 1
                self._total_sims += 1
            elif point == "cycle":
                self._cycles += 1
            if self._step_until is not None and point in STOPS[self._step_until]:
                self._step_until = None
                self._paused_reason = f"stepped one {point}"
            while not self._stop and not self._restart and not self._fast_forward and not (
                    self._playing or self._step_until is not None):
                self._wake.wait(timeout=0.5)
            return not (self._stop or self._restart)

    def _run(self) -> None:
        while True:
            with self._lock:
                while not self._stop and not self._restart:
                    self._wake.wait(timeout=0.5)
                if self._stop:
                    return
                self._restart = False
                runner = self._new_runner()
                self._runner = runner
            self._publish(runner)
            result = self._drive(runner)
            if result is None:
                continue  # restarted or stopped
            with self._lock:
                self._finished = True
                self._last_point = "episode"
            if self.on_episode_end is not None:
                self.on_episode_end(result)
            with self._lock:
                if self._step_until == "episode":
                    self._step_until = None
                    self._paused_reason = "stepped one episode"
                    self.episode += 1
                    self._restart = True
                elif self.auto_next_episode and self._playing and not self._stop:
                    self.episode += 1
                    self._restart = True

    def _drive(self, runner: EpisodeRunner) -> EpisodeResult | None:
        """Run one episode through its pause points; None if it was restarted or stopped."""
        gen = runner.iter_episode(fine=True)
        if not self._gate("start"):
            return None
        while True:
            with self._lock:
                if self._pending_mcts is not None:
                    runner.reconfigure(self._pending_mcts)
                    self._pending_mcts = None
                step_next = len(runner.results) + 1
                arrived = self._fast_forward and self._pause_at_step == step_next
                if arrived:
                    self._fast_forward = False
                    self._pause_at_step = None
                    self._playing = False
                    self._paused_reason = f"at the start of step {step_next}"
                    self._step = step_next
            if arrived:
                self._publish(runner)
                if not self._gate("start-of-step"):
                    return None
            try:
                point = next(gen)
            except StopIteration as stop:
                return stop.value  # type: ignore[no-any-return]
            with self._lock:
                self._step = len(runner.results) + (0 if point == "step" else 1)
                playing = self._playing
            if point != "simulation" or not playing:
                self._publish(runner)
            if not self._gate(point):
                return None
            if point == "action" and playing and self._delay_s > 0:
                time.sleep(self._delay_s)

