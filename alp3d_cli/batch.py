"""Where batch runs go: the executor flags ``e3`` and ``sweep`` share, and ``alp3d sweep``."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from tqdm import tqdm

from alp3d_cli.args import (
    UsageError,
    add_agent_arguments,
    agent_config_from_args,
    count,
    int_list,
    scene_config_from_args,
)
from alp3d_core.config import VARIANTS
from alp3d_core.e3.sweep import (
    Sweep,
    configuration_name,
    grid,
    parse_value,
    read_sweep_file,
    run_sweep,
    summary_table,
)
from alp3d_core.executors import EXECUTORS, Executor, make_executor, ray_missing

__all__ = ["add_executor_arguments", "executor_from_args", "register_sweep", "variants_arg",
           "workers_arg"]


def add_executor_arguments(p: argparse.ArgumentParser) -> None:
    """``--executor`` and what the Ray executor takes."""
    g = p.add_argument_group("where episodes run")
    g.add_argument("--executor", default="local",
                   help="local (this machine's processes, the default) or ray")
    g.add_argument("--workers", type=count, help="local: worker processes (default 1, at most "
                   "the CPU count, or --workers-max); ray without --ray-address: the CPUs of "
                   "the local cluster it starts (default: all)")
    g.add_argument("--workers-max", type=count, help="allow more local workers than CPUs")
    g.add_argument("--ray-address", help="a Ray cluster to submit to, e.g. ray://HEAD:10001 "
                   "or auto (default: start a local one)")
    g.add_argument("--cpus-per-episode", type=float, default=1.0,
                   help="Ray: CPUs each episode task asks for (default 1)")
    g.add_argument("--gpus-per-episode", type=float, default=0.0,
                   help="Ray: GPUs each episode task asks for (default 0; a GPU world model "
                        "wants 1)")


def workers_arg(a: argparse.Namespace) -> int:
    """The local worker count, checked against the CPUs."""
    workers = a.workers or 1
    cap = a.workers_max or os.cpu_count() or 1
    if a.executor == "local" and workers > cap:
        raise UsageError(f"--workers {workers} is more than {cap} (the CPU count); a worker "
                         "per CPU is the fastest; --workers-max N allows more")
    return workers


def executor_from_args(a: argparse.Namespace, chunksize: int = 1) -> Executor | None:
    """The executor the flags ask for (None: the default local one), checked before any
    work: a missing Ray is one line saying how to install it."""
    if a.executor not in EXECUTORS:
        raise UsageError(f"--executor: unknown executor {a.executor!r}; choose from "
                         f"{', '.join(EXECUTORS)}")
    if a.executor == "local":
        if a.ray_address or a.cpus_per_episode != 1.0 or a.gpus_per_episode != 0.0:
            raise UsageError("--ray-address, --cpus-per-episode and --gpus-per-episode need "
                             "--executor ray")
        return None
    problem = ray_missing()
    if problem is not None:
        raise UsageError(problem)
    return make_executor("ray", workers=a.workers or 0, chunksize=chunksize,
                         address=a.ray_address, cpus=a.cpus_per_episode,
                         gpus=a.gpus_per_episode)


def variants_arg(text: str) -> list[str]:
    """Comma-separated variant names, checked."""
    variants = [v.strip() for v in text.split(",") if v.strip()]
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown or not variants:
        raise UsageError(f"--variants: unknown {', '.join(map(repr, unknown)) or 'empty list'}; "
                         f"choose from {', '.join(VARIANTS)}")
    return variants


def _grid_flags(items: list[str]) -> dict[str, list[Any]]:
    axes: dict[str, list[Any]] = {}
    for item in items:
        name, sep, values = item.partition("=")
        name = name.strip().replace("-", "_")
        if not sep or not values.strip():
            raise UsageError(f"--grid {item!r}: write NAME=V1,V2,... (e.g. depth=1,2,3)")
        axes[name] = [parse_value(v) for v in values.split(",") if v.strip()]
    return axes


def _cmd_sweep(a: argparse.Namespace) -> int:
    doc: dict[str, Any] = read_sweep_file(Path(a.config)) if a.config else {}
    axes: dict[str, list[Any]] = {
        **{str(k).replace("-", "_"): list(v) for k, v in doc.get("grid", {}).items()},
        **_grid_flags(a.grid or [])}
    configurations = grid(axes) if axes else []
    configurations += [dict(c) for c in doc.get("configurations", [])]
    if not configurations:
        raise UsageError("alp3d sweep needs settings to sweep: --grid NAME=V1,V2 (repeatable) "
                         "or --config FILE with [grid] or [[configurations]]")
    variants = variants_arg(a.variants or ",".join(doc.get("variants", ["3d-alp"])))
    seeds = int_list(a.seeds, "seeds") if a.seeds else [int(s) for s in doc.get("seeds", [0])]
    episodes = a.episodes or int(doc.get("episodes", 10))
    if a.preset == "alp3d" and "preset" in doc:
        a.preset = doc["preset"]
    a.task = a.task or doc.get("task")
    scene = scene_config_from_args(a)
    match = a.match_compute or doc.get("match_compute")
    if match is not None and match not in variants:
        variants.insert(0, match)
    workers = workers_arg(a)
    executor = executor_from_args(a, chunksize=len(variants))
    out_dir = Path(a.out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise UsageError(f"--out-dir {out_dir} is a file; give a folder")
    sweep = Sweep(configurations, variants, seeds, episodes, base=agent_config_from_args(a),
                  scene=scene, preset=a.preset, match_compute=match)
    bar = tqdm(total=1, unit="ep", disable=a.quiet, dynamic_ncols=True)

    def progress(what: str, done: int, total: int) -> None:
        bar.total = total
        bar.set_description(what)
        bar.update(done - bar.n)

    try:
        summary = run_sweep(sweep, out_dir, executor=executor, workers=workers,
                            progress=progress,
                            on_skip=lambda n: bar.write(f"{n}: already in {out_dir}, skipped"))
    except KeyboardInterrupt:
        bar.close()  # before the line below (closing twice is harmless)
        written = sum((out_dir / f"{configuration_name(c)}.json").exists()
                      for c in configurations)
        print(f"alp3d sweep: interrupted; {written} of {len(configurations)} configurations "
              f"are complete in {out_dir} (run the same command again to go on)",
              file=sys.stderr)
        return 130
    finally:
        bar.close()
        if executor is not None:
            executor.close()
    print(summary_table(summary))
    print(f"wrote {len(configurations)} results files and summary.json in {out_dir}")
    try:
        from alp3d_viz.figures import plot_sweep  # noqa: PLC0415 - the viz extra, if present
    except ImportError as exc:
        print(f"no figure: it needs the viz extra ({exc.name} is missing): "
              "pip install 'alp3d[viz]'")
    else:
        plot_sweep(summary, out_dir / "summary.png")
        print(f"wrote {out_dir / 'summary.png'}")
    return 0


def register_sweep(sub: Any) -> None:
    """Add ``alp3d sweep``."""
    s = sub.add_parser("sweep", help="E3 over a grid of planner settings, one results file "
                       "each, resumable")
    s.add_argument("--grid", action="append", metavar="NAME=V1,V2",
                   help="a setting and its values (repeatable: the grid is their product), "
                        "e.g. --grid depth=1,2,3 --grid sims=32,64")
    s.add_argument("--config", help="a TOML sweep file: [grid] or [[configurations]], and "
                   "variants, seeds, episodes, task, preset")
    s.add_argument("--out-dir", required=True, help="folder of the results files and summary")
    s.add_argument("--variants", help="comma-separated (default 3d-alp)")
    s.add_argument("--seeds", help="comma-separated (default 0)")
    s.add_argument("--episodes", type=count, help="episodes per seed (default 10)")
    s.add_argument("--match-compute", metavar="VARIANT",
                   help="in each configuration, match the baselines to VARIANT's compute")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    add_agent_arguments(s)
    add_executor_arguments(s)
    s.set_defaults(func=_cmd_sweep)
