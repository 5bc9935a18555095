"""Candidate samplers: how a node's B candidate joint actions are drawn.

* ``joint`` (the paper's): Gaussian joint deltas, dq ~ N(0, sigma^2 I).
* ``directed`` (the project's default): damped-least-squares (DLS) steps that move the TCP
  toward the node's goal at several fractions (``scales``) of the full step, then Gaussian
  deltas around the full step for the rest. Why: E3.md's kinematic check showed that with 10
  actions per step, blind Gaussian deltas bound success far more than lookahead does (B=4,
  sigma=0.1 reached ~0.55 even knowing the goal). The planner still decides: the scorer and
  the tree pick among candidates, and when the goal is unknown only Gaussian deltas remain.

With ``include_zero_action`` the first candidate is the zero action ("stay still"), the
candidate that traps UCB1 and that F1 filters.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from alp3d_core.config import SamplerConfig
from alp3d_core.perception.memory import AnchorMemory
from alp3d_core.robot.bridge import KinematicBridge

__all__ = ["AnchorReturnSampler", "CandidateSampler", "DirectedSampler", "JointGaussianSampler",
           "make_sampler"]

F64 = NDArray[np.float64]

# How much closer to the goal a return to an anchor must bring the TCP to be offered. A node
# that sits at an anchor (a step's root is where the arm stopped, and that is an anchor) would
# otherwise get a "return" of about 1e-17 rad whenever FK's last-bit rounding put the anchor
# a hair closer: a copy of staying still, and a tree that depended on the CPU's rounding.
MIN_GAIN_M = 1e-9


class CandidateSampler(Protocol):
    """Draws ``n`` candidate joint actions (n, 7) at configuration q (7,)."""

    def sample(self, q: F64, goal: F64 | None, rng: np.random.Generator, n: int) -> F64:
        """Candidate actions; ``goal`` is the TCP goal (3,) the agent believes, or None."""
        ...


class JointGaussianSampler:
    """The paper's sampler: Gaussian joint deltas of scale ``sigma_rad``."""

    def __init__(self, config: SamplerConfig) -> None:
        self.config = config

    def sample(self, q: F64, goal: F64 | None, rng: np.random.Generator, n: int) -> F64:
        """(n, 7) actions; the first is zero when the config includes the zero action."""
        del q, goal
        out = rng.normal(0.0, self.config.sigma_rad, size=(n, 7))
        if self.config.include_zero_action:
            out[0] = 0.0
        return out


class DirectedSampler:
    """Goal-directed DLS steps at several scales, then Gaussian deltas around the full step."""

    def __init__(self, config: SamplerConfig, bridge: KinematicBridge) -> None:
        self.config = config
        self.bridge = bridge

    def sample(self, q: F64, goal: F64 | None, rng: np.random.Generator, n: int) -> F64:
        """(n, 7) actions: [zero], DLS x scales, DLS + N(0, sigma^2) for the rest."""
        cfg = self.config
        out = np.zeros((n, 7))
        noise = rng.normal(0.0, cfg.sigma_rad, size=(n, 7))  # drawn always: same rng stream
        i = 1 if cfg.include_zero_action else 0
        if goal is None:
            out[i:] = noise[i:]
            return out
        step = self.bridge.dls_step(q, goal, damping=cfg.damping, max_step=cfg.max_step_rad)
        for s in cfg.scales:
            if i >= n:
                break
            out[i] = s * step
            i += 1
        out[i:] = step + noise[i:]
        return out


class AnchorReturnSampler:
    """Wraps a sampler: with remembered anchors, adds candidates that return to them.

    Of the step anchors in memory (configurations the arm really reached, each stored with
    its TCP), the one whose TCP is nearest the goal gives the candidate ``q_anchor - q``, and
    the mean configuration of the two nearest gives another (a chained recall, e.g. the
    midpoint of A and B). A return is offered only when FK puts it closer to the goal than the
    node already is, so on steps where old anchors do not help nothing changes. They come on
    top of the base sampler's B candidates.
    """

    def __init__(self, base: CandidateSampler, memory: AnchorMemory,
                 bridge: KinematicBridge) -> None:
        self.base, self.memory, self.bridge = base, memory, bridge

    def sample(self, q: F64, goal: F64 | None, rng: np.random.Generator, n: int) -> F64:
        """Base candidates (n, 7), then up to two returns to remembered anchors."""
        out = self.base.sample(q, goal, rng, n)
        anchors = self.memory.steps
        if goal is None or not anchors:
            return out
        order = sorted(anchors, key=lambda a: float(np.linalg.norm(a.tcp - goal)))
        targets = [order[0].q]
        if len(order) > 1:
            targets.append((order[0].q + order[1].q) / 2.0)
        here = float(np.linalg.norm(self.bridge.tcp(q) - goal))
        extra = []
        for qa in targets:
            qa = self.bridge.clip(qa)
            if float(np.linalg.norm(self.bridge.tcp(qa) - goal)) < here - MIN_GAIN_M:
                extra.append(qa - q)
        return np.vstack([out, *extra]) if extra else out


def make_sampler(config: SamplerConfig, bridge: KinematicBridge,
                 memory: AnchorMemory | None = None) -> CandidateSampler:
    """The sampler named by ``config.kind``, returning to anchors when memory is given."""
    base: CandidateSampler = (JointGaussianSampler(config) if config.kind == "joint"
                              else DirectedSampler(config, bridge))
    if memory is not None and config.anchor_candidates:
        return AnchorReturnSampler(base, memory, bridge)
    return base
