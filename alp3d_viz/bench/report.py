"""The ``alp3d bench`` table, and writing it into a README's performance section."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from alp3d_core.files import atomic_write_text
from alp3d_viz.bench.measure import PAPER

__all__ = ["table", "write_readme"]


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
         f" MuJoCo WM with imagined frames {f(r.get('record_episode_slowdown_imagined'))}x; "
         f"no recorder, only rendering the real RGB frames it records (light visual meshes, "
         f"software GL, their own thread): "
         f"{f(r.get('record_episode_slowdown_frames_only'))}x"),
        ("simulations / wall second, live viser + browser", f(r["sink_ratio_viser"]) + "x",
         "—", "", f"playing at full speed, drawing, browser connected: "
         f"{r['viser_detail'].get('browser')}"),
        *[(f"live debugger: click to drawn frame, "
           f"{f(r.get(f'live_nodes_{size}'), '{:,.0f}')}-node tree",
           f"{f(r.get(f'live_update_ms_{size}'), '{:.0f}')} ms", "—", "",
           f"max {f(r.get(f'live_update_ms_{size}_max'), '{:.0f}')} ms over the runs, "
           "headless chromium, one 64-simulation cycle on a grown tree; around Playwright's "
           f"calls {f(r.get(f'live_update_outside_ms_{size}'), '{:.0f}')} ms"
           + (f"; bare viser point-cloud update of the same size "
              f"{f(r.get('live_floor_ms_10k'), '{:.0f}')} ms "
              f"({f(r.get('live_floor_ratio_10k'))}x; around Playwright's calls "
              f"{f(r.get('live_floor_outside_ms_10k'), '{:.0f}')} ms)" if size == "10k"
              else ""))
          for size in ("100", "1k", "10k")],
        ("live debugger: bytes sent per redraw, largest tree",
         f(r.get("live_redraw_bytes_10k"), "{:,.0f}"), "—", "",
         f"{f(r.get('live_redraw_share_10k'))} of a whole-tree redraw "
         f"({f(r.get('live_redraw_bytes_full_10k'), '{:,.0f}')} bytes)"),
        ("inspect: click to drawn frame, sample recording",
         f"{f(r.get('inspect_step_ms'), '{:.0f}')} ms", "—", "",
         f"max {f(r.get('inspect_step_ms_max'), '{:.0f}')} ms over forward and back steps "
         f"of a cycle, an action and an E3 step (around Playwright's calls "
         f"{f(r.get('inspect_step_outside_ms'), '{:.0f}')} ms); the scrub bar to a point: "
         f"median {f(r.get('inspect_scrub_ms'), '{:.0f}')} ms, max "
         f"{f(r.get('inspect_scrub_ms_max'), '{:.0f}')} ms; the page settles "
         f"{f(r.get('inspect_open_s'), '{:.1f}')} s after opening"),
        ("live server memory at the largest settings", f(r.get("live_rss_mb_max"), "{:,.0f}")
         + " MB max", "—", "", f"alp3d live {r.get('live_rss_settings', '')}, playing "
         f"{f(r.get('live_rss_minutes'), '{:g}')} min, tree cap "
         f"{f(r.get('live_rss_node_cap'), '{:,.0f}')} nodes; "
         f"{f(r.get('live_rss_mb_growth_second_half'), '{:+,.0f}')} MB over the second half"),
        ("bytes per recorded episode", f(r.get("rrd_bytes_per_episode"), "{:,.0f}"), "—", "",
         f"no real frames: {f(r.get('rrd_bytes_per_episode_no_frames'), '{:,.0f}')}; MuJoCo WM "
         f"with imagined frames: {f(r.get('rrd_bytes_per_episode_imagined'), '{:,.0f}')}, "
         f"without: {f(r.get('rrd_bytes_per_episode_mujoco_no_imagined'), '{:,.0f}')}"),
        ("E3 small run (1 seed x 2 episodes), --workers 2", f(r.get("e3_small_s_workers2"),
                                                             "{:.1f}") + " s", "—", "", ""),
        ("same small run, --executor ray (local cluster, 2 CPUs)", f(r.get("e3_small_s_ray"),
                                                                    "{:.1f}") + " s", "—", "",
         f"local processes: {f(r.get('e3_small_s_local'), '{:.1f}')} s; Ray adds "
         f"{f(r.get('ray_overhead_per_episode_ms'), '{:.0f}')} ms per episode, plus "
         f"{f(r.get('ray_start_s'), '{:.1f}')} s to start the cluster"),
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


def write_readme(path: Path, text: str) -> None:
    start, end = "<!-- bench:start -->", "<!-- bench:end -->"
    content = path.read_text()
    if start not in content or end not in content:
        content += f"\n\n## Performance\n\n{start}\n{end}\n"
    head, rest = content.split(start, 1)
    _, tail = rest.split(end, 1)
    atomic_write_text(path, f"{head}{start}\n{text}\n{end}{tail}")
