"""3D-ALP's MCTS engine, with the paper's four structural fixes as switches (§3.4).

One *simulation* walks from the root by UCB1 to a leaf, expands it if it is shallower than the
lookahead depth D (all B candidate actions at once: FK for each child's c2w, one batched
world-model call, the scorer), and backs the leaf's score up the path. Each simulation adds
exactly one visit to the root.

* F1, zero-action trap: the executed action is the root child of max Q, zero actions filtered.
  Off: the most-visited child, the zero action allowed (UCB1's usual final choice).
* F2, depth decay: after re-rooting, depths are recomputed from the new root. Off: reused nodes
  keep the depth they were created at, so the horizon shrinks with every physical action.
* F3, averaging penalty: Max-MCTS, a node's Q is the max value backed up through it.
  Off: the mean.
* F4, UCB constant: c = 0.02, sized to score gaps of 0.01-0.05. Off: UCB1's sqrt(2).

The tree persists across physical actions: :meth:`MCTSPlanner.advance` re-roots at the
executed child and keeps its subtree with every stored c2w.
"""

from __future__ import annotations

import math
import time
from collections.abc import Generator

import numpy as np
from numpy.typing import NDArray

from alp3d_core.config import MCTSConfig
from alp3d_core.events import (
    ActionChosen,
    Backups,
    Emitter,
    ImaginedFrame,
    NodeEvaluated,
    NodeExpanded,
    PlanningEnded,
    PlanningStarted,
    RootAdvanced,
    StatsReset,
    positional_constructor,
)
from alp3d_core.frames import Frame
from alp3d_core.planning.blocking import block_kept, block_new, choice_columns, remember_free
from alp3d_core.planning.samplers import CandidateSampler
from alp3d_core.planning.selection import (
    Decision,
    RootTable,
    Rule,
    choose_child,
    is_zero_action,
    make_selector,
    root_table,
)
from alp3d_core.planning.tree import NO_PARENT, Tree, TreeSnapshot
from alp3d_core.robot.bridge import KinematicBridge
from alp3d_core.robot.obstacles import CollisionChecker
from alp3d_core.scorers import Goal, Scorer, batch_scorer
from alp3d_core.world_models.base import RenderBatch, WorldModel, batch_renderer

__all__ = ["MCTSPlanner"]

F64 = NDArray[np.float64]

# The events sent per node, built without the keyword constructor's cost.
_node_expanded = positional_constructor(NodeExpanded)
_node_evaluated = positional_constructor(NodeEvaluated)


def _emit_evaluations(emitter: Emitter, nodes: list[int], frames: list[Frame],
                      scores: list[float], blocked: list[bool] | None = None,
                      free: list[float] | None = None) -> None:
    """NodeEvaluated for each node, and its ImaginedFrame when a sink wants the pixels.
    ``blocked``/``free``: which nodes an obstacle blocks, and the scorer's own scores (E3-O)."""
    emit = emitter.emit
    wanted = emitter.imagined_frames_wanted
    for k, (node, frame, s) in enumerate(zip(nodes, frames, scores)):
        has_pixels = wanted and frame.hw is not None
        if blocked is not None and free is not None and blocked[k]:
            emit(_node_evaluated(node, float(s), has_pixels, True, float(free[k])))
        else:
            emit(_node_evaluated(node, float(s), has_pixels))
        if has_pixels:
            emit(ImaginedFrame(
                node=node,
                rgb=None if frame.rgb is None else frame.rgb.copy(),
                depth=None if frame.depth is None else frame.depth.copy(),
                segmentation=None if frame.segmentation is None else frame.segmentation.copy()))


def _planning_ended(tree: Tree, *, cycle: int, simulations: int, nodes_new: int,
                    max_backup: bool) -> PlanningEnded:
    """The summary of a finished cycle: what it ran, how large the live tree is."""
    alive = tree.subtree(tree.root)
    qs = [tree.q_value(j, max_backup=max_backup) for j in tree.children(tree.root)]
    finite = [q for q in qs if not math.isnan(q)]
    return PlanningEnded(cycle=cycle, root=tree.root, simulations=simulations,
                         nodes_total=len(alive), nodes_new=nodes_new,
                         best_q=max(finite) if finite else float("nan"),
                         max_depth=max(tree.depth[i] for i in alive) - tree.depth[tree.root])


def _action_chosen(tree: Tree, table: RootTable, cycle: int, chosen: int, action: F64,
                   rule: Rule, obstacles: bool) -> ActionChosen:
    """The event of a cycle's choice: the root's table, and E3-O's columns when ``obstacles``."""
    immediate, blocked, free = choice_columns(tree, table.children, obstacles)
    return ActionChosen(
        cycle=cycle, root=tree.root, children=tuple(table.children), q=tuple(table.q),
        visits=tuple(table.visits), explore=tuple(table.explore), total=tuple(table.total),
        zero=tuple(table.zero), chosen=chosen, action=action.copy(), rule=rule.value,
        immediate=immediate, blocked=blocked, free_score=free)


class MCTSPlanner:
    """Persistent-tree MCTS over candidate joint actions (see the module docstring)."""

    def __init__(self, config: MCTSConfig, *, bridge: KinematicBridge, sampler: CandidateSampler,
                 world_model: WorldModel, scorer: Scorer, rng: np.random.Generator,
                 emitter: Emitter | None = None, render: RenderBatch | None = None,
                 collision: CollisionChecker | None = None) -> None:
        """``collision``: E3-O's check of every child's motion (:mod:`.blocking`)."""
        self.config, self.bridge, self.sampler = config, bridge, sampler
        self.collision = collision if collision is not None and collision.obstacles else None
        self.world_model, self.scorer, self.rng = world_model, scorer, rng
        self._render = render or batch_renderer(world_model)  # an agent's counting renderer
        self._score = batch_scorer(scorer)
        self.emitter = emitter if emitter is not None and emitter.active else None
        self.tree = Tree()
        self._select = make_selector(self.tree, config.exploration_c, config.f3_max_backup)
        self.goal: Goal | None = None
        self.cycle = self.simulations_total = 0
        self._c = config.exploration_c
        self._nodes_before = self._sims_before = 0
        self._paths: list[tuple[int, ...]] = []  # this cycle's backups, for the Backups event
        self._values: list[float] = []
        self._last_rule = Rule.STAY
        self.search_seconds = 0.0  # planning time: inside search()/iter_search, without pauses

    # -- tree lifecycle -------------------------------------------------------------------
    def reset(self, q0: F64) -> None:
        """A fresh tree whose root is the measured configuration q0 (7,)."""
        self._send_backups()
        self.tree = Tree()
        self._select = make_selector(self.tree, self._c, self.config.f3_max_backup)
        c2w, tcp = self.bridge.c2w_tcp(np.asarray(q0, dtype=np.float64))
        score = self._score_poses(c2w[None], [0])[0] if self.goal is not None else 0.0
        self.tree.add_nodes(NO_PARENT, 0, self.cycle, np.asarray(q0)[None], np.zeros((1, 7)),
                            c2w[None], tcp[None], [score])  # node 0, the root of a new Tree
        if self.emitter is not None:
            self.emitter.emit(_node_expanded(0, NO_PARENT, 0, self.cycle, np.zeros(7), np.array(
                q0, dtype=np.float64), c2w.copy(), tcp.copy()))

    def set_goal(self, goal: Goal, *, force: bool = False) -> None:
        """Plan for ``goal``. When it moved more than ``rescore_tolerance_m``, every kept node is
        re-scored and its statistics start afresh (old Q-values answered another question)."""
        old, self.goal = self.goal, goal
        if not force and old is not None and old.label == goal.label and float(
                np.linalg.norm(old.position - goal.position)) <= self.config.rescore_tolerance_m:
            return
        t = self.tree
        nodes = t.subtree(t.root) if len(t) else []
        if not nodes:
            return
        if self.emitter is not None:
            self.emitter.emit(StatsReset(root=t.root, nodes=tuple(nodes)))
        scores = self._score_poses(t.c2w[nodes], nodes)
        for i, s in zip(nodes, scores):
            t.score[i] = s
        t.reset_stats(nodes)

    def _score_poses(self, c2ws: F64, nodes: list[int]) -> list[float]:
        assert self.goal is not None
        frames = self._render(np.ascontiguousarray(c2ws))
        scores = list(self._score(frames, self.goal))
        scores, blocked, free = block_kept(  # reset() scores the root of an empty tree
            self.tree, nodes, scores, self.collision is not None and len(self.tree) > 0)
        if self.emitter is not None:
            _emit_evaluations(self.emitter, nodes, frames, scores, blocked, free)
        return scores

    def _expand(self, node: int) -> int:
        """Create and evaluate the B children of ``node``; returns the first child's id."""
        assert self.goal is not None
        t = self.tree
        q = t.q[node].copy()
        actions = self.sampler.sample(q, self.goal.position, self.rng, self.config.branching)
        qs = self.bridge.clip(q + actions)
        actions = qs - q
        n = len(qs)
        c2ws = np.empty((n, 4, 4))
        tcps = np.empty((n, 3))
        for k in range(n):
            c2ws[k], tcps[k] = self.bridge.c2w_tcp(qs[k])
        frames = self._render(c2ws)
        scores = list(self._score(frames, self.goal))
        scores, blocked, free = block_new(self.collision, q, qs, scores)
        depth = t.depth[node] + 1
        first = t.add_nodes(node, depth, self.cycle, qs, actions, c2ws, tcps, scores, blocked)
        remember_free(t, range(first, first + n), blocked, free)
        if self.emitter is not None:
            # These four arrays were made here and the tree keeps its own copies, so the
            # events may hold rows of them: nothing else will ever write to them.
            emit = self.emitter.emit
            for k in range(n):
                emit(_node_expanded(first + k, node, depth, self.cycle, actions[k], qs[k],
                                    c2ws[k], tcps[k]))
            _emit_evaluations(self.emitter, list(range(first, first + n)), frames, scores,
                              blocked, free)
        return first

    def simulate(self) -> None:
        """Run one simulation: select (UCB1), expand, evaluate, back up."""
        t = self.tree
        visits, num_children, depth, score = t.visits, t.num_children, t.depth, t.score
        blocked = t.blocked
        select, horizon = self._select, self.config.depth
        node = t.root
        path = [node]
        while True:
            if num_children[node] == 0:
                if depth[node] < horizon and not blocked[node] and len(t) < self.config.max_nodes:
                    node = self._expand(node)
                    path.append(node)
                value = score[node]
                break
            node = select(node)
            path.append(node)
            if visits[node] == 0:
                value = score[node]
                break
        t.backup(path, value)
        self.simulations_total += 1
        if self.emitter is not None:  # sent as one Backups event when the cycle ends
            self._paths.append(tuple(path))
            self._values.append(value)

    # -- one planning cycle -------------------------------------------------------------------
    def search(self) -> Decision:
        """Run the budget from the current root and choose the action to execute."""
        t0 = time.perf_counter()
        self.begin_search()
        if self.config.budget_seconds is not None:
            deadline = time.perf_counter() + self.config.budget_seconds
            while time.perf_counter() < deadline:
                self.simulate()
        else:
            for _ in range(self.config.budget_sims):
                self.simulate()
        decision = self.finish_search()
        self.search_seconds += time.perf_counter() - t0
        return decision

    def iter_search(self) -> Generator[int, None, Decision]:
        """:meth:`search` one simulation at a time: yields the simulation count after each,
        returns the decision. A debugger drives it to pause between simulations."""
        clock = time.perf_counter
        t0 = clock()
        self.begin_search()
        self.search_seconds += clock() - t0
        done = 0
        deadline = math.inf
        while True:
            if self.config.budget_seconds is None:
                if done >= self.config.budget_sims:
                    break
            elif done and clock() >= deadline:
                break
            t0 = clock()
            if done == 0 and self.config.budget_seconds is not None:
                deadline = t0 + self.config.budget_seconds
            self.simulate()
            self.search_seconds += clock() - t0  # planning time alone, without pauses
            done += 1
            yield done
        t0 = clock()
        decision = self.finish_search()
        self.search_seconds += clock() - t0
        return decision

    def begin_search(self) -> None:
        """Open a planning cycle (done by :meth:`search`)."""
        if self.goal is None:
            raise RuntimeError("set_goal() must be called before search()")
        t = self.tree
        self._send_backups()  # those of a cycle that was left unfinished (a debugger moved on)
        self.cycle += 1
        self._nodes_before = len(t)
        self._sims_before = self.simulations_total
        if self.emitter is not None:
            self.emitter.emit(PlanningStarted(cycle=self.cycle, root=t.root,
                                              goal=self.goal.position.copy(),
                                              nodes_alive=len(t.subtree(t.root))))

    def finish_search(self) -> Decision:
        """Close the planning cycle: choose the action (done by :meth:`search`)."""
        t = self.tree
        self._send_backups()
        decision = self._choose()
        if self.emitter is not None:
            self.emitter.emit(_planning_ended(
                t, cycle=self.cycle, simulations=self.simulations_total - self._sims_before,
                nodes_new=len(t) - self._nodes_before, max_backup=self.config.f3_max_backup))
        return decision

    def _send_backups(self) -> None:
        if self.emitter is not None and self._paths:
            self.emitter.emit(Backups(
                cycle=self.cycle, first_simulation=self.simulations_total - len(self._paths) + 1,
                paths=tuple(self._paths), values=tuple(map(float, self._values))))
        self._paths, self._values = [], []

    def reconfigure(self, config: MCTSConfig) -> None:
        """Use new settings from the next planning cycle on; the tree is kept."""
        self.config, self._c = config, config.exploration_c
        self._select = make_selector(self.tree, self._c, config.f3_max_backup)

    def _choose(self) -> Decision:
        t, cfg = self.tree, self.config
        table = root_table(t, c=self._c, max_backup=cfg.f3_max_backup,
                           zero_eps=cfg.zero_action_eps)
        chosen, rule = choose_child(t, table, f1_max_q=cfg.f1_max_q,
                                    hold_when_no_gain=cfg.hold_when_no_gain,
                                    max_backup=cfg.f3_max_backup)
        if chosen < 0:
            action = np.zeros(7)
            is_zero = rule is not Rule.HOLD  # a hold is F1's deliberate stop, not a zero choice
        else:
            action = t.q[chosen] - t.q[t.root]
            is_zero = is_zero_action(t.action[chosen], cfg.zero_action_eps)
        self._last_rule = rule
        if self.emitter is not None:
            self.emitter.emit(_action_chosen(t, table, self.cycle, chosen, action, rule,
                                             self.collision is not None))
        return Decision(action=action, child=chosen, rule=rule, is_zero=is_zero)

    # -- after the physical action ----------------------------------------------------------
    def advance(self, child: int, q_measured: F64) -> None:
        """Re-root at the executed child (or keep the root for "stay") and anchor it at the
        measured configuration: its c2w becomes FK(q_measured) (paper Eq. 1)."""
        t = self.tree
        old_root = t.root
        alive_before = len(t.subtree(old_root))
        if child >= 0 and t.parent[child] != old_root:
            raise ValueError(f"node {child} is not a child of the root {old_root}")
        root = child if child >= 0 else old_root
        # Held: the root's candidates were all worse than staying; draw new ones.
        cleared = child < 0 and self._last_rule is Rule.HOLD
        q_measured = np.asarray(q_measured, dtype=np.float64)
        c2w, tcp = self.bridge.c2w_tcp(q_measured)
        kept = t.reroot(root, q_measured, c2w, tcp, reset_depths=self.config.f2_reset_depths,
                        clear_children=cleared)
        if self.goal is not None:
            t.score[root] = self._score_poses(c2w[None], [root])[0]
        if self.emitter is not None:
            self.emitter.emit(RootAdvanced(old_root=old_root, new_root=root, nodes_kept=len(kept),
                                           nodes_dropped=alive_before - len(kept),
                                           depths_reset=self.config.f2_reset_depths,
                                           q=q_measured.copy(), c2w=c2w.copy(), tcp=tcp.copy(),
                                           children_cleared=cleared))

    def snapshot(self) -> TreeSnapshot:
        """A copy of the tree for drawing."""
        return self.tree.snapshot(self.cycle, max_backup=self.config.f3_max_backup)
