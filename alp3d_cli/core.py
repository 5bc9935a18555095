"""The core's subcommands: ``verify`` (Phase 0-1 checks), ``e3`` (the benchmark), ``train-wm``
and ``calibrate-alpha`` (the latent world model)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tqdm import tqdm

from alp3d_cli.args import (
    UsageError,
    add_agent_arguments,
    agent_config_from_args,
    count,
    index,
    int_list,
    scene_config_from_args,
    writable_path,
)
from alp3d_cli.batch import (
    add_executor_arguments,
    executor_from_args,
    register_sweep,
    variants_arg,
    workers_arg,
)
from alp3d_core.config import VARIANTS
from alp3d_core.e3.benchmark import run_e3, variant_configs
from alp3d_core.e3.tables import e3_table
from alp3d_core.e3.verify import run_verify, table, verdicts
from alp3d_core.files import atomic_write_text
from alp3d_core.robot import build_scene
from alp3d_core.training.calibration import calibration_traces, drift_at_step5
from alp3d_core.training.latent import train_latent
from alp3d_core.world_models.latent import CHECKPOINT, LatentConfig, load_latent_world_model

__all__ = ["register"]


def _figure_plotter() -> Callable[[dict[str, Any], Path], None]:
    """The E3 figure needs the viz extra (matplotlib); say so before any work."""
    try:
        from alp3d_viz.figures import plot_e3  # noqa: PLC0415 - the viz extra, only for --plot
    except ImportError as exc:
        raise UsageError(f"--plot needs the viz extra ({exc.name} is missing): "
                         "pip install 'alp3d[viz]'") from None
    return plot_e3


def _cmd_verify(a: argparse.Namespace) -> int:
    out = writable_path(a.json, "--json")
    r = run_verify(seed=a.seed)
    print(table(r))
    if out is not None:
        atomic_write_text(out, json.dumps(r, indent=2))
        print(f"wrote {out}")
    return 0 if all(verdicts(r).values()) else 1


def _cmd_e3(a: argparse.Namespace) -> int:
    variants = variants_arg(a.variants)
    if a.match_compute is not None:
        if a.match_compute not in VARIANTS:
            raise UsageError(f"--match-compute: unknown variant {a.match_compute!r}; choose "
                             f"from {', '.join(VARIANTS)}")
        if a.match_compute not in variants:
            variants.insert(0, a.match_compute)
    seeds = int_list(a.seeds, "seeds")
    if a.episodes < 1:
        raise UsageError(f"--episodes must be a positive integer, got {a.episodes}")
    workers = workers_arg(a)
    executor = executor_from_args(a, chunksize=len(variants))
    out = writable_path(a.out, "--out")
    plot = writable_path(a.plot, "--plot")
    if plot is not None and plot.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise UsageError(f"--plot {plot}: give a .png, .pdf or .svg file")
    plot_figure = _figure_plotter() if plot is not None else None
    base = agent_config_from_args(a)
    scene = scene_config_from_args(a)
    configs = variant_configs(base, variants)
    bar = tqdm(total=len(variants) * len(seeds) * a.episodes, unit="ep", disable=a.quiet,
               dynamic_ncols=True)

    def progress(variant: str, done: int, total: int) -> None:
        bar.set_description(variant)
        bar.update(done - bar.n)

    try:
        doc = run_e3(configs, seeds=seeds, episodes=a.episodes, workers=workers,
                     preset=a.preset, match_compute=a.match_compute, progress=progress,
                     scene_config=scene, executor=executor)
    finally:
        bar.close()
        if executor is not None:
            executor.close()
    print(e3_table(doc))
    if out is not None:
        atomic_write_text(out, json.dumps(doc, indent=1))
        print(f"wrote {out}")
    if plot is not None and plot_figure is not None:
        plot_figure(doc, plot)
        print(f"wrote {plot}")
    return 0


def _cmd_train_wm(a: argparse.Namespace) -> int:
    out = writable_path(a.out, "--out") or CHECKPOINT
    cfg = LatentConfig()
    overrides = {k: getattr(a, k) for k in ("steps", "scenes", "batch", "seed")
                 if getattr(a, k) is not None}
    cfg = dataclasses.replace(cfg, **overrides)
    t0 = time.perf_counter()
    data_bar = tqdm(total=cfg.scenes, desc="rendering frames", unit="scene", disable=a.quiet)
    bar = tqdm(total=cfg.steps, desc="training", unit="step", disable=a.quiet)

    def on_data(done: int, total: int) -> None:
        data_bar.update(done - data_bar.n)

    def on_step(done: int, total: int, loss: float, val: float) -> None:
        bar.update(done - bar.n)
        bar.set_postfix(loss=f"{loss:.4f}", val_rel_error=f"{val:.3f}")

    try:
        result = train_latent(build_scene(), cfg, out=out, progress=on_step,
                              data_progress=on_data)
    finally:
        data_bar.close()
        bar.close()
    h = result["history"]
    print(f"trained {cfg.steps} steps in {time.perf_counter() - t0:.0f} s: loss "
          f"{h[0]['loss']:.4f} -> {h[-1]['loss']:.4f}; held-out prediction error relative to "
          f"the latent variance {h[0]['val_rel_error']:.3f} -> {h[-1]['val_rel_error']:.3f}; "
          f"latent std {h[-1]['latent_std']:.2f} (a collapsed encoder would give 0)")
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB)")
    return 0


def _cmd_calibrate_alpha(a: argparse.Namespace) -> int:
    scene = build_scene()
    wm = load_latent_world_model(scene, Path(a.checkpoint) if a.checkpoint else None)
    traces = calibration_traces(a.episodes, a.seed)
    rows = [(str(alpha), drift_at_step5(wm, traces, alpha))
            for alpha in (0.5, 0.6, 0.7, 0.8, 0.9)]
    rows.append(("no blending", drift_at_step5(wm, traces, None)))
    print(f"anchor drift at the end of step 5 ({a.episodes} held-out episodes, relative L2 of "
          "the predicted vs encoded latent)")
    print("| alpha | drift |\n|---|---|")
    for alpha, d in rows:
        print(f"| {alpha} | {d:.4f} |")
    best = min(rows[:-1], key=lambda r: r[1])
    print(f"best alpha: {best[0]} (paper: 0.7, similar in [0.6, 0.8])")
    return 0


def register(sub: Any) -> None:
    """Add the core's subcommands to the ``alp3d`` parser."""
    v = sub.add_parser("verify", help="the paper's Phase 0-1 checks")
    v.add_argument("--json", help="write the figures to this JSON file")
    v.add_argument("--seed", type=index, default=0)
    v.set_defaults(func=_cmd_verify)
    e = sub.add_parser("e3", help="run the E3 benchmark")
    e.add_argument("--variants", default="greedy,greedy-memory,mcts-d1,3d-alp",
                   help=f"comma-separated, from: {', '.join(VARIANTS)}")
    e.add_argument("--seeds", default="0,1,2")
    e.add_argument("--episodes", type=count, default=30, help="episodes per seed")
    e.add_argument("--out", help="results JSON (E3.md's shape)")
    e.add_argument("--plot", help="per-step success figure (PNG)")
    e.add_argument("--match-compute", metavar="VARIANT",
                   help="run VARIANT first, then give greedy, greedy-memory and cem-memory as "
                        "many candidates per action as VARIANT's mean world-model calls")
    e.add_argument("--quiet", action="store_true", help="no progress bar")
    add_agent_arguments(e)
    add_executor_arguments(e)
    e.set_defaults(func=_cmd_e3)
    register_sweep(sub)
    t = sub.add_parser("train-wm", help="train the latent world model")
    t.add_argument("--out", help="checkpoint path (default: the one shipped in the package)")
    t.add_argument("--steps", type=count)
    t.add_argument("--scenes", type=count, help="E3 scenes to render training frames in")
    t.add_argument("--batch", type=count)
    t.add_argument("--seed", type=index)
    t.add_argument("--quiet", action="store_true")
    t.set_defaults(func=_cmd_train_wm)
    c = sub.add_parser("calibrate-alpha", help="line search of the anchor blend (paper Eq. 2)")
    c.add_argument("--checkpoint", help="a latent checkpoint (default: the shipped one)")
    c.add_argument("--episodes", type=count, default=5, help="held-out calibration episodes")
    c.add_argument("--seed", type=index, default=0)
    c.set_defaults(func=_cmd_calibrate_alpha)
