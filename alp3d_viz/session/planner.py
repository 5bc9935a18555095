"""A planning session the UI can drive: play, pause and step at every granularity.

The episode runs in a worker thread as the core's generator of pause points
(``EpisodeRunner.iter_episode``): ``simulation``, ``cycle``, ``action``, ``step``. The UI thread
only sends commands; the worker never waits for the UI, and the UI never touches the live
planner: it reads snapshots the worker publishes at pause points (``TreeSnapshot`` copies).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Sequence

from alp3d_core.config import AgentConfig, MCTSConfig, SceneConfig
from alp3d_core.e3 import EpisodeResult, EpisodeRunner
from alp3d_core.events import EventSink
from alp3d_core.planning import TreeSnapshot
from alp3d_core.world_models.latent import LatentWorldModel
from alp3d_viz.session.base import (
    GRANULARITIES,
    STOPS,
    PointCounts,
    SessionStatus,
    Waitable,
    change_message,
    cycle_budget,
    settings_change,
)

__all__ = ["PlannerSession"]

_log = logging.getLogger("alp3d.live")


def _failure_line(exc: Exception) -> str:
    cause = str(exc).splitlines()[0] if str(exc) else ""
    return (f"failed: {type(exc).__name__}: {cause}; change a setting or press Restart "
            "(details in the server log)")


class PlannerSession(Waitable):
    """Owns one EpisodeRunner at a time and runs it in a worker thread under UI commands."""

    def __init__(self, config: AgentConfig, *, seed: int = 0, episode: int = 0,
                 sinks: Sequence[EventSink] = (), auto_next_episode: bool = True,
                 on_episode_end: Callable[[EpisodeResult], None] | None = None,
                 on_point: Callable[[], None] | None = None,
                 scene_config: SceneConfig | None = None) -> None:
        """``on_point`` is called (worker thread) at every pause point but a simulation, its
        snapshot and counters published: a UI redraws then, not at its next tick.
        ``scene_config``: the task's scene (E3 by default, E3-O with obstacle slots)."""
        self._lock = threading.RLock()
        self._wake = threading.Condition(self._lock)
        self._config, self.scene_config = config, scene_config
        self._pending_mcts: MCTSConfig | None = None
        self._sinks = list(sinks)
        self.seed, self.episode = seed, episode
        self.auto_next_episode, self.on_episode_end = auto_next_episode, on_episode_end
        self.on_point = on_point
        self._step_until: str | None = None  # run until the next pause point of this kind
        self._pause_at_step: int | None = None  # run fast to the start of this step
        self._playing, self._fast_forward, self._stop, self._restart = False, False, False, True
        self._finished, self._last_point, self._paused_reason = False, "none", "ready"
        self._delay_s = self._published_at = self._planning_before = 0.0
        self._count, self._step = PointCounts(), 0
        self._snapshot: TreeSnapshot | None = None
        self._snapshot_serial = 0
        self._runner: EpisodeRunner | None = None
        self._thread = threading.Thread(target=self._run, name="alp3d-planner", daemon=True)
        self._thread.start()

    def _command(self, playing: bool, step_until: str | None, reason: str) -> None:
        with self._lock:
            self._playing, self._step_until, self._paused_reason = playing, step_until, reason
            self._wake.notify_all()

    def play(self) -> None:
        """Run freely (at the set speed) until paused or a breakpoint fires."""
        self._command(True, None, "")

    def pause(self, reason: str = "paused") -> None:
        """Stop at the next pause point (a running cycle stops at its next simulation)."""
        self._command(False, None, reason)

    def step(self, granularity: str) -> None:
        """Run until the next pause point of this granularity, then pause."""
        if granularity not in GRANULARITIES:
            raise ValueError(f"unknown granularity {granularity!r}; expected one of "
                             f"{GRANULARITIES}")
        self._command(False, granularity, "")

    def set_speed(self, actions_per_second: float) -> None:
        """While playing, at most this many physical actions per second (<= 0: no limit)."""
        with self._lock:
            self._delay_s = 0.0 if actions_per_second <= 0 else 1.0 / actions_per_second

    def configure(self, config: AgentConfig, *, seed: int | None = None,
                  episode: int | None = None) -> str:
        """Apply new settings. Planner settings (D, B, c, budget, F1-F4) take effect at the
        next planning cycle and the episode goes on; a new variant, scorer, world model,
        sampler, seed or episode restarts it. Returns one line saying which happened."""
        with self._lock:
            restart, planner = settings_change(self._config, config, (self.seed, seed),
                                               (self.episode, episode))
            self._config = config
            self.seed = self.seed if seed is None else seed
            self.episode = self.episode if episode is None else episode
            if restart:
                self._restart = True
            elif planner:
                self._pending_mcts = config.mcts
            self._wake.notify_all()
            return change_message(restart, planner, self.seed, self.episode)

    def restart(self, *, seed: int | None = None, episode: int | None = None,
                pause_at_step: int | None = None) -> None:
        """Start the (given) episode over, paused; optionally run fast to the start of a step
        and pause there (the failure browser's "replay this case")."""
        with self._lock:
            self.seed = self.seed if seed is None else seed
            self.episode = self.episode if episode is None else episode
            self._restart = True
            self._playing, self._step_until = False, None
            self._pause_at_step = pause_at_step
            self._fast_forward = pause_at_step is not None
            self._paused_reason = "restarted"
            self._wake.notify_all()

    def close(self) -> None:
        """Stop the worker thread."""
        self._stop = True
        self._command(False, None, "closed")
        self._thread.join(timeout=5)

    def attach(self, sink: EventSink, reset: Callable[[], None] | None = None) -> None:
        """Feed events to ``sink`` from the next episode on (recordings use ``reset``)."""
        with self._lock:
            self._sinks.append(sink)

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
            c, mcts, runner = self._count, self._config.mcts, self._runner
            planned = self._planning_before + (runner.planning_seconds if runner else 0.0)
            return SessionStatus(
                self._config.variant, self.seed, self.episode, self._step, self._playing,
                self._finished, self._last_point, c.cycles, c.simulations, self._paused_reason,
                planned, c.total_simulations,
                running=self._playing or self._step_until is not None or self._fast_forward,
                planning=c.in_cycle, cycle_simulations=c.cycle_simulations,
                budget=cycle_budget(mcts),
                node_cap=mcts.max_nodes)

    def latent_model(self) -> LatentWorldModel | None:
        """The latent world model the agent plans with (None for others); read-only."""
        with self._lock:
            wm = self._runner.world_model if self._runner is not None else None
        return wm if isinstance(wm, LatentWorldModel) else None

    def _new_runner(self) -> EpisodeRunner:
        cfg = self._config
        if self._runner is not None:
            self._planning_before += self._runner.planning_seconds
        self._pending_mcts = None
        self._finished = False
        self._step = 0
        self._count.new_episode()
        self._snapshot = None
        self._snapshot_serial += 1
        return EpisodeRunner(cfg, self.seed, self.episode, sinks=self._sinks,
                             scene_config=self.scene_config)

    def _publish(self, runner: EpisodeRunner) -> None:
        snap = runner.tree_snapshot()
        self._published_at = time.monotonic()
        with self._lock:
            self._snapshot = snap
            self._snapshot_serial += 1

    def _gate(self, point: str, runner: EpisodeRunner | None = None) -> bool:
        """Wait at a pause point while paused. Returns False when the episode must restart.
        With ``runner``, a snapshot is published before waiting, so that a cycle stopped
        half-way shows the tree as it stands."""
        with self._lock:
            self._last_point = point
            self._count.count(point)
            if self._step_until is not None and point in STOPS[self._step_until]:
                self._step_until = None
                self._paused_reason = f"stepped one {point}"
            # Only a stop wants its redraw now (at a simulation, once its snapshot is published,
            # below); on the way there, as while playing, the UI's cadence is enough.
            if (self.on_point is not None and not self._playing and self._step_until is None
                    and point != "simulation"):
                self.on_point()
            published = runner is None
            while not self._stop and not self._restart and not self._fast_forward and not (
                    self._playing or self._step_until is not None):
                if not published:
                    self._publish(runner)  # type: ignore[arg-type]
                    published = True
                    if self.on_point is not None:
                        self.on_point()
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
            try:
                with self._lock:
                    runner = self._new_runner()
                    self._runner = runner
                self._publish(runner)
                result = self._drive(runner)
            except Exception as exc:  # the session outlives any failure of an episode: it logs
                _log.error("the planning session failed", exc_info=exc)  # the traceback,
                self._fast_forward = False  # shows the cause and waits, paused, for a command
                self._command(False, None, _failure_line(exc))
                continue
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
            # A snapshot copies the whole tree: at a simulation only twice a second, to show a
            # long cycle growing (where the session stops, the gate publishes it).
            if point != "simulation" or (
                    not playing and time.monotonic() - self._published_at > 0.5):
                self._publish(runner)
            if not self._gate(point, runner if point == "simulation" else None):
                return None
            if point == "action" and playing and self._delay_s > 0:
                time.sleep(self._delay_s)

