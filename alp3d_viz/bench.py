"""``alp3d bench``: speed and scale, beside the paper's figures and the physical floor.

Every figure is the median over repeated runs after a warm-up, with its spread (25th-75th
percentile). The JSON is flat: ``name`` is the median, ``name_iqr`` the spread. Benchmarks
assert nothing; they report.
"""

from __future__ import annotations

import datetime as dt
import gc
import json
import os
import platform
import tempfile
import threading
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from alp3d_core import STEPS, AgentConfig, MCTSConfig, build_scene
from alp3d_core.bridge import KinematicBridge
from alp3d_core.config import SamplerConfig
from alp3d_core.episode import EpisodeRunner
from alp3d_core.events import Emitter, EventSink, ListSink
from alp3d_core.mcts import MCTSPlanner
from alp3d_core.samplers import make_sampler
from alp3d_core.scorers import ExactScorer, Goal
from alp3d_core.targets import sample_targets
from alp3d_core.world_models import GeometricOracle, MuJoCoWorldModel, render_batch

__all__ = ["register", "run_bench"]

PAPER = {"fk_us": 500.0, "planning_frame_ms": 2400.0, "nodes_in_2s": 5, "capacity_2s": 20}
GOAL = Goal(position=np.array([0.45, 0.2, 0.3]), label="A")


def _stats(samples: list[float]) -> tuple[float, list[float]]:
    a = np.asarray(samples, dtype=np.float64)
    return float(np.median(a)), [float(np.percentile(a, 25)), float(np.percentile(a, 75))]


def _repeat(fn: Callable[[], float], repeats: int, warmup: int = 1) -> tuple[float, list[float]]:
    for _ in range(warmup):
        fn()
    return _stats([fn() for _ in range(repeats)])


def _per_call_us(fn: Callable[[], object], n: int) -> float:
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


def _planner(scene: Any, bridge: KinematicBridge, wm: Any, sims: int,
             sinks: list[EventSink] | None = None, seed: int = 0,
             seconds: float | None = None) -> MCTSPlanner:
    p = MCTSPlanner(MCTSConfig(budget_sims=sims, budget_seconds=seconds), bridge=bridge,
                    sampler=make_sampler(SamplerConfig(), bridge), world_model=wm,
                    scorer=ExactScorer(), rng=np.random.default_rng(seed),
                    emitter=Emitter(sinks or []))
    p.reset(scene.home_q)
    p.set_goal(GOAL)
    return p


def _sims_per_s(scene: Any, bridge: KinematicBridge, wm: Any, sims: int) -> float:
    p = _planner(scene, bridge, wm, sims)
    t = time.perf_counter()
    p.search()
    return sims / (time.perf_counter() - t)


def _episode_cost(sinks: list[EventSink], seed: int = 0, episode: int = 0,
                  world_model: str = "geometric") -> tuple[float, float, int]:
    """One whole episode of 3d-alp: (planning seconds, wall seconds, simulations). Planning
    time is the planner's own clock (inside its search cycles), the time a sink can slow down
    while the arm waits; wall time includes physics, real frames and the sinks' drawing."""
    runner = EpisodeRunner(AgentConfig(world_model=world_model,
                                       mcts=MCTSConfig(budget_sims=64)), seed, episode,
                           sinks=sinks)
    planner = runner.agent.planner  # type: ignore[attr-defined]
    t = time.perf_counter()
    for step in STEPS:
        runner.run_step(*step)
    runner.finish()
    for s in sinks:
        close = getattr(s, "close", None)
        if close is not None:
            close()  # a recorder's last flush is part of what recording costs
    return planner.search_seconds, time.perf_counter() - t, planner.simulations_total


def _episode_sims_per_s(sinks: list[EventSink], seed: int = 0, episode: int = 0) -> float:
    """Simulations per second of wall time over a whole episode (all work included)."""
    _, wall, sims = _episode_cost(sinks, seed, episode)
    return sims / wall


class _FramesOnly:
    """A sink that asks for real camera frames and keeps nothing."""

    wants_frames = True
    wants_imagined_frames = False

    def handle(self, event: Any) -> None:
        """Drop the event."""


def _recording_costs(quick: bool) -> dict[str, Any]:
    """What recording an episode to .rrd costs: planning time and wall time with the rerun
    sink over those of the same episode without it, and bytes written; with the geometric
    oracle (real camera frames on and off) and with the MuJoCo world model (imagined frames
    of every evaluated node on and off).

    Planning is a small part of an episode (about 15 ms of 1.5 s with the oracle), so each
    recorded run is paired with a run without the sink just before it, over several episodes
    and repeats, and the ratio is one of summed times."""
    import rerun as rr

    from alp3d_viz.record.rerun_sink import RerunSink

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
                b = _episode_cost([], 0, e, wm)
                with tempfile.TemporaryDirectory() as d:
                    path = Path(d) / "b.rrd"
                    sink: EventSink = _FramesOnly()
                    if options is not None:
                        rec = rr.RecordingStream("alp3d-bench")
                        rec.set_log_time_enabled(False)
                        rec.save(str(path))
                        sink = RerunSink(rec, **options)
                    r = _episode_cost([sink], 0, e, wm)
                    if options is not None:
                        sizes.append(path.stat().st_size)
                if r[2] != b[2]:
                    raise RuntimeError("a sink changed what the planner did")
                base += b[:2]
                recorded += r[:2]
        out[f"record_planning_slowdown{suffix}"] = recorded[0] / base[0]
        out[f"record_episode_slowdown{suffix}"] = recorded[1] / base[1]
        if sizes:
            out[f"rrd_bytes_per_episode{suffix}"] = _stats(sizes)[0]
        out[f"episode_planning_s{'' if wm == 'geometric' else '_mujoco'}"] = (
            base[0] / (episodes * repeats))
    return out


def _viser_ratio(quick: bool) -> tuple[float | None, dict[str, Any]]:
    """Planning throughput of the live debugger (playing at full speed, drawing, one headless
    browser connected when chromium exists) over that of the same session headless."""
    try:
        from alp3d_viz.live.app import LiveApp
        from alp3d_viz.live.session import PlannerSession
    except ImportError:
        return None, {"viser": "not installed"}
    seconds = 8.0 if quick else 20.0
    cfg = AgentConfig(mcts=MCTSConfig(budget_sims=64))

    def measure(session: Any, duration: float) -> tuple[int, float, float]:
        """(simulations, planning seconds, wall seconds) playing at full speed."""
        session.set_speed(0.0)
        session.wait_for(lambda s: s.last_point != "none", 30)
        st = session.status()
        s0, p0, t0 = st.total_simulations, st.planning_seconds, time.perf_counter()
        session.play()
        time.sleep(duration)
        session.pause()
        session.wait_for(lambda s: not s.playing, 10)
        st = session.status()
        return st.total_simulations - s0, st.planning_seconds - p0, time.perf_counter() - t0

    # Headless before and after the live run (half the time each), so that a drift in the
    # machine's speed over the measurement cancels out of the ratio.
    headless = PlannerSession(cfg)
    headless.restart()
    before = measure(headless, seconds / 2)
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    app = LiveApp(cfg, port=port, start_playing=False, speed=0.0)
    info: dict[str, Any] = {"browser": False}
    stop = threading.Event()
    browser = threading.Thread(target=_browse, args=(app.url, stop, info), daemon=True)
    browser.start()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not info.get("loaded") and not info.get("error"):
        time.sleep(0.2)
    sims, planning, wall = measure(app.session, seconds)
    live, live_wall = sims / planning if planning > 0 else 0.0, sims / wall
    stop.set()
    browser.join(timeout=30)
    app.close()
    after = measure(headless, seconds / 2)
    headless.close()
    base = (before[0] + after[0]) / max(before[1] + after[1], 1e-9)
    base_wall = (before[0] + after[0]) / (before[2] + after[2])
    info.update(planning_sims_per_s_headless=base, planning_sims_per_s_live=live,
                wall_sims_per_s_headless=base_wall, wall_sims_per_s_live=live_wall,
                wall_ratio=live_wall / base_wall if base_wall else None)
    return live / base if base else None, info


def _browse(url: str, stop: threading.Event, info: dict[str, Any]) -> None:
    chromium = "/usr/bin/chromium"
    if not os.path.exists(chromium):
        info["error"] = "no chromium"
        return
    try:
        from playwright.sync_api import sync_playwright

        with tempfile.TemporaryDirectory() as profile, sync_playwright() as p:
            ctx = p.chromium.launch_persistent_context(
                profile, executable_path=chromium, headless=True,
                args=["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                      "--disable-background-networking", "--disable-component-update",
                      "--disable-sync", "--enable-unsafe-swiftshader"])
            page = ctx.new_page()
            page.goto(url)
            page.get_by_text("Step one planning cycle").wait_for(timeout=60_000)
            info["browser"] = info["loaded"] = True
            stop.wait(120)
            ctx.close()
    except Exception as exc:
        info["error"] = f"{type(exc).__name__}: {exc}"


def _tree_memory(actions_per_step: int) -> dict[str, Any]:
    """Nodes and bytes of the persistent tree over a long episode (no early stop)."""
    cfg = AgentConfig(actions_per_step=actions_per_step, stop_radius_m=0.0,
                      mcts=MCTSConfig(budget_sims=64))
    gc.collect()
    tracemalloc.start()
    runner = EpisodeRunner(cfg, 0, 0)
    for step in STEPS:
        runner.run_step(*step)
    tree = runner.agent.planner.tree  # type: ignore[attr-defined]
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    b, d = cfg.mcts.branching, cfg.mcts.depth
    bound = runner.actions_total * (sum(b**k for k in range(1, d + 1)) + 2) + 1
    runner.finish()
    return {"actions": runner.actions_total, "nodes": len(tree),
            "node_bound": bound, "bytes_peak": peak}


def run_bench(*, quick: bool = False, progress: Callable[[str], None] = print) -> dict[str, Any]:
    """Measure everything; returns the flat results."""
    scene = build_scene()
    bridge = KinematicBridge(scene)
    sample_targets(scene, 0, 0, bridge)
    r: dict[str, Any] = {"quick": quick, "machine": machine()}
    reps = 5 if quick else 15
    n_calls = 5_000 if quick else 50_000

    progress("bridge")
    import mujoco

    m, d = scene.model, scene.new_data()
    q = scene.home_q.copy()
    r["fk_us"], r["fk_us_iqr"] = _repeat(lambda: _per_call_us(lambda: bridge.c2w(q), n_calls),
                                         reps)
    r["mj_kinematics_us"], r["mj_kinematics_us_iqr"] = _repeat(
        lambda: _per_call_us(lambda: mujoco.mj_kinematics(m, d), n_calls), reps)

    progress("world models")
    geo = GeometricOracle(scene.T_cam_tcp)
    c2ws = np.stack([bridge.c2w(bridge.clip(q + 0.1 * k)) for k in range(4)])
    r["node_us_geometric"], r["node_us_geometric_iqr"] = _repeat(
        lambda: _per_call_us(lambda: render_batch(geo, c2ws), n_calls // 10) / 4, reps)
    wm = MuJoCoWorldModel(scene)
    wm.set_belief(sample_targets(scene, 0, 0, bridge).positions)
    r["planning_frame_ms_mujoco"], r["planning_frame_ms_mujoco_iqr"] = _repeat(
        lambda: _per_call_us(lambda: wm.render(c2ws[0]), 20) / 1e3, reps)
    big = MuJoCoWorldModel(scene, hw=scene.config.real_hw)
    big.set_belief(wm.belief)
    r["frame_ms_mujoco_240x320"], r["frame_ms_mujoco_240x320_iqr"] = _repeat(
        lambda: _per_call_us(lambda: big.render(c2ws[0]), 10) / 1e3, reps)
    try:
        from alp3d_core.latent import load_latent_world_model

        lat = load_latent_world_model(scene)
        r["node_ms_latent"], r["node_ms_latent_iqr"] = _repeat(
            lambda: _per_call_us(lambda: lat.render_batch(c2ws), 200) / 4 / 1e3, reps)
    except Exception as exc:  # torch missing or no checkpoint: report, do not fail
        r["node_ms_latent"] = None
        r["latent_error"] = str(exc)

    progress("planner")
    sims = 20_000 if quick else 100_000
    r["sims_per_s_geometric"], r["sims_per_s_geometric_iqr"] = _repeat(
        lambda: _sims_per_s(scene, bridge, geo, sims), 3 if quick else 5)

    def cycle(wm_: Any, sinks: Callable[[], list[EventSink]] | None = None) -> float:
        p = _planner(scene, bridge, wm_, 64, sinks() if sinks else None)
        t = time.perf_counter()
        p.search()
        return (time.perf_counter() - t) * 1e3

    r["cycle_ms_d2b4_geometric"], r["cycle_ms_d2b4_geometric_iqr"] = _repeat(
        lambda: cycle(geo), reps * 4)
    r["cycle_ms_d2b4_geometric_listsink"], _ = _repeat(lambda: cycle(geo, lambda: [ListSink()]),
                                                       reps * 4)
    r["planning_ratio_list"] = r["cycle_ms_d2b4_geometric"] / r["cycle_ms_d2b4_geometric_listsink"]
    r["cycle_ms_d2b4_mujoco"], r["cycle_ms_d2b4_mujoco_iqr"] = _repeat(lambda: cycle(wm), reps)
    r["sims_per_s_mujoco"] = 64 / (r["cycle_ms_d2b4_mujoco"] / 1e3)
    p2 = _planner(scene, bridge, wm, 1, seconds=2.0)
    p2.search()
    r["nodes_in_2s_mujoco"] = len(p2.tree)
    r["sims_in_2s_mujoco"] = p2.simulations_total

    progress("growth")
    budgets = [10, 100, 1_000, 10_000] + ([] if quick else [100_000])
    growth = {}
    for b in budgets:
        p = _planner(scene, bridge, geo, b)
        t = time.perf_counter()
        p.search()
        growth[str(b)] = (time.perf_counter() - t) * 1e3
    r["planning_ms_by_budget"] = growth
    mem = _tree_memory(10 if quick else 40)
    r.update({f"tree_{k}": v for k, v in mem.items()})

    progress("sinks")
    ep_reps = 1 if quick else 3
    base = _stats([_episode_sims_per_s([], 0, e) for e in range(ep_reps)])[0]
    r["episode_sims_per_s_no_sink"] = base
    listed = _stats([_episode_sims_per_s([ListSink()], 0, e) for e in range(ep_reps)])[0]
    r["sink_ratio_list"] = listed / base
    try:
        r.update(_recording_costs(quick))
        # Whole-episode throughput with the recorder, as for the other sinks (a ratio to no
        # sink: below 1 is slower).
        r["sink_ratio_rerun"] = 1 / r["record_episode_slowdown"]
        r["sink_ratio_rerun_no_frames"] = 1 / r["record_episode_slowdown_no_frames"]
    except ImportError:
        r["sink_ratio_rerun"] = r["rrd_bytes_per_episode"] = None
    ratio, info = _viser_ratio(quick)
    # The user-facing figure: simulations per wall second, live vs headless. The ratio of
    # simulations per second of planning time alone is noisier (it moves with the mix of
    # expanding and revisiting simulations) and is kept as detail.
    r["sink_ratio_viser"] = info.get("wall_ratio")
    r["planning_ratio_viser"] = ratio
    r["viser_detail"] = info

    progress("E3")
    from alp3d_core.e3 import DEFAULT_VARIANTS, run_e3, variant_configs

    configs = variant_configs(AgentConfig(), DEFAULT_VARIANTS)
    t = time.perf_counter()
    run_e3(configs, seeds=[0], episodes=2, workers=2)
    r["e3_small_s_workers2"] = time.perf_counter() - t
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


def table(r: dict[str, Any]) -> str:
    """Markdown: each figure beside the paper's and the floor, as ratios."""
    def f(x: Any, fmt: str = "{:.2f}") -> str:
        return "—" if x is None else fmt.format(x)

    m = r["machine"]
    rows = [
        ("FK q -> c2w (bridge)", f(r["fk_us"]) + " us", "500 us",
         f"{PAPER['fk_us'] / r['fk_us']:.0f}x faster", f"{r['fk_us'] / r['mj_kinematics_us']:.1f}x "
         f"mj_kinematics ({f(r['mj_kinematics_us'])} us)"),
        ("geometric oracle, per node (batch of 4)", f(r["node_us_geometric"]) + " us", "—", "", ""),
        ("MuJoCo world model, 64x64 RGB-D-seg frame", f(r["planning_frame_ms_mujoco"]) + " ms",
         "~2400 ms", f"{PAPER['planning_frame_ms'] / r['planning_frame_ms_mujoco']:.0f}x faster",
         ""),
        ("MuJoCo world model, 240x320 frame", f(r["frame_ms_mujoco_240x320"]) + " ms",
         "~2400 ms", "", ""),
        ("latent world model, per node (batch of 4)", f(r["node_ms_latent"], "{:.3f}") + " ms",
         "~2400 ms per frame", "" if r["node_ms_latent"] is None else
         f"{PAPER['planning_frame_ms'] / r['node_ms_latent']:,.0f}x faster", ""),
        ("simulations / s, geometric, no sink", f(r["sims_per_s_geometric"], "{:,.0f}"), "—",
         "", f"{1e6 / r['sims_per_s_geometric'] / r['fk_us']:.1f} FK calls per simulation"),
        ("one D=2, B=4 cycle (64 sims), geometric", f(r["cycle_ms_d2b4_geometric"], "{:.3f}")
         + " ms", "—", "", ""),
        ("  same with the in-memory sink", f(r["cycle_ms_d2b4_geometric_listsink"], "{:.3f}")
         + " ms", "—", "", f"{1 / r['planning_ratio_list']:.2f}x slower"),
        ("one D=2, B=4 cycle, MuJoCo world model", f(r["cycle_ms_d2b4_mujoco"]) + " ms", "—", "",
         ""),
        ("nodes rendered in a 2 s budget, MuJoCo WM", f"{2000 / r['planning_frame_ms_mujoco']:.0f}"
         " (render-bound capacity)", "~5 (capacity 20)", "", f"a 2 s D=2, B=4 search needed "
         f"{r['nodes_in_2s_mujoco']} nodes and ran {r['sims_in_2s_mujoco']:,} simulations"),
        ("persistent tree over a long episode", f"{r['tree_nodes']} nodes, "
         f"{r['tree_bytes_peak'] / 1e6:.1f} MB peak", "—", "",
         f"bound {r['tree_node_bound']} = actions x (B + B^2 + 2) + 1"),
        ("planning throughput, in-memory sink", f(r["planning_ratio_list"]) + "x", "—", "",
         f"whole episode: {f(r['sink_ratio_list'])}x (real frames rendered for it)"),
        ("recording to .rrd: planning time per episode", f(r.get("record_planning_slowdown"))
         + "x", "—", "", f"without real frames {f(r.get('record_planning_slowdown_no_frames'))}x;"
         f" MuJoCo WM with imagined frames {f(r.get('record_planning_slowdown_imagined'))}x, "
         f"without {f(r.get('record_planning_slowdown_mujoco_no_imagined'))}x; no recorder, "
         f"only rendering the real frames: {f(r.get('record_planning_slowdown_frames_only'))}x"),
        ("recording to .rrd: whole episode wall time", f(r.get("record_episode_slowdown"))
         + "x", "—", "", f"without real frames {f(r.get('record_episode_slowdown_no_frames'))}x;"
         f" MuJoCo WM with imagined frames {f(r.get('record_episode_slowdown_imagined'))}x"),
        ("simulations / wall second, live viser + browser", f(r["sink_ratio_viser"]) + "x",
         "—", "", f"playing at full speed, drawing, browser connected: "
         f"{r['viser_detail'].get('browser')}"),
        ("bytes per recorded episode", f(r.get("rrd_bytes_per_episode"), "{:,.0f}"), "—", "",
         f"no real frames: {f(r.get('rrd_bytes_per_episode_no_frames'), '{:,.0f}')}; MuJoCo WM "
         f"with imagined frames: {f(r.get('rrd_bytes_per_episode_imagined'), '{:,.0f}')}, "
         f"without: {f(r.get('rrd_bytes_per_episode_mujoco_no_imagined'), '{:,.0f}')}"),
        ("E3 small run (1 seed x 2 episodes), --workers 2", f(r.get("e3_small_s_workers2"),
                                                             "{:.1f}") + " s", "—", "", ""),
        ("E3 full default run, serial", f(r.get("e3_full_s_serial"), "{:.1f}") + " s", "—", "",
         ""),
        ("E3 full default run, --workers 2", f(r.get("e3_full_s_workers2"), "{:.1f}") + " s", "—",
         "", ""),
    ]
    growth = ", ".join(f"{k}: {v:.1f} ms" for k, v in r["planning_ms_by_budget"].items())
    out = [f"Measured {m['date']} on {m['cpu']}, {m['cores']} cores, Python {m['python']}"
           f"{' (quick run)' if r['quick'] else ''}.", "",
           "| figure | alp3d | paper | vs paper | vs floor / notes |", "|---|---|---|---|---|"]
    out += [f"| {a} | {b} | {c} | {d} | {e} |" for a, b, c, d, e in rows]
    out += ["", f"Planning time by simulation budget (geometric oracle): {growth}."]
    return "\n".join(out)


def _write_readme(path: Path, text: str) -> None:
    start, end = "<!-- bench:start -->", "<!-- bench:end -->"
    content = path.read_text()
    if start not in content or end not in content:
        content += f"\n\n## Performance\n\n{start}\n{end}\n"
    head, rest = content.split(start, 1)
    _, tail = rest.split(end, 1)
    path.write_text(f"{head}{start}\n{text}\n{end}{tail}")


def _cmd_bench(a: Any) -> int:
    from alp3d_core.cli import writable_path

    out = writable_path(a.json, "--json")
    readme = Path(a.readme) if a.readme else None
    t = time.perf_counter()
    r = run_bench(quick=a.quick, progress=lambda s: print(f"… {s}", flush=True))
    r["bench_s"] = time.perf_counter() - t
    text = table(r)
    print(text)
    if out is not None:
        out.write_text(json.dumps(r, indent=1))
        print(f"wrote {out}")
    if readme is not None:
        _write_readme(readme, text + f"\n\nCommand: `alp3d bench{' --quick' if a.quick else ''}`"
                      f" ({r['bench_s']:.0f} s).")
        print(f"updated {readme}")
    return 0


def register(sub: Any) -> None:
    """Add ``alp3d bench``."""
    p = sub.add_parser("bench", help="measure speed and scale")
    p.add_argument("--json", help="write the figures to this JSON file")
    p.add_argument("--quick", action="store_true", help="a short run (about a minute)")
    p.add_argument("--readme", help="write the table into this README's performance section")
    p.set_defaults(func=_cmd_bench)

