"""Named planner settings: the paper's E3 configuration, the project's additions to it, and the
project's defaults (the paper plus every addition).

``paper`` is 3D-ALP as §3 and §4.1 describe it and nothing more: D=2, B=4, c=0.02, F1-F4 as
written (F1 always executes the best moving child), the Gaussian joint-delta sampler with its
"stay still" candidate, S_exact on the geometric oracle, 10 physical actions per step, and a
greedy baseline that scores as many candidates per action as the tree's capacity (20).

Each addition is a named switch (:data:`ADDITIONS`), off in ``paper`` and on in ``alp3d``:

* ``hold``: with F1, hold still for an action when no moving child beats the current state,
  instead of being forced off a reached goal;
* ``anchor-return``: agents with memory also get candidates that return to the
  configurations of remembered step anchors;
* ``directed``: the directed sampler (damped-least-squares steps toward the believed goal at
  full and half scale, then Gaussian variations) instead of blind Gaussian deltas;
* ``early-stop``: a step ends once the agent's own TCP (FK of the measured q) is within 1 cm
  of its goal estimate.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from alp3d_core.config import AgentConfig
from alp3d_core.errors import ConfigError, choices

__all__ = ["ADDITIONS", "PRESETS", "SETTINGS", "Addition", "additions_of", "apply_settings",
           "preset", "with_additions"]


@dataclass(frozen=True, slots=True)
class Addition:
    """One of the project's additions to the paper: what it changes, and how to switch it."""

    name: str
    what: str
    switch: Callable[[AgentConfig, bool], AgentConfig]
    is_on: Callable[[AgentConfig], bool]


def _mcts(cfg: AgentConfig, **kw: Any) -> AgentConfig:
    return dataclasses.replace(cfg, mcts=dataclasses.replace(cfg.mcts, **kw))


def _sampler(cfg: AgentConfig, **kw: Any) -> AgentConfig:
    return dataclasses.replace(cfg, sampler=dataclasses.replace(cfg.sampler, **kw))


_DEFAULTS = AgentConfig()

# In ladder order: each row of the additions ladder adds the next one.
ADDITIONS: dict[str, Addition] = {a.name: a for a in (
    Addition("hold", "F1 holds still when no moving child beats the current state",
             lambda c, on: _mcts(c, hold_when_no_gain=on),
             lambda c: c.mcts.hold_when_no_gain),
    Addition("anchor-return", "memory agents also get candidates returning to step anchors",
             lambda c, on: _sampler(c, anchor_candidates=on),
             lambda c: c.sampler.anchor_candidates),
    Addition("directed", "damped-least-squares steps toward the goal instead of Gaussian deltas",
             lambda c, on: _sampler(c, kind="directed" if on else "joint"),
             lambda c: c.sampler.kind == "directed"),
    Addition("early-stop", "a step ends when the agent's own TCP is within 1 cm of its goal",
             lambda c, on: dataclasses.replace(
                 c, stop_radius_m=_DEFAULTS.stop_radius_m if on else 0.0),
             lambda c: c.stop_radius_m > 0),
)}


def with_additions(cfg: AgentConfig, on: Iterable[str] = (),
                   off: Iterable[str] = ()) -> AgentConfig:
    """``cfg`` with the named additions switched on, then the others named switched off."""
    for names, state in ((on, True), (off, False)):
        for name in names:
            if name not in ADDITIONS:
                raise ConfigError("additions", "name", name, choices(ADDITIONS))
            cfg = ADDITIONS[name].switch(cfg, state)
    return cfg


def additions_of(cfg: AgentConfig) -> dict[str, bool]:
    """Which of the project's additions ``cfg`` has on, by name."""
    return {name: a.is_on(cfg) for name, a in ADDITIONS.items()}


PRESETS: dict[str, AgentConfig] = {
    "alp3d": _DEFAULTS,
    "paper": with_additions(_DEFAULTS, off=ADDITIONS),
}


def preset(name: str, variant: str | None = None) -> AgentConfig:
    """The preset ``name``, optionally for another variant."""
    if name not in PRESETS:
        raise ConfigError("preset", "name", name, choices(PRESETS))
    cfg = PRESETS[name]
    return dataclasses.replace(cfg, variant=variant) if variant else cfg


# The planner settings a command line flag or a sweep may set, by their flag names: where
# each lives in AgentConfig (section None: the top level).
SETTINGS: dict[str, tuple[str | None, str]] = {
    "depth": ("mcts", "depth"), "branching": ("mcts", "branching"), "c": ("mcts", "c"),
    "sims": ("mcts", "budget_sims"), "seconds": ("mcts", "budget_seconds"),
    "f1": ("mcts", "f1_max_q"), "f2": ("mcts", "f2_reset_depths"),
    "f3": ("mcts", "f3_max_backup"), "f4": ("mcts", "f4_small_c"),
    "sampler": ("sampler", "kind"), "sigma": ("sampler", "sigma_rad"),
    "action_scale": ("sampler", "max_step_rad"),
    "scorer": (None, "scorer"), "world_model": (None, "world_model"),
    "threshold": (None, "threshold_m"), "actions_per_step": (None, "actions_per_step"),
    "stop_radius": (None, "stop_radius_m"), "candidates": (None, "candidates"),
}


def apply_settings(cfg: AgentConfig, values: dict[str, Any]) -> AgentConfig:
    """``cfg`` with the named :data:`SETTINGS` changed (validated by the configs)."""
    parts: dict[str | None, dict[str, Any]] = {"mcts": {}, "sampler": {}, None: {}}
    for name, value in values.items():
        if name not in SETTINGS:
            raise ConfigError("settings", "name", name, choices(SETTINGS))
        section, field = SETTINGS[name]
        parts[section][field] = value
    return dataclasses.replace(cfg, mcts=dataclasses.replace(cfg.mcts, **parts["mcts"]),
                               sampler=dataclasses.replace(cfg.sampler, **parts["sampler"]),
                               **parts[None])
