"""Argument helpers shared by the ``alp3d`` subcommands: one-line usage errors, checked
output paths, and the planner flags that every agent-running command takes."""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
from pathlib import Path

from alp3d_core.config import AgentConfig, SceneConfig
from alp3d_core.e3.obstacles import TASKS, task_scene
from alp3d_core.e3.presets import ADDITIONS, SETTINGS, apply_settings, preset, with_additions
from alp3d_core.errors import Alp3dError

__all__ = [
    "UsageError",
    "add_agent_arguments",
    "agent_config_from_args",
    "count",
    "index",
    "int_list",
    "minutes",
    "port",
    "scene_config_from_args",
    "speed",
    "writable_path",
]


class UsageError(Alp3dError):
    """A command-line argument is not acceptable."""


def _integer(text: str, low: int, high: int | None, what: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = low - 1
    if value < low or (high is not None and value > high):
        raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
    return value


def index(text: str) -> int:
    """argparse type: a seed or an episode index, an integer >= 0."""
    return _integer(text, 0, None, "an integer >= 0")


def count(text: str) -> int:
    """argparse type: how many of something, an integer >= 1."""
    return _integer(text, 1, None, "a positive integer")


def port(text: str) -> int:
    """argparse type: a TCP port, 1 to 65535."""
    return _integer(text, 1, 65535, "a port from 1 to 65535")


def _number(text: str, low: float, high: float, accepted: str) -> float:
    """A float from ``low`` to ``high``; anything else (NaN too) refused naming ``accepted``."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not low <= value <= high:
        raise argparse.ArgumentTypeError(f"must be {accepted}, got {text!r}")
    return value


def speed(text: str) -> float:
    """argparse type: physical actions per second, 0 (as fast as possible) to 20."""
    return _number(text, 0.0, 20.0, "actions per second from 0 (as fast as possible) to 20")


def minutes(text: str) -> float:
    """argparse type: a duration in minutes, 0 to 600."""
    return _number(text, 0.0, 600.0, "minutes from 0 to 600")


def int_list(text: str, what: str) -> list[int]:
    try:
        values = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise UsageError(f"--{what} must be comma-separated integers, got {text!r}") from None
    if not values:
        raise UsageError(f"--{what} must name at least one integer")
    if min(values) < 0:
        raise UsageError(f"--{what} must be integers >= 0, got {min(values)}")
    return values


def writable_path(path: str | None, flag: str) -> Path | None:
    """Check, before any work, that ``path`` can be written; returns it as a Path."""
    if path is None:
        return None
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir() or path.endswith(os.sep):
        raise UsageError(f"{flag} {path} is a folder; give a file path")
    if p.exists() and not p.is_file():
        raise UsageError(f"{flag} {path} is not a regular file; give a file path")
    if not parent.is_dir():
        raise UsageError(f"{flag} {path}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise UsageError(f"{flag} {path} is not writable")
    return p


def add_agent_arguments(p: argparse.ArgumentParser) -> None:
    """Planner and protocol flags shared by ``e3``, ``record`` and ``live``."""
    g = p.add_argument_group("planner (defaults come from --preset)")
    g.add_argument("--task", metavar="TASK",
                   help="e3 (the paper's benchmark, the default) or e3-o (E3 with plates "
                        "across the straight paths)")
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
    names = "; ".join(f"{a.name}: {a.what}" for a in ADDITIONS.values())
    g.add_argument("--with", dest="additions_on", metavar="NAMES",
                   help=f"switch on the project's additions named, comma-separated ({names})")
    g.add_argument("--without", dest="additions_off", metavar="NAMES",
                   help="switch off the project's additions named")
    g.add_argument("--candidates", metavar="READING",
                   help="candidates per action of greedy, greedy-memory and cem-memory: capacity "
                        "(B + ... + B^D, the default), branching (B) or a number")


def agent_config_from_args(a: argparse.Namespace, variant: str | None = None) -> AgentConfig:
    """The preset, overridden by whatever flags were given (validated by the configs)."""
    cfg = preset(a.preset)
    values = {name: getattr(a, name) for name in SETTINGS if name != "candidates"
              and getattr(a, name, None) is not None}
    candidates = getattr(a, "candidates", None)
    if candidates is not None:
        values["candidates"] = int(candidates) if candidates.strip().isdigit() else candidates
    if variant is not None:
        cfg = dataclasses.replace(cfg, variant=variant)
    cfg = with_additions(cfg, on=_names(getattr(a, "additions_on", None), "--with"),
                         off=_names(getattr(a, "additions_off", None), "--without"))
    return apply_settings(cfg, values)


def scene_config_from_args(a: argparse.Namespace, default: SceneConfig | None = None
                           ) -> SceneConfig:
    """The scene of ``--task``; without it, ``default`` (e.g. a results file's) or E3's."""
    task = getattr(a, "task", None)
    if task is None:
        return default or SceneConfig()
    if task not in TASKS:
        raise UsageError(f"--task: unknown task {task!r}; choose from {', '.join(TASKS)}")
    return task_scene(task, default)


def _names(text: str | None, flag: str) -> list[str]:
    names = [n.strip() for n in (text or "").split(",") if n.strip()]
    unknown = [n for n in names if n not in ADDITIONS]
    if unknown:
        raise UsageError(f"{flag}: unknown addition {unknown[0]!r}; expected names from "
                         f"{', '.join(ADDITIONS)}")
    return names


