"""Timing helpers and the planner's own figures for ``alp3d bench``: FK, world models,
simulations per second, and the persistent tree's growth over a long episode."""

from __future__ import annotations

import datetime as dt
import gc
import os
import platform
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from alp3d_core import AgentConfig, MCTSConfig
from alp3d_core.config import SamplerConfig
from alp3d_core.e3 import STEPS, EpisodeRunner
from alp3d_core.events import Emitter, EventSink
from alp3d_core.planning import MCTSPlanner, make_sampler
from alp3d_core.robot import KinematicBridge
from alp3d_core.scorers import ExactScorer, Goal

__all__ = ["GOAL", "PAPER", "machine", "make_planner", "per_call_us", "repeat", "sims_per_s",
           "stats", "tree_memory"]

PAPER = {"fk_us": 500.0, "planning_frame_ms": 2400.0, "nodes_in_2s": 5, "capacity_2s": 20}
GOAL = Goal(position=np.array([0.45, 0.2, 0.3]), label="A")


def stats(samples: list[float]) -> tuple[float, list[float]]:
    a = np.asarray(samples, dtype=np.float64)
    return float(np.median(a)), [float(np.percentile(a, 25)), float(np.percentile(a, 75))]


def repeat(fn: Callable[[], float], repeats: int, warmup: int = 1) -> tuple[float, list[float]]:
    for _ in range(warmup):
        fn()
    return stats([fn() for _ in range(repeats)])


def per_call_us(fn: Callable[[], object], n: int) -> float:
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t) / n * 1e6


def machine() -> dict[str, Any]:
    """CPU model, cores, Python, date."""
    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "platform": platform.platform(), "date": dt.date.today().isoformat()}


def make_planner(scene: Any, bridge: KinematicBridge, wm: Any, sims: int,
             sinks: list[EventSink] | None = None, seed: int = 0,
             seconds: float | None = None) -> MCTSPlanner:
    p = MCTSPlanner(MCTSConfig(budget_sims=sims, budget_seconds=seconds), bridge=bridge,
                    sampler=make_sampler(SamplerConfig(), bridge), world_model=wm,
                    scorer=ExactScorer(), rng=np.random.default_rng(seed),
                    emitter=Emitter(sinks or []))
    p.reset(scene.home_q)
    p.set_goal(GOAL)
    return p


def sims_per_s(scene: Any, bridge: KinematicBridge, wm: Any, sims: int) -> float:
    p = make_planner(scene, bridge, wm, sims)
    t = time.perf_counter()
    p.search()
    return sims / (time.perf_counter() - t)


def tree_memory(actions_per_step: int) -> dict[str, Any]:
    """Nodes and bytes of the persistent tree over a long episode (no early stop)."""
    cfg = AgentConfig(actions_per_step=actions_per_step, stop_radius_m=0.0,
                      mcts=MCTSConfig(budget_sims=64))
    gc.collect()
    tracemalloc.start()
    runner = EpisodeRunner(cfg, 0, 0)
    for step in STEPS:
        runner.run_step(*step)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    tree = runner.tree_snapshot()  # after the measurement: the copy is not the tree's memory
    assert tree is not None
    b, d = cfg.mcts.branching, cfg.mcts.depth
    bound = runner.actions_total * (sum(b**k for k in range(1, d + 1)) + 2) + 1
    runner.finish()
    return {"actions": runner.actions_total, "nodes": tree.size,
            "node_bound": bound, "bytes_peak": peak}
