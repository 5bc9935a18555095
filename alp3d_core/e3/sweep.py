"""Parameter sweeps: E3 over a grid (or a list) of planner settings, one results file each.

A sweep is a list of *configurations*, each a dict of :data:`~alp3d_core.e3.presets.SETTINGS`
(e.g. ``{"depth": 2, "sims": 64}``), run over the same variants, seeds and episodes on one
executor. Each configuration's results file is written atomically into the output folder as
soon as it is complete, named after its settings; a folder that already holds a
configuration's file (for the same variants, seeds, episodes, task and preset) skips it, so an
interrupted sweep resumes where it stopped. ``summary.json`` lists every configuration's
overall, Non-Mem and Memory success per variant with its 95% interval.
"""

from __future__ import annotations

import itertools
import json
import re
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from alp3d_core.config import AgentConfig, SceneConfig, config_to_dict
from alp3d_core.e3.benchmark import run_e3, variant_configs
from alp3d_core.e3.obstacles import task_of
from alp3d_core.e3.presets import SETTINGS, apply_settings
from alp3d_core.errors import Alp3dError
from alp3d_core.executors import Executor
from alp3d_core.files import atomic_write_text

__all__ = ["Sweep", "configuration_name", "grid", "parse_value", "read_sweep_file",
           "run_sweep", "summary_table"]

Progress = Callable[[str, int, int], None]


def parse_value(text: str) -> Any:
    """A setting's value from text: an int, a float, true/false, or the text itself."""
    t = text.strip()
    if t.lower() in ("true", "false", "on", "off"):
        return t.lower() in ("true", "on")
    for kind in (int, float):
        try:
            return kind(t)
        except ValueError:
            pass
    return t


def grid(axes: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """Every combination of the axes' values, the first axis slowest."""
    for name, values in axes.items():
        if name not in SETTINGS:
            raise Alp3dError(f"sweep: unknown setting {name!r}; choose from "
                             f"{', '.join(SETTINGS)}")
        if not values:
            raise Alp3dError(f"sweep: setting {name!r} has no values")
    names = list(axes)
    return [dict(zip(names, combo)) for combo in itertools.product(*axes.values())]


def configuration_name(settings: dict[str, Any]) -> str:
    """A file-safe name of a configuration, e.g. ``depth-2_sims-64`` (``defaults``: none)."""
    if not settings:
        return "defaults"
    parts = [f"{k}-{v}" for k, v in settings.items()]
    return re.sub(r"[^A-Za-z0-9._-]+", "_", "_".join(parts))


@dataclass(frozen=True)
class Sweep:
    """What a sweep runs: configurations x variants x seeds x episodes."""

    configurations: list[dict[str, Any]]
    variants: list[str]
    seeds: list[int]
    episodes: int
    base: AgentConfig = field(default_factory=AgentConfig)
    scene: SceneConfig = field(default_factory=SceneConfig)
    preset: str = "alp3d"
    match_compute: str | None = None

    def identity(self, settings: dict[str, Any]) -> dict[str, Any]:
        """What a configuration's file must match to be reused."""
        return {"settings": settings, "variants": self.variants, "seeds": self.seeds,
                "episodes": self.episodes, "task": task_of(self.scene),
                "preset": self.preset, "match_compute": self.match_compute}


def read_sweep_file(path: Path) -> dict[str, Any]:
    """A sweep file (TOML): ``[grid]`` of setting -> list of values, or ``[[configurations]]``
    tables, and optionally ``variants``, ``seeds``, ``episodes``, ``task``, ``preset``."""
    try:
        doc = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise Alp3dError(f"--config {path}: no such file") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise Alp3dError(f"--config {path} is not a TOML sweep file: {exc}") from None
    allowed = {"grid", "configurations", "variants", "seeds", "episodes", "task", "preset",
               "match_compute"}
    unknown = set(doc) - allowed
    if unknown:
        raise Alp3dError(f"--config {path}: unknown key {sorted(unknown)[0]!r}; expected "
                         f"{', '.join(sorted(allowed))}")
    if "grid" in doc and not isinstance(doc["grid"], dict):
        raise Alp3dError(f"--config {path}: [grid] must map settings to lists of values")
    if "configurations" in doc and not (isinstance(doc["configurations"], list) and all(
            isinstance(c, dict) for c in doc["configurations"])):
        raise Alp3dError(f"--config {path}: [[configurations]] must be tables of settings")
    return doc


def _existing(path: Path, identity: dict[str, Any]) -> dict[str, Any] | None:
    if not path.exists():
        return None
    try:
        doc = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise Alp3dError(f"{path} exists but is not a results file ({exc}); move it away "
                         "to run that configuration again") from None
    if doc.get("config", {}).get("sweep") != identity:
        raise Alp3dError(f"{path} holds another sweep's configuration; use another --out-dir "
                         "or move it away")
    return dict(doc)


def _row(settings: dict[str, Any], name: str, doc: dict[str, Any]) -> dict[str, Any]:
    return {"settings": settings, "file": f"{name}.json", "errors": len(doc.get("errors", [])),
            "variants": {v: {k: s[k] for k in ("overall_sr", "non_mem_sr", "mem_sr")}
                         for v, s in doc["variants"].items()}}


def run_sweep(sweep: Sweep, out_dir: Path, *, executor: Executor | None = None,
              workers: int = 1, progress: Progress | None = None,
              on_skip: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run every configuration not already in ``out_dir``; returns the summary (also written
    to ``out_dir/summary.json``)."""
    for settings in sweep.configurations:  # every value is checked before any work
        apply_settings(sweep.base, settings)
    out_dir.mkdir(parents=True, exist_ok=True)
    names = [configuration_name(c) for c in sweep.configurations]
    if len(set(names)) != len(names):
        raise Alp3dError("sweep: two configurations are the same")
    per = len(sweep.variants) * len(sweep.seeds) * sweep.episodes
    todo = [n for c, n in zip(sweep.configurations, names)
            if _existing(out_dir / f"{n}.json", sweep.identity(c)) is None]
    total, done = len(todo) * per, 0
    rows = []
    for settings, name in zip(sweep.configurations, names):
        path = out_dir / f"{name}.json"
        doc = _existing(path, sweep.identity(settings))
        if doc is None:
            configs = variant_configs(apply_settings(sweep.base, settings), sweep.variants)
            doc = run_e3(configs, seeds=sweep.seeds, episodes=sweep.episodes,
                         scene_config=sweep.scene, workers=workers, preset=sweep.preset,
                         match_compute=sweep.match_compute, executor=executor,
                         progress=_within(progress, name, done, total))
            doc["config"]["sweep"] = sweep.identity(settings)
            atomic_write_text(path, json.dumps(doc, indent=1))
            done += per
        elif on_skip is not None:
            on_skip(name)
        rows.append(_row(settings, name, doc))
    summary = {"sweep": {"variants": sweep.variants, "seeds": sweep.seeds,
                         "episodes": sweep.episodes, "task": task_of(sweep.scene),
                         "preset": sweep.preset, "base": config_to_dict(sweep.base)},
               "configurations": rows}
    atomic_write_text(out_dir / "summary.json", json.dumps(summary, indent=1))
    return summary


def _within(progress: Progress | None, name: str, offset: int,
            total: int) -> Progress | None:
    """A run's progress as part of the whole sweep's."""
    if progress is None:
        return None
    return lambda variant, k, _n: progress(f"{name} {variant}", offset + k, total)


def summary_table(summary: dict[str, Any]) -> str:
    """The summary as Markdown: one row per configuration and variant."""
    lines = ["| configuration | variant | overall SR [95%] | Non-Mem SR | Memory SR |",
             "|---|---|---|---|---|"]
    for row in summary["configurations"]:
        name = ", ".join(f"{k}={v}" for k, v in row["settings"].items()) or "defaults"
        for v, s in row["variants"].items():
            ci = s["overall_sr"].get("ci95") or ["-", "-"]
            lines.append(f"| {name} | {v} | {s['overall_sr']['mean']:.3f} "
                         f"[{ci[0]}, {ci[1]}] | {s['non_mem_sr']['mean']:.3f} | "
                         f"{s['mem_sr']['mean']:.3f} |")
    return "\n".join(lines)
