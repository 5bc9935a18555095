"""``alp3d bench``: every figure in one run."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

from alp3d_core import AgentConfig, build_scene
from alp3d_core.e3 import sample_targets
from alp3d_core.e3.benchmark import DEFAULT_VARIANTS, run_e3, variant_configs
from alp3d_core.events import EventSink, ListSink
from alp3d_core.robot import KinematicBridge
from alp3d_core.world_models import GeometricOracle, MuJoCoWorldModel, render_batch
from alp3d_core.world_models.latent import load_latent_world_model
from alp3d_viz.bench.cluster import ray_figures
from alp3d_viz.bench.inspect_steps import inspect_steps
from alp3d_viz.bench.live import viser_ratio
from alp3d_viz.bench.live_updates import live_updates
from alp3d_viz.bench.measure import (
    machine,
    make_planner,
    per_call_us,
    repeat,
    sims_per_s,
    stats,
    tree_memory,
)
from alp3d_viz.bench.memory import live_rss
from alp3d_viz.bench.sinks import episode_sims_per_s, recording_costs

__all__ = ["run_bench"]


def run_bench(*, quick: bool = False, rss_minutes: float | None = None,
              progress: Callable[[str], None] = print) -> dict[str, Any]:
    """Measure everything; returns the flat results. ``rss_minutes``: how long the live
    server's memory is watched at the largest settings (default 10, 1 for a quick run; 0
    leaves it out)."""
    scene = build_scene()
    bridge = KinematicBridge(scene)
    sample_targets(scene, 0, 0, bridge)
    r: dict[str, Any] = {"quick": quick, "machine": machine()}
    reps = 5 if quick else 15
    n_calls = 5_000 if quick else 50_000

    progress("bridge")
    m, d = scene.model, scene.new_data()
    q = scene.home_q.copy()
    r["fk_us"], r["fk_us_iqr"] = repeat(lambda: per_call_us(lambda: bridge.c2w(q), n_calls),
                                         reps)
    r["mj_kinematics_us"], r["mj_kinematics_us_iqr"] = repeat(
        lambda: per_call_us(lambda: mujoco.mj_kinematics(m, d), n_calls), reps)

    progress("world models")
    geo = GeometricOracle(scene.T_cam_tcp)
    c2ws = np.stack([bridge.c2w(bridge.clip(q + 0.1 * k)) for k in range(4)])
    r["node_us_geometric"], r["node_us_geometric_iqr"] = repeat(
        lambda: per_call_us(lambda: render_batch(geo, c2ws), n_calls // 10) / 4, reps)
    wm = MuJoCoWorldModel(scene)
    wm.set_belief(sample_targets(scene, 0, 0, bridge).positions)
    r["planning_frame_ms_mujoco"], r["planning_frame_ms_mujoco_iqr"] = repeat(
        lambda: per_call_us(lambda: wm.render(c2ws[0]), 20) / 1e3, reps)
    big = MuJoCoWorldModel(scene, hw=scene.config.real_hw)
    big.set_belief(wm.belief)
    r["frame_ms_mujoco_240x320"], r["frame_ms_mujoco_240x320_iqr"] = repeat(
        lambda: per_call_us(lambda: big.render(c2ws[0]), 10) / 1e3, reps)
    try:
        lat = load_latent_world_model(scene)
        r["node_ms_latent"], r["node_ms_latent_iqr"] = repeat(
            lambda: per_call_us(lambda: lat.render_batch(c2ws), 200) / 4 / 1e3, reps)
    except Exception as exc:  # torch missing or no checkpoint: report, do not fail
        r["node_ms_latent"] = None
        r["latent_error"] = str(exc)

    progress("planner")
    sims = 20_000 if quick else 100_000
    r["sims_per_s_geometric"], r["sims_per_s_geometric_iqr"] = repeat(
        lambda: sims_per_s(scene, bridge, geo, sims), 3 if quick else 5)

    def cycle(wm_: Any, sinks: Callable[[], list[EventSink]] | None = None) -> float:
        p = make_planner(scene, bridge, wm_, 64, sinks() if sinks else None)
        t = time.perf_counter()
        p.search()
        return (time.perf_counter() - t) * 1e3

    r["cycle_ms_d2b4_geometric"], r["cycle_ms_d2b4_geometric_iqr"] = repeat(
        lambda: cycle(geo), reps * 4)
    r["cycle_ms_d2b4_geometric_listsink"], _ = repeat(lambda: cycle(geo, lambda: [ListSink()]),
                                                       reps * 4)
    r["planning_ratio_list"] = r["cycle_ms_d2b4_geometric"] / r["cycle_ms_d2b4_geometric_listsink"]
    r["cycle_ms_d2b4_mujoco"], r["cycle_ms_d2b4_mujoco_iqr"] = repeat(lambda: cycle(wm), reps)
    r["sims_per_s_mujoco"] = 64 / (r["cycle_ms_d2b4_mujoco"] / 1e3)
    p2 = make_planner(scene, bridge, wm, 1, seconds=2.0)
    p2.search()
    r["nodes_in_2s_mujoco"] = len(p2.tree)
    r["sims_in_2s_mujoco"] = p2.simulations_total

    progress("growth")
    budgets = [10, 100, 1_000, 10_000] + ([] if quick else [100_000])
    growth = {}
    for b in budgets:
        p = make_planner(scene, bridge, geo, b)
        t = time.perf_counter()
        p.search()
        growth[str(b)] = (time.perf_counter() - t) * 1e3
    r["planning_ms_by_budget"] = growth
    mem = tree_memory(10 if quick else 40)
    r.update({f"tree_{k}": v for k, v in mem.items()})

    progress("sinks")
    ep_reps = 1 if quick else 3
    base = stats([episode_sims_per_s([], 0, e) for e in range(ep_reps)])[0]
    r["episode_sims_per_s_no_sink"] = base
    listed = stats([episode_sims_per_s([ListSink()], 0, e) for e in range(ep_reps)])[0]
    r["sink_ratio_list"] = listed / base
    try:
        r.update(recording_costs(quick))
        # Whole-episode throughput with the recorder, as for the other sinks (a ratio to no
        # sink: below 1 is slower).
        r["sink_ratio_rerun"] = 1 / r["record_episode_slowdown"]
        r["sink_ratio_rerun_no_frames"] = 1 / r["record_episode_slowdown_no_frames"]
    except ImportError:
        r["sink_ratio_rerun"] = r["rrd_bytes_per_episode"] = None
    ratio, info = viser_ratio(quick)
    # The user-facing figure: simulations per wall second, live vs headless. The ratio of
    # simulations per second of planning time alone is noisier (it moves with the mix of
    # expanding and revisiting simulations) and is kept as detail.
    r["sink_ratio_viser"] = info.get("wall_ratio")
    r["planning_ratio_viser"] = ratio
    r["viser_detail"] = info
    progress("live updates")
    r.update(live_updates(quick))
    progress("inspect on the sample recording")
    r.update(inspect_steps())

    minutes = (1.0 if quick else 10.0) if rss_minutes is None else rss_minutes
    if minutes > 0:
        progress(f"live server memory ({minutes:g} min)")
        r.update(live_rss(minutes))

    progress("E3")
    configs = variant_configs(AgentConfig(), DEFAULT_VARIANTS)
    t = time.perf_counter()
    run_e3(configs, seeds=[0], episodes=2, workers=2)
    r["e3_small_s_workers2"] = time.perf_counter() - t
    progress("E3 on Ray")
    r.update(ray_figures(cpus=2))
    if quick:
        r["e3_full_s_serial"] = r["e3_full_s_workers2"] = None
    else:
        t = time.perf_counter()
        run_e3(configs, seeds=[0, 1, 2], episodes=30, workers=1)
        r["e3_full_s_serial"] = time.perf_counter() - t
        t = time.perf_counter()
        run_e3(configs, seeds=[0, 1, 2], episodes=30, workers=2)
        r["e3_full_s_workers2"] = time.perf_counter() - t
    return r
