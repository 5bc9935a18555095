"""What sinks cost the planner in ``alp3d bench``: the in-memory list and the rerun
recorder, per episode, on the planner's own clock and in wall time."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from alp3d_core import AgentConfig, MCTSConfig
from alp3d_core.e3 import STEPS, EpisodeRunner
from alp3d_core.events import BaseSink, EventSink
from alp3d_viz.bench.measure import stats
from alp3d_viz.record.recorder import recording_stream
from alp3d_viz.record.rerun_sink import RerunSink

__all__ = ["episode_cost", "episode_sims_per_s", "recording_costs"]


def episode_cost(sinks: list[EventSink], seed: int = 0, episode: int = 0,
                  world_model: str = "geometric") -> tuple[float, float, int]:
    """One whole episode of 3d-alp: (planning seconds, wall seconds, simulations). Planning
    time is the planner's own clock (inside its search cycles), the time a sink can slow down
    while the arm waits; wall time includes physics, real frames and the sinks' drawing."""
    runner = EpisodeRunner(AgentConfig(world_model=world_model,
                                       mcts=MCTSConfig(budget_sims=64)), seed, episode,
                           sinks=sinks)
    t = time.perf_counter()
    for step in STEPS:
        runner.run_step(*step)
    runner.finish()
    for s in sinks:
        s.close()  # a recorder's last flush is part of what recording costs
    return runner.planning_seconds, time.perf_counter() - t, runner.simulations


def episode_sims_per_s(sinks: list[EventSink], seed: int = 0, episode: int = 0) -> float:
    """Simulations per second of wall time over a whole episode (all work included)."""
    _, wall, sims = episode_cost(sinks, seed, episode)
    return sims / wall


class _FramesOnly(BaseSink):
    """A sink that asks for real camera frames and keeps nothing."""

    wants_frames = True
    wants_imagined_frames = False

    def handle(self, event: Any) -> None:
        """Drop the event."""


def recording_costs(quick: bool) -> dict[str, Any]:
    """What recording an episode to .rrd costs: planning time and wall time with the rerun
    sink over those of the same episode without it, and bytes written; with the geometric
    oracle (real camera frames on and off) and with the MuJoCo world model (imagined frames
    of every evaluated node on and off).

    Planning is a small part of an episode (about 15 ms of 1.5 s with the oracle), so each
    recorded run is paired with a run without the sink just before it, over several episodes
    and repeats, and the ratio is one of summed times."""
    runs = {"geometric": (2, 1) if quick else (5, 3), "mujoco": (1, 1) if quick else (2, 1)}
    # Rerun sink options per case; None is no recorder at all, only a sink that asks for the
    # real frames: what rendering them (RGB, visual meshes, just before a planning cycle)
    # costs the planner.
    cases: dict[str, tuple[str, dict[str, Any] | None]] = {
        "": ("geometric", {"frames": True, "imagined_every": 0}),
        "_no_frames": ("geometric", {"frames": False, "imagined_every": 0}),
        "_imagined": ("mujoco", {"frames": True, "imagined_every": 1}),
        "_mujoco_no_imagined": ("mujoco", {"frames": True, "imagined_every": 0}),
        "_frames_only": ("geometric", None)}
    out: dict[str, Any] = {}
    for suffix, (wm, options) in cases.items():
        episodes, repeats = runs[wm]
        base, recorded = np.zeros(2), np.zeros(2)  # planning s, wall s
        sizes: list[float] = []
        for e in range(episodes):
            for _ in range(repeats):
                b = episode_cost([], 0, e, wm)
                with tempfile.TemporaryDirectory() as d:
                    path = Path(d) / "b.rrd"
                    sink: EventSink = _FramesOnly()
                    if options is not None:
                        rec = recording_stream(f"bench-{e}", "alp3d-bench")
                        rec.save(str(path))
                        sink = RerunSink(rec, **options)
                    r = episode_cost([sink], 0, e, wm)
                    if options is not None:
                        sizes.append(path.stat().st_size)
                if r[2] != b[2]:
                    raise RuntimeError("a sink changed what the planner did")
                base += b[:2]
                recorded += r[:2]
        out[f"record_planning_slowdown{suffix}"] = recorded[0] / base[0]
        out[f"record_episode_slowdown{suffix}"] = recorded[1] / base[1]
        if sizes:
            out[f"rrd_bytes_per_episode{suffix}"] = stats(sizes)[0]
        out[f"episode_planning_s{'' if wm == 'geometric' else '_mujoco'}"] = (
            base[0] / (episodes * repeats))
    return out
