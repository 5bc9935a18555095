"""Frozen, validated configuration.

Every constant the planner or the protocol depends on is a field here, with the paper's value
(or E3.md's) as the default and the reason in one line. A bad value raises
:class:`~alp3d_core.errors.ConfigError` naming the field, the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import math
import operator
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

from alp3d_core.errors import ConfigError, choices

__all__ = [
    "CANDIDATE_READINGS",
    "MAX_BRANCHING",
    "MAX_BUDGET_SIMS",
    "MAX_C",
    "MAX_CANDIDATES",
    "MAX_DEPTH",
    "MAX_NODES",
    "MAX_OBSTACLES",
    "SAMPLERS",
    "SCORERS",
    "VARIANTS",
    "WORLD_MODELS",
    "AgentConfig",
    "MCTSConfig",
    "SamplerConfig",
    "SceneConfig",
    "check_run",
    "config_from_dict",
    "config_to_dict",
]

Vec3 = tuple[float, float, float]
# Upper bounds of the planner settings: beyond them one cycle stalls for minutes or the tree
# outgrows memory, whatever the world model.
MAX_DEPTH = 12
MAX_BRANCHING = 64
MAX_BUDGET_SIMS = 1_000_000
MAX_NODES = 4_000_000
MAX_C = 100.0
VARIANTS = ("greedy", "greedy-memory", "mcts-d1", "3d-alp", "cem-memory")
SCORERS = ("exact", "hybrid", "semantic", "latent")
WORLD_MODELS = ("geometric", "mujoco", "latent")
SAMPLERS = ("joint", "directed")
CANDIDATE_READINGS = ("capacity", "branching")
MAX_CANDIDATES = 4096
MAX_OBSTACLES = 8


def _finite(owner: str, name: str, value: float, *, low: float | None = None,
            high: float | None = None, strict_low: bool = False) -> None:
    ok = isinstance(value, (int, float)) and math.isfinite(value)
    if ok and low is not None:
        ok = value > low if strict_low else value >= low
    if ok and high is not None:
        ok = value <= high
    if not ok:
        bound = []
        if low is not None:
            bound.append(("> " if strict_low else ">= ") + str(low))
        if high is not None:
            bound.append("<= " + str(high))
        raise ConfigError(owner, name, value, "a finite number " + " and ".join(bound))


def _positive_int(owner: str, name: str, value: int, low: int = 1,
                  high: int | None = None) -> None:
    if not isinstance(value, int) or isinstance(value, bool) or value < low or (
            high is not None and value > high):
        bound = f"an integer >= {low}" + ("" if high is None else f" and <= {high:,}")
        raise ConfigError(owner, name, value, bound)


def _vec(owner: str, name: str, value: tuple[float, ...], n: int) -> None:
    if len(value) != n or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in value):
        raise ConfigError(owner, name, value, f"{n} finite numbers")


@dataclass(frozen=True, slots=True)
class SceneConfig:
    """The E3 scene: cameras, TCP, targets, rendering and the physical executor."""

    # Wrist camera, rigidly on the `hand` body. Camera axes are MuJoCo/OpenGL: looks down -z,
    # +y up. The default sits in the palm between the fingers and looks along the hand's +z
    # (the approach axis): a 180 degree turn about x maps camera -z onto hand +z.
    wrist_fovy_deg: float = 75.0
    wrist_pos_in_hand: Vec3 = (0.0, 0.0, 0.07)
    wrist_quat_in_hand: tuple[float, float, float, float] = (0.0, 1.0, 0.0, 0.0)  # wxyz
    # TCP: between the fingertips, 0.1034 m along the hand's z axis (E3.md).
    tcp_offset_m: float = 0.1034
    # Workspace camera: fixed, in front of and above the robot, sees the whole target box.
    workspace_pos: Vec3 = (1.35, 0.0, 1.05)
    workspace_lookat: Vec3 = (0.45, 0.0, 0.25)
    workspace_fovy_deg: float = 50.0
    # Side cameras, fixed, for perception only: left (+y), right (-y) and low in front of the
    # box. The arm often hides a target from the front camera (28% of greedy's decisions at
    # steps 1-3) and the paper has every target visible at steps 1-3; with these, a target the
    # arm hides from one camera shows in another. (name, position, look-at); fovy and frame
    # size as the workspace camera's.
    side_cameras: tuple[tuple[str, Vec3, Vec3], ...] = (
        ("left", (0.475, 1.21, 1.0), (0.475, 0.0, 0.3)),
        ("right", (0.475, -1.21, 1.0), (0.475, 0.0, 0.3)),
        ("low", (1.3, 0.0, 0.12), (0.475, 0.0, 0.3)))
    # Targets (E3.md): spheres of this radius, sampled uniformly in this box (base frame).
    target_radius_m: float = 0.02
    target_box_min: Vec3 = (0.30, -0.35, 0.10)
    target_box_max: Vec3 = (0.65, 0.35, 0.55)
    min_separation_m: float = 0.15
    min_home_distance_m: float = 0.10
    reach_tolerance_m: float = 0.001
    max_sampling_tries: int = 2000
    # Perception: a target counts as observed with at least this many segmented pixels over
    # the current frames together, counting the frames that show at least min_frame_pixels.
    min_visible_pixels: int = 20
    min_frame_pixels: int = 3
    # Frame sizes (height, width): real frames for perception and display, planning frames for
    # the MuJoCo world model (small frames are far cheaper on a CPU renderer).
    real_hw: tuple[int, int] = (240, 320)  # workspace camera
    wrist_hw: tuple[int, int] = (120, 160)  # wrist camera: targets it sees are close and large
    planning_hw: tuple[int, int] = (64, 64)
    # Which geoms the renderer draws for perception and planning frames: "collision" meshes
    # are ~5x cheaper on llvmpipe than the 136k-triangle visual meshes; "visual" looks right.
    render_geoms: str = "collision"
    # Physical executor: the real Panda's controller compensates gravity, so does ours; physics
    # steps until every joint speed is under settle_qvel (rad/s) or settle_max_steps is hit.
    gravity_compensation: bool = True
    settle_qvel: float = 0.02
    settle_min_steps: int = 20
    settle_max_steps: int = 1500
    # E3-O: obstacle slots in the model (0: plain E3). Each episode places a plate across the
    # straight path of each step long enough to hold one (alp3d_core.e3.obstacles).
    obstacles: int = 0

    def __post_init__(self) -> None:
        o = "SceneConfig"
        _finite(o, "wrist_fovy_deg", self.wrist_fovy_deg, low=0.0, high=179.0, strict_low=True)
        _finite(o, "workspace_fovy_deg", self.workspace_fovy_deg, low=0.0, high=179.0,
                strict_low=True)
        _vec(o, "wrist_pos_in_hand", self.wrist_pos_in_hand, 3)
        _vec(o, "wrist_quat_in_hand", self.wrist_quat_in_hand, 4)
        if abs(math.hypot(*self.wrist_quat_in_hand) - 1.0) > 1e-6:
            raise ConfigError(o, "wrist_quat_in_hand", self.wrist_quat_in_hand,
                              "a unit quaternion (w, x, y, z)")
        _vec(o, "workspace_pos", self.workspace_pos, 3)
        self._check_side_cameras()
        _vec(o, "workspace_lookat", self.workspace_lookat, 3)
        _finite(o, "tcp_offset_m", self.tcp_offset_m, low=0.0)
        _finite(o, "target_radius_m", self.target_radius_m, low=0.0, strict_low=True)
        _vec(o, "target_box_min", self.target_box_min, 3)
        _vec(o, "target_box_max", self.target_box_max, 3)
        if not all(lo < hi for lo, hi in zip(self.target_box_min, self.target_box_max)):
            raise ConfigError(o, "target_box_max", self.target_box_max,
                              f"greater than target_box_min={self.target_box_min} on every axis "
                              "(the box must not be empty)")
        _finite(o, "min_separation_m", self.min_separation_m, low=0.0)
        _finite(o, "min_home_distance_m", self.min_home_distance_m, low=0.0)
        _finite(o, "reach_tolerance_m", self.reach_tolerance_m, low=0.0, strict_low=True)
        _positive_int(o, "max_sampling_tries", self.max_sampling_tries)
        _positive_int(o, "min_visible_pixels", self.min_visible_pixels)
        _positive_int(o, "min_frame_pixels", self.min_frame_pixels)
        for name in ("real_hw", "wrist_hw", "planning_hw"):
            hw = getattr(self, name)
            if len(hw) != 2 or not all(isinstance(v, int) and 8 <= v <= 4096 for v in hw):
                raise ConfigError(o, name, hw, "(height, width), integers in [8, 4096]")
        if self.render_geoms not in ("collision", "visual"):
            raise ConfigError(o, "render_geoms", self.render_geoms,
                              choices(("collision", "visual")))
        _finite(o, "settle_qvel", self.settle_qvel, low=0.0, strict_low=True)
        _positive_int(o, "settle_min_steps", self.settle_min_steps)
        _positive_int(o, "settle_max_steps", self.settle_max_steps, low=self.settle_min_steps)
        _positive_int(o, "obstacles", self.obstacles, low=0, high=MAX_OBSTACLES)


    def _check_side_cameras(self) -> None:
        accepted = "(name, (x, y, z) position, (x, y, z) look-at) triples with distinct names"
        try:
            cams = tuple((n, tuple(float(v) for v in p), tuple(float(v) for v in a))
                         for n, p, a in self.side_cameras)
        except (TypeError, ValueError):
            raise ConfigError("SceneConfig", "side_cameras", self.side_cameras,
                              accepted) from None
        names = [n for n, _, _ in cams]
        if (len(set(names)) != len(names) or not all(isinstance(n, str) and n.isidentifier()
                                                     for n in names)
                or set(names) & {"wrist", "workspace", "imagined"}):
            raise ConfigError("SceneConfig", "side_cameras", names,
                              accepted + ", none called wrist, workspace or imagined")
        for n, pos, at in cams:
            _vec("SceneConfig", f"side_cameras[{n}] position", pos, 3)
            _vec("SceneConfig", f"side_cameras[{n}] look-at", at, 3)
            if pos == at:
                raise ConfigError("SceneConfig", f"side_cameras[{n}]", pos,
                                  "a look-at point other than the position")
        object.__setattr__(self, "side_cameras", cams)  # hashable, whatever it was read from


@dataclass(frozen=True, slots=True)
class SamplerConfig:
    """How the kinematic bridge draws the B candidate joint actions of a node.

    ``joint`` is the paper's sampler: Gaussian joint deltas of scale ``sigma_rad``.
    ``directed`` is the project's: damped-least-squares steps toward the node's goal at several
    ``scales``, plus Gaussian deltas for the rest; see ``samplers.py`` for why.
    """

    kind: str = "directed"
    sigma_rad: float = 0.1  # E3.md: 0.1 rad gave the best greedy success; >= 0.2 far worse
    include_zero_action: bool = True  # the paper's "stay still" candidate that F1 filters
    scales: tuple[float, ...] = (1.0, 0.5)  # fractions of the full step toward the goal
    max_step_rad: float = 0.6  # largest joint change of one action (inf-norm)
    damping: float = 0.05  # DLS damping (m); keeps steps finite near singularities
    # With anchor memory: candidates that return to the configurations of remembered anchors
    # (the nearest to the goal, and the mean of the two nearest). This is how the persistent
    # anchor lets the planner "navigate back to any earlier configuration" (paper §1, §3.2).
    anchor_candidates: bool = True

    def __post_init__(self) -> None:
        o = "SamplerConfig"
        if self.kind not in SAMPLERS:
            raise ConfigError(o, "kind", self.kind, choices(SAMPLERS))
        _finite(o, "sigma_rad", self.sigma_rad, low=0.0)
        _finite(o, "max_step_rad", self.max_step_rad, low=0.0, strict_low=True)
        _finite(o, "damping", self.damping, low=0.0)
        if not all(isinstance(s, (int, float)) and 0 < s <= 2 for s in self.scales):
            raise ConfigError(o, "scales", self.scales, "numbers in (0, 2]")


@dataclass(frozen=True, slots=True)
class MCTSConfig:
    """The planner: depth, branching, UCB constant, budget and the paper's four fixes."""

    depth: int = 2  # D: lookahead depth, counted from the current root (paper: 2)
    branching: int = 4  # B: candidate actions per node (paper: 4)
    c: float = 0.02  # UCB constant with F4 on (paper: 0.02, calibrated to score gaps ~0.01-0.05)
    budget_sims: int = 64  # simulations per planning cycle: deterministic
    budget_seconds: float | None = None  # wall-clock budget instead (paper: 2 s); not deterministic
    f1_max_q: bool = True  # F1: choose the executed action by max-Q, zero actions filtered
    f2_reset_depths: bool = True  # F2: recompute depths from the new root after re-rooting
    f3_max_backup: bool = True  # F3: back up the max value (Max-MCTS) instead of the mean
    f4_small_c: bool = True  # F4: use c above instead of UCB1's sqrt(2)
    # With F1: when no moving child's Q beats the current state's score, hold still for this
    # action and draw fresh root candidates, instead of executing the best (worse) move; F1
    # forbids choosing the zero action, so without this the arm is forced off a reached goal.
    hold_when_no_gain: bool = True
    zero_action_eps: float = 1e-6  # |dq| (rad, inf-norm) under which an action is "stay still"
    rescore_tolerance_m: float = 1e-3  # goal moves beyond this: kept nodes are re-scored
    # A safety limit, not a planning mechanism: once the tree holds this many nodes it stops
    # expanding (an E3 episode makes a few thousand), so that no setting can exhaust memory;
    # about 0.5 kB a node.
    max_nodes: int = 1_000_000

    def __post_init__(self) -> None:
        o = "MCTSConfig"
        _positive_int(o, "depth", self.depth, high=MAX_DEPTH)
        _positive_int(o, "branching", self.branching, high=MAX_BRANCHING)
        _finite(o, "c", self.c, low=0.0, high=MAX_C)
        _positive_int(o, "budget_sims", self.budget_sims, high=MAX_BUDGET_SIMS)
        if self.budget_seconds is not None:
            _finite(o, "budget_seconds", self.budget_seconds, low=0.0, high=600.0,
                    strict_low=True)
        _positive_int(o, "max_nodes", self.max_nodes, high=MAX_NODES)
        _finite(o, "zero_action_eps", self.zero_action_eps, low=0.0)
        _finite(o, "rescore_tolerance_m", self.rescore_tolerance_m, low=0.0)

    @property
    def exploration_c(self) -> float:
        """The UCB constant in force: ``c`` with F4, UCB1's sqrt(2) without."""
        return self.c if self.f4_small_c else math.sqrt(2.0)


@dataclass(frozen=True, slots=True)
class AgentConfig:
    """One E3 agent: the variant, its planner, sampler, world model and scorer."""

    variant: str = "3d-alp"
    mcts: MCTSConfig = field(default_factory=MCTSConfig)
    sampler: SamplerConfig = field(default_factory=SamplerConfig)
    world_model: str = "geometric"  # E3: the paper's geometric oracle
    scorer: str = "exact"  # E3: S_exact (Eq. 3) for every variant
    actions_per_step: int = 10  # E3.md: at most 10 physical actions per step
    threshold_m: float = 0.05  # E3.md: success radius at the TCP
    # The agent ends a step early once its own goal estimate is this close to its TCP (FK of
    # the measured q); 0 disables early stopping (the paper's preset: always 10 actions).
    stop_radius_m: float = 0.01
    # Candidates the one-shot baselines (greedy, greedy-memory, cem-memory) score per decision.
    # The paper: greedy "samples the same number of actions per step" as 3D-ALP. "capacity"
    # reads that as the actions a fresh D, B tree evaluates (B + ... + B^D: 20 at D=2, B=4);
    # "branching" as the B of one node. An integer sets the count (matched compute).
    candidates: str | int = "capacity"
    cem_iterations: int = 3  # cem-memory: refinement rounds per action
    cem_elite_frac: float = 0.25  # cem-memory: fraction of samples kept as elites

    def __post_init__(self) -> None:
        o = "AgentConfig"
        if self.variant not in VARIANTS:
            raise ConfigError(o, "variant", self.variant, choices(VARIANTS))
        if self.world_model not in WORLD_MODELS:
            raise ConfigError(o, "world_model", self.world_model, choices(WORLD_MODELS))
        if self.scorer not in SCORERS:
            raise ConfigError(o, "scorer", self.scorer, choices(SCORERS))
        _positive_int(o, "actions_per_step", self.actions_per_step)
        _finite(o, "threshold_m", self.threshold_m, low=0.0, strict_low=True)
        _finite(o, "stop_radius_m", self.stop_radius_m, low=0.0)
        c = self.candidates
        if c not in CANDIDATE_READINGS and (not isinstance(c, int) or isinstance(c, bool)
                                            or not 1 <= c <= MAX_CANDIDATES):
            raise ConfigError(o, "candidates", c, f"{choices(CANDIDATE_READINGS)} or an "
                              f"integer from 1 to {MAX_CANDIDATES}")
        _positive_int(o, "cem_iterations", self.cem_iterations)
        _finite(o, "cem_elite_frac", self.cem_elite_frac, low=0.0, high=1.0, strict_low=True)
        if self.scorer in ("hybrid", "semantic") and self.world_model != "mujoco":
            raise ConfigError(o, "scorer", self.scorer,
                              "'exact' or 'latent' unless world_model='mujoco' (the semantic "
                              "term needs a rendered segmentation)")
        if self.scorer == "latent" and self.world_model != "latent":
            raise ConfigError(o, "scorer", self.scorer, "used with world_model='latent'")

    @property
    def candidates_per_decision(self) -> int:
        """How many candidates a one-shot baseline scores per decision (see ``candidates``)."""
        b, d = self.mcts.branching, self.mcts.depth
        if self.candidates == "branching":
            return b
        if self.candidates == "capacity":
            return sum(b**k for k in range(1, d + 1))
        return int(self.candidates)

    @property
    def uses_memory(self) -> bool:
        """Whether this variant keeps the anchor memory (all but the paper's greedy)."""
        return self.variant != "greedy"


_T = TypeVar("_T")


def config_to_dict(cfg: object) -> dict[str, Any]:
    """A plain, JSON-ready dict of a config dataclass (nested configs included)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cfg):  # type: ignore[arg-type]
        v = getattr(cfg, f.name)
        if dataclasses.is_dataclass(v):
            v = config_to_dict(v)
        elif isinstance(v, tuple):
            v = list(v)
        out[f.name] = v
    return out


def config_from_dict(cls: type[_T], data: Mapping[str, Any]) -> _T:
    """Rebuild a config dataclass written by :func:`config_to_dict`; unknown keys are errors."""
    kwargs: dict[str, Any] = {}
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    for key, value in data.items():
        if key not in fields:
            raise ConfigError(cls.__name__, key, value, choices(fields))
        default = getattr(cls(), key) if key in fields else None
        if dataclasses.is_dataclass(default) and isinstance(value, Mapping):
            value = config_from_dict(type(default), value)
        elif isinstance(value, list):
            value = tuple(value)
        kwargs[key] = value
    return cls(**kwargs)


def check_run(seed: object, episode: object) -> tuple[int, int]:
    """A run's seed and episode as non-negative integers, or a :class:`ConfigError` naming
    the one that is not (from the command line, the GUI, a results file alike)."""
    out = []
    for name, value in (("seed", seed), ("episode", episode)):
        try:
            number = operator.index(value)  # type: ignore[arg-type]
        except TypeError:
            number = -1
        if isinstance(value, bool) or not 0 <= number < 2**63:
            raise ConfigError("run", name, value, "an integer >= 0")
        out.append(number)
    return out[0], out[1]
