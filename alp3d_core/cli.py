"""The ``alp3d`` command line.

Subcommands: ``verify`` (Phase 0-1 checks), ``e3`` (the benchmark), and, when the viz extra
is installed, ``live``, ``record``, ``replay`` and ``inspect`` (see ``alp3d_viz``), and
``bench``. Bad arguments are reported in one line before any work starts.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from alp3d_core.config import VARIANTS, AgentConfig
from alp3d_core.errors import Alp3dError

__all__ = ["add_agent_arguments", "agent_config_from_args", "main"]

Command = Callable[[argparse.Namespace], int]


class UsageError(Alp3dError):
    """A command-line argument is not acceptable."""


def _int_list(text: str, what: str) -> list[int]:
    try:
        values = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise UsageError(f"--{what} must be comma-separated integers, got {text!r}") from None
    if not values:
        raise UsageError(f"--{what} must name at least one integer")
    return values


def writable_path(path: str | None, flag: str) -> Path | None:
    """Check, before any work, that ``path`` can be written; returns it as a Path."""
    if path is None:
        return None
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise UsageError(f"{flag} {path} is a folder; give a file path")
    if not parent.is_dir():
        raise UsageError(f"{flag} {path}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise UsageError(f"{flag} {path} is not writable")
    return p


def add_agent_arguments(p: argparse.ArgumentParser) -> None:
    """Planner and protocol flags shared by ``e3``, ``record`` and ``live``."""
    g = p.add_argument_group("planner (defaults come from --preset)")
    g.add_argument("--preset", default="alp3d", help="alp3d (project defaults) or paper")
    g.add_argument("--depth", "-D", type=int, help="lookahead depth D")
    g.add_argument("--branching", "-B", type=int, help="candidate actions per node B")
    g.add_argument("--c", type=float, help="UCB constant used with F4")
    g.add_argument("--sims", type=int, help="simulations per planning cycle")
    g.add_argument("--seconds", type=float, help="wall-clock budget per cycle instead of --sims")
    for fix, text in (("f1", "max-Q action choice, zero action filtered"),
                      ("f2", "reset depths after re-rooting"), ("f3", "max backup"),
                      ("f4", "small UCB constant")):
        g.add_argument(f"--{fix}", action=argparse.BooleanOptionalAction, default=None,
                       help=f"{fix.upper()}: {text}")
    g.add_argument("--scorer", help="exact, hybrid, semantic or latent")
    g.add_argument("--world-model", help="geometric, mujoco or latent")
    g.add_argument("--sampler", help="joint (paper) or directed (project)")
    g.add_argument("--sigma", type=float, help="Gaussian joint-delta scale (rad)")
    g.add_argument("--action-scale", type=float, help="largest joint change of an action (rad)")
    g.add_argument("--threshold", type=float, help="success radius (m)")
    g.add_argument("--actions-per-step", type=int, help="physical actions per step")
    g.add_argument("--stop-radius", type=float, help="end a step early within this radius (m)")


def agent_config_from_args(a: argparse.Namespace, variant: str | None = None) -> AgentConfig:
    """The preset, overridden by whatever flags were given (validated by the configs)."""
    from alp3d_core.presets import preset

    cfg = preset(a.preset)
    mcts: dict[str, Any] = {}
    for flag, name in (("depth", "depth"), ("branching", "branching"), ("c", "c"),
                       ("sims", "budget_sims"), ("seconds", "budget_seconds"),
                       ("f1", "f1_max_q"), ("f2", "f2_reset_depths"), ("f3", "f3_max_backup"),
                       ("f4", "f4_small_c")):
        if getattr(a, flag, None) is not None:
            mcts[name] = getattr(a, flag)
    sampler: dict[str, Any] = {}
    for flag, name in (("sampler", "kind"), ("sigma", "sigma_rad"),
                       ("action_scale", "max_step_rad")):
        if getattr(a, flag, None) is not None:
            sampler[name] = getattr(a, flag)
    top: dict[str, Any] = {}
    for flag, name in (("scorer", "scorer"), ("world_model", "world_model"),
                       ("threshold", "threshold_m"), ("actions_per_step", "actions_per_step"),
                       ("stop_radius", "stop_radius_m")):
        if getattr(a, flag, None) is not None:
            top[name] = getattr(a, flag)
    if variant is not None:
        top["variant"] = variant
    return dataclasses.replace(cfg, mcts=dataclasses.replace(cfg.mcts, **mcts),
                               sampler=dataclasses.replace(cfg.sampler, **sampler), **top)


def _cmd_verify(a: argparse.Namespace) -> int:
    from alp3d_core.verify import run_verify, table, verdicts

    out = writable_path(a.json, "--json")
    r = run_verify(seed=a.seed)
    print(table(r))
    if out is not None:
        out.write_text(json.dumps(r, indent=2))
        print(f"wrote {out}")
    return 0 if all(verdicts(r).values()) else 1


def _cmd_e3(a: argparse.Namespace) -> int:
    from tqdm import tqdm

    from alp3d_core.e3 import run_e3, variant_configs
    from alp3d_core.report import e3_table, plot_e3

    variants = [v.strip() for v in a.variants.split(",") if v.strip()]
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown or not variants:
        raise UsageError(f"--variants: unknown {', '.join(map(repr, unknown)) or 'empty list'}; "
                         f"choose from {', '.join(VARIANTS)}")
    seeds = _int_list(a.seeds, "seeds")
    if a.episodes < 1:
        raise UsageError(f"--episodes must be a positive integer, got {a.episodes}")
    if a.workers < 1:
        raise UsageError(f"--workers must be a positive integer, got {a.workers}")
    out = writable_path(a.out, "--out")
    plot = writable_path(a.plot, "--plot")
    base = agent_config_from_args(a)
    configs = variant_configs(base, variants)
    bar = tqdm(total=len(variants) * len(seeds) * a.episodes, unit="ep", disable=a.quiet,
               dynamic_ncols=True)

    def progress(variant: str, done: int, total: int) -> None:
        bar.set_description(variant)
        bar.update(done - bar.n)

    try:
        doc = run_e3(configs, seeds=seeds, episodes=a.episodes, workers=a.workers,
                     preset=a.preset, progress=progress)
    finally:
        bar.close()
    print(e3_table(doc))
    if out is not None:
        out.write_text(json.dumps(doc, indent=1))
        print(f"wrote {out}")
    if plot is not None:
        plot_e3(doc, plot)
        print(f"wrote {plot}")
    return 0


def _cmd_train_wm(a: argparse.Namespace) -> int:
    import dataclasses as dc
    import time as _time

    from tqdm import tqdm

    from alp3d_core.latent import CHECKPOINT, LatentConfig, train_latent
    from alp3d_core.scene import build_scene

    out = writable_path(a.out, "--out") or CHECKPOINT
    cfg = LatentConfig()
    overrides = {k: getattr(a, k) for k in ("steps", "scenes", "batch", "seed")
                 if getattr(a, k) is not None}
    cfg = dc.replace(cfg, **overrides)
    t0 = _time.perf_counter()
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
    print(f"trained {cfg.steps} steps in {_time.perf_counter() - t0:.0f} s: loss "
          f"{h[0]['loss']:.4f} -> {h[-1]['loss']:.4f}; held-out prediction error relative to "
          f"the latent variance {h[0]['val_rel_error']:.3f} -> {h[-1]['val_rel_error']:.3f}; "
          f"latent std {h[-1]['latent_std']:.2f} (a collapsed encoder would give 0)")
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB)")
    return 0


def _cmd_calibrate_alpha(a: argparse.Namespace) -> int:
    from alp3d_core.latent import calibration_traces, drift_at_step5, load_latent_world_model
    from alp3d_core.scene import build_scene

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


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="alp3d", description="3D-Anchored Lookahead Planning "
                                "for a MuJoCo Franka Panda, and its visual debugger.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    v = sub.add_parser("verify", help="the paper's Phase 0-1 checks")
    v.add_argument("--json", help="write the figures to this JSON file")
    v.add_argument("--seed", type=int, default=0)
    v.set_defaults(func=_cmd_verify)
    e = sub.add_parser("e3", help="run the E3 benchmark")
    e.add_argument("--variants", default="greedy,greedy-memory,mcts-d1,3d-alp",
                   help=f"comma-separated, from: {', '.join(VARIANTS)}")
    e.add_argument("--seeds", default="0,1,2")
    e.add_argument("--episodes", type=int, default=30, help="episodes per seed")
    e.add_argument("--workers", type=int, default=1, help="worker processes")
    e.add_argument("--out", help="results JSON (E3.md's shape)")
    e.add_argument("--plot", help="per-step success figure (PNG)")
    e.add_argument("--quiet", action="store_true", help="no progress bar")
    add_agent_arguments(e)
    e.set_defaults(func=_cmd_e3)
    t = sub.add_parser("train-wm", help="train the latent world model")
    t.add_argument("--out", help="checkpoint path (default: the one shipped in the package)")
    t.add_argument("--steps", type=int)
    t.add_argument("--scenes", type=int, help="E3 scenes to render training frames in")
    t.add_argument("--batch", type=int)
    t.add_argument("--seed", type=int)
    t.add_argument("--quiet", action="store_true")
    t.set_defaults(func=_cmd_train_wm)
    c = sub.add_parser("calibrate-alpha", help="line search of the anchor blend (paper Eq. 2)")
    c.add_argument("--checkpoint", help="a latent checkpoint (default: the shipped one)")
    c.add_argument("--episodes", type=int, default=5, help="held-out calibration episodes")
    c.add_argument("--seed", type=int, default=0)
    c.set_defaults(func=_cmd_calibrate_alpha)
    for register in _extensions():
        register(sub)
    return p


def _extensions() -> list[Callable[[Any], None]]:
    """Subcommands that live outside the core (the viz package, the benchmark)."""
    regs: list[Callable[[Any], None]] = []
    try:
        from alp3d_viz.cli import register as viz_register
    except ImportError:
        pass
    else:
        regs.append(viz_register)
    try:
        from alp3d_viz.bench import register as bench_register
    except ImportError:
        pass
    else:
        regs.append(bench_register)
    return regs


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``alp3d`` console script."""
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except Alp3dError as exc:
        print(f"alp3d {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"alp3d {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
