"""E3 agents: greedy, greedy with memory, MCTS (D=1 and 3D-ALP) and a CEM baseline.

All share one candidate sampler, one world model and one scorer, built by :func:`make_agent`.
An agent is asked for a :class:`~alp3d_core.planning.selection.Decision` given the goal it
believes (or None when it has no estimate) and told the measured configuration after each
action.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Generator
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from alp3d_core.config import AgentConfig, MCTSConfig
from alp3d_core.events import ActionChosen, Emitter
from alp3d_core.planning.blocking import block_new
from alp3d_core.planning.mcts import MCTSPlanner
from alp3d_core.planning.samplers import CandidateSampler
from alp3d_core.planning.selection import Decision, Rule, is_zero_action
from alp3d_core.planning.tree import TreeSnapshot
from alp3d_core.robot.bridge import KinematicBridge
from alp3d_core.robot.obstacles import CollisionChecker
from alp3d_core.scorers import Goal, Scorer, batch_scorer
from alp3d_core.world_models.base import (
    CountingRenderer,
    WorldModel,
    batch_renderer,
    wants_real_rgb,
)

__all__ = ["Agent", "CEMAgent", "GreedyAgent", "MCTSAgent"]

F64 = NDArray[np.float64]


class Agent(Protocol):
    """What the episode loop needs from an agent."""

    def reset(self, q0: F64) -> None:
        """Start an episode at the measured configuration q0 (7,)."""
        ...

    def decide(self, goal: Goal | None) -> Decision:
        """Choose the next physical action."""
        ...

    def advance(self, decision: Decision, q_measured: F64) -> None:
        """Learn the measured configuration (7,) after executing ``decision``."""
        ...

    def decide_iter(self, goal: Goal | None) -> Generator[int, None, Decision]:
        """:meth:`decide`, yielding after each simulation (for a debugger's stepping)."""
        ...

    def snapshot(self) -> TreeSnapshot | None:
        """A copy of the search tree for drawing, or None for agents without one."""
        ...

    def reconfigure(self, mcts: MCTSConfig) -> None:
        """Use new planner settings from the next decision on (what an agent can change
        without starting over)."""
        ...

    @property
    def planning_seconds(self) -> float:
        """Time spent planning in this episode (the planner's own clock)."""
        ...

    @property
    def simulations(self) -> int:
        """Simulations run in this episode (0 for agents that run none)."""
        ...

    @property
    def world_model_calls(self) -> int:
        """Frames asked of the world model in this episode (its compute)."""
        ...


class _Base:
    def __init__(self, config: AgentConfig, *, bridge: KinematicBridge, sampler: CandidateSampler,
                 world_model: WorldModel, scorer: Scorer, rng: np.random.Generator,
                 emitter: Emitter | None, collision: CollisionChecker | None = None) -> None:
        self.config = config
        # E3-O: every candidate's motion is checked alike; a blocked one scores 0.
        self.collision = collision if collision is not None and collision.obstacles else None
        self.bridge = bridge
        self.sampler = sampler
        self.world_model = world_model
        self.scorer = scorer
        self._render = CountingRenderer(batch_renderer(world_model))
        self._score = batch_scorer(scorer)
        self.rng = rng
        self.emitter = emitter if emitter is not None and emitter.active else None
        self.q = np.zeros(7)
        self.cycle = 0
        self._blocked: list[bool] = []  # this decision's candidates (E3-O), for ActionChosen
        self._free: list[float] = []

    def snapshot(self) -> TreeSnapshot | None:
        return None

    def reconfigure(self, mcts: MCTSConfig) -> None:
        self.config = dataclasses.replace(self.config, mcts=mcts)

    @property
    def planning_seconds(self) -> float:
        return 0.0

    @property
    def simulations(self) -> int:
        return 0

    @property
    def world_model_calls(self) -> int:
        return self._render.calls

    def reset(self, q0: F64) -> None:
        self.q = np.asarray(q0, dtype=np.float64).copy()
        self.cycle = 0

    def advance(self, decision: Decision, q_measured: F64) -> None:
        del decision
        self.q = np.asarray(q_measured, dtype=np.float64).copy()

    def decide(self, goal: Goal | None) -> Decision:
        raise NotImplementedError

    def decide_iter(self, goal: Goal | None) -> Generator[int, None, Decision]:
        # One-shot agents have no simulations to step through.
        return self.decide(goal)
        yield 0  # pragma: no cover - makes this a generator

    def _evaluate(self, actions: F64, goal: Goal) -> tuple[F64, list[float]]:
        qs = self.bridge.clip(self.q + actions)
        c2ws = np.stack([self.bridge.c2w(q) for q in qs])
        scores, blocked, free = block_new(self.collision, self.q, qs,
                                          list(self._score(self._render(c2ws), goal)))
        if blocked is not None and free is not None:
            self._blocked += blocked
            self._free += [v if b else math.nan for b, v in zip(blocked, free)]
        return qs - self.q, scores

    def _random_move(self, n: int) -> Decision:
        """No goal estimate, no signal: one of n sampled candidates, uniformly at random."""
        actions = self.sampler.sample(self.q, None, self.rng, n)
        k = int(self.rng.integers(n))
        qs = self.bridge.clip(self.q + actions)
        action = qs[k] - self.q
        self._emit_choice([math.nan] * n, k, action, Rule.RANDOM, qs - self.q)
        return self._decision(action, -1, Rule.RANDOM)

    def _decision(self, action: F64, child: int, rule: Rule) -> Decision:
        return Decision(action, child, rule,
                        is_zero_action(action, self.config.mcts.zero_action_eps))

    def _emit_choice(self, scores: list[float], chosen: int, action: F64, rule: Rule,
                     actions: F64) -> None:
        if self.emitter is None:
            return
        n = len(scores)
        eps = self.config.mcts.zero_action_eps
        # E3-O's columns, when every candidate was checked (not for CEM's single best).
        checked = self.collision is not None and len(self._blocked) == n
        self.emitter.emit(ActionChosen(
            cycle=self.cycle, root=-1, children=tuple(range(n)), q=tuple(scores),
            visits=tuple([1] * n), explore=tuple([0.0] * n), total=tuple(scores),
            zero=tuple(is_zero_action(a, eps) for a in actions), chosen=chosen,
            action=action.copy(), rule=rule.value,
            immediate=tuple(scores) if checked else (),
            blocked=tuple(self._blocked) if checked else (),
            free_score=tuple(self._free) if checked else ()))


class GreedyAgent(_Base):
    """The paper's reactive baseline: best immediate S_exact among its candidates, as many as
    ``config.candidates_per_decision`` (the paper: "the same number of actions per step").

    Without a goal estimate it has no signal and picks one candidate uniformly at random.
    ``greedy`` gets goals from the current frames only, ``greedy-memory`` from the anchor
    memory; the episode loop decides which.
    """

    def decide(self, goal: Goal | None) -> Decision:
        self.cycle += 1
        self._blocked, self._free = [], []
        b = self.config.candidates_per_decision
        if goal is None:
            return self._random_move(b)
        actions = self.sampler.sample(self.q, goal.position, self.rng, b)
        actions, scores = self._evaluate(actions, goal)
        k = int(np.argmax(scores))
        self._emit_choice(scores, k, actions[k], Rule.GREEDY, actions)
        return self._decision(actions[k], k, Rule.GREEDY)


class CEMAgent(_Base):
    """Cross-entropy method over one action, with the anchor memory and as many world-model
    calls per action as greedy's candidates (``config.candidates_per_decision``).

    Round 1 draws its population from the shared sampler (so it sees the same kinds of
    candidates as the tree); later rounds draw from a Gaussian refitted to the elites. The
    best candidate ever scored is executed. Without a goal it moves at random, like greedy.
    """

    def decide(self, goal: Goal | None) -> Decision:
        self.cycle += 1
        self._blocked, self._free = [], []
        calls = self.config.candidates_per_decision
        rounds = self.config.cem_iterations
        pop = max(2, math.ceil(calls / rounds))
        if goal is None:
            return self._random_move(pop)
        samples = self.sampler.sample(self.q, goal.position, self.rng, pop)
        best_a, best_s = np.zeros(7), -math.inf
        n_elite = max(1, round(self.config.cem_elite_frac * pop))
        mean, std = np.zeros(7), np.full(7, self.config.sampler.sigma_rad)
        for r in range(rounds):
            if r > 0:
                samples = self.rng.normal(mean, std, size=(pop, 7))
            samples, scores = self._evaluate(samples, goal)
            order = np.argsort(scores)[::-1]
            if scores[order[0]] > best_s:
                best_s, best_a = scores[order[0]], samples[order[0]].copy()
            elites = samples[order[:n_elite]]
            mean = elites.mean(axis=0)
            std = np.maximum(elites.std(axis=0), 1e-3)
        self._emit_choice([best_s], 0, best_a, Rule.CEM, best_a[None])
        return self._decision(best_a, 0, Rule.CEM)


class MCTSAgent(_Base):
    """3D-ALP: the persistent-tree MCTS planner (``mcts-d1`` is the same with D=1)."""

    def __init__(self, config: AgentConfig, **kwargs: object) -> None:
        super().__init__(config, **kwargs)  # type: ignore[arg-type]
        self.planner = MCTSPlanner(config.mcts, bridge=self.bridge, sampler=self.sampler,
                                   world_model=self.world_model, scorer=self.scorer, rng=self.rng,
                                   emitter=self.emitter, render=self._render,
                                   collision=self.collision)
        # A world model that re-anchors on every real frame (the latent one) predicts anew
        # after each action: the kept nodes' scores must be recomputed every cycle.
        self._restless = wants_real_rgb(self.world_model)

    def reset(self, q0: F64) -> None:
        super().reset(q0)
        self.planner.goal = None
        self.planner.reset(q0)

    def snapshot(self) -> TreeSnapshot | None:
        return self.planner.snapshot()

    def reconfigure(self, mcts: MCTSConfig) -> None:
        super().reconfigure(mcts)
        self.planner.reconfigure(mcts)

    @property
    def planning_seconds(self) -> float:
        return self.planner.search_seconds

    @property
    def simulations(self) -> int:
        return self.planner.simulations_total

    def decide(self, goal: Goal | None) -> Decision:
        if goal is None:
            return self._no_goal()
        self.planner.set_goal(goal, force=self._restless)
        return self.planner.search()

    def decide_iter(self, goal: Goal | None) -> Generator[int, None, Decision]:
        if goal is None:
            return self._no_goal()
        self.planner.set_goal(goal, force=self._restless)
        return (yield from self.planner.iter_search())

    def _no_goal(self) -> Decision:
        # No estimate at all (memory never saw the target): nothing to plan for.
        self.cycle += 1
        return self._random_move(self.config.mcts.branching)

    def advance(self, decision: Decision, q_measured: F64) -> None:
        super().advance(decision, q_measured)
        if decision.rule is Rule.RANDOM:
            self.planner.reset(q_measured)  # the tree no longer describes where the arm is
        else:
            self.planner.advance(decision.child, q_measured)
