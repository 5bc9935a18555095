"""The MCTS engine: the paper's four fixes (each test fails with its fix off), invariants,
and a golden seeded search."""

from __future__ import annotations

import math

import numpy as np
import pytest

from alp3d_core.config import MCTSConfig, SamplerConfig
from alp3d_core.events import Backups, Emitter, ListSink, NodeExpanded
from alp3d_core.frames import Frame
from alp3d_core.perception.memory import AnchorMemory, StepAnchor
from alp3d_core.planning.mcts import MCTSPlanner
from alp3d_core.planning.samplers import make_sampler
from alp3d_core.planning.selection import RootTable, root_table
from alp3d_core.robot.bridge import KinematicBridge
from alp3d_core.robot.scene import E3Scene
from alp3d_core.scorers import ExactScorer, Goal
from alp3d_core.world_models import GeometricOracle

GOAL = Goal(position=np.array([0.45, 0.2, 0.3]), label="A")



def _root_table(p: MCTSPlanner) -> RootTable:
    return root_table(p.tree, c=p.config.exploration_c, max_backup=p.config.f3_max_backup,
                      zero_eps=p.config.zero_action_eps)

def _planner(scene: E3Scene, bridge: KinematicBridge, *, sampler: object | None = None,
             scorer: object | None = None, seed: int = 0, emitter: Emitter | None = None,
             **cfg: object) -> MCTSPlanner:
    return MCTSPlanner(
        MCTSConfig(**cfg),  # type: ignore[arg-type]
        bridge=bridge, sampler=sampler or make_sampler(SamplerConfig(kind="joint"), bridge),
        world_model=GeometricOracle(scene.T_cam_tcp), scorer=scorer or ExactScorer(),
        rng=np.random.default_rng(seed), emitter=emitter)


class YawWorld:
    """A controlled landscape: actions turn only joint 1 (the base), so the TCP's yaw angle
    equals q[0]; candidate actions and scores are tables keyed by that angle."""

    def __init__(self, children: dict[float, list[float]], scores: dict[float, float]) -> None:
        self.children = children
        self.scores = scores

    def sample(self, q: np.ndarray, goal: object, rng: np.random.Generator, n: int) -> np.ndarray:
        out = np.zeros((n, 7))
        for i, d in enumerate(self.children.get(round(float(q[0]), 4), [])[:n]):
            out[i, 0] = d
        return out

    def score(self, frame: Frame, goal: Goal) -> float:
        yaw = round(math.atan2(frame.tcp[1], frame.tcp[0]), 4)
        return self.scores.get(yaw, 0.0)


def _yaw_planner(scene: E3Scene, bridge: KinematicBridge, world: YawWorld,
                 **cfg: object) -> MCTSPlanner:
    p = _planner(scene, bridge, sampler=world, scorer=world, **cfg)
    q0 = scene.home_q.copy()
    q0[0] = 0.0
    p.reset(q0)
    p.set_goal(GOAL)
    return p


# -- F1 ---------------------------------------------------------------------------------------
def _stutter_count(scene: E3Scene, bridge: KinematicBridge, f1: bool) -> int:
    p = _planner(scene, bridge, f1_max_q=f1, budget_sims=40, seed=3)
    p.reset(scene.home_q)
    p.set_goal(GOAL)
    zeros = 0
    for _ in range(12):
        d = p.search()
        zeros += d.is_zero
        q_next = p.tree.q[d.child] if d.child >= 0 else p.tree.q[p.tree.root]
        p.advance(d.child, q_next)
    return zeros


def test_f1_max_q_never_stays_still(scene: E3Scene, bridge: KinematicBridge) -> None:
    # The zero action's subtree holds the same moves as its siblings', so under UCB it gathers
    # visits; choosing the most-visited child then "stays still" (stutter). Max-Q with the zero
    # action filtered never does.
    assert _stutter_count(scene, bridge, f1=False) >= 3
    assert _stutter_count(scene, bridge, f1=True) == 0


# -- F2 ---------------------------------------------------------------------------------------
def _depth_after_advances(scene: E3Scene, bridge: KinematicBridge, f2: bool) -> list[int]:
    sink = ListSink()
    p = _planner(scene, bridge, f2_reset_depths=f2, budget_sims=30, emitter=Emitter([sink]))
    p.reset(scene.home_q)
    p.set_goal(GOAL)
    depths = []
    for _ in range(4):
        d = p.search()
        t = p.tree
        depths.append(max(t.depth[i] for i in t.subtree(t.root)) - t.depth[t.root])
        p.advance(d.child, p.tree.q[d.child] if d.child >= 0 else p.tree.q[p.tree.root])
    return depths


def test_f2_keeps_the_horizon(scene: E3Scene, bridge: KinematicBridge) -> None:
    assert _depth_after_advances(scene, bridge, f2=True) == [2, 2, 2, 2]
    shrunk = _depth_after_advances(scene, bridge, f2=False)
    assert shrunk[0] == 2 and shrunk[-1] == 0, shrunk  # the lookahead decays to nothing


# -- F3 ---------------------------------------------------------------------------------------
_STEPS = [0.01, 0.02, 0.03, 0.04]
F3_WORLD = YawWorld(
    children={0.0: [0.1, 0.2, 0.3, 0.4], 0.1: _STEPS, 0.2: _STEPS, 0.3: _STEPS, 0.4: _STEPS},
    scores={0.1: 0.3, 0.11: 1.0, 0.12: 0.0, 0.13: 0.0, 0.14: 0.0,  # one perfect path, poor rest
            0.2: 0.6, 0.21: 0.6, 0.22: 0.6, 0.23: 0.6, 0.24: 0.6,  # uniformly mediocre
            0.3: 0.1, 0.4: 0.1})


@pytest.mark.parametrize(("f3", "expected_yaw"), [(True, 0.1), (False, 0.2)])
def test_f3_max_backup_keeps_the_perfect_path(scene: E3Scene, bridge: KinematicBridge,
                                              f3: bool, expected_yaw: float) -> None:
    p = _yaw_planner(scene, bridge, F3_WORLD, branching=4, f3_max_backup=f3, f4_small_c=False,
                     budget_sims=40)
    d = p.search()
    assert round(float(p.tree.q[d.child][0]), 4) == expected_yaw


# -- F4 ---------------------------------------------------------------------------------------
F4_WORLD = YawWorld(children={0.0: [0.1, 0.2, 0.3, 0.4]},
                    scores={0.1: 0.70, 0.2: 0.72, 0.3: 0.74, 0.4: 0.76})  # gaps of 0.02


def _best_share(scene: E3Scene, bridge: KinematicBridge, f4: bool) -> float:
    p = _yaw_planner(scene, bridge, F4_WORLD, depth=1, f4_small_c=f4, budget_sims=200)
    p.search()
    visits = _root_table(p).visits
    return visits[3] / sum(visits)


def test_f4_small_c_lets_exploitation_dominate(scene: E3Scene, bridge: KinematicBridge) -> None:
    assert _best_share(scene, bridge, f4=True) > 0.8
    assert _best_share(scene, bridge, f4=False) < 0.4  # sqrt(2) spreads visits almost evenly


# -- invariants -------------------------------------------------------------------------------
def test_root_visits_equal_simulations(scene: E3Scene, bridge: KinematicBridge) -> None:
    p = _planner(scene, bridge, budget_sims=77)
    p.reset(scene.home_q)
    p.set_goal(GOAL)
    p.search()
    assert p.tree.visits[p.tree.root] == 77


def test_no_node_deeper_than_d_after_reroot(scene: E3Scene, bridge: KinematicBridge) -> None:
    p = _planner(scene, bridge, depth=3, budget_sims=50)
    p.reset(scene.home_q)
    p.set_goal(GOAL)
    for _ in range(5):
        d = p.search()
        t = p.tree
        assert all(t.depth[i] - t.depth[t.root] <= 3 for i in t.subtree(t.root))
        p.advance(d.child, t.q[d.child])
        assert t.depth[t.root] == 0


def test_every_node_c2w_is_fk_of_its_q(scene: E3Scene, bridge: KinematicBridge) -> None:
    sink = ListSink()
    p = _planner(scene, bridge, budget_sims=60, emitter=Emitter([sink]))
    p.reset(scene.home_q)
    p.set_goal(GOAL)
    for _ in range(3):
        d = p.search()
        p.advance(d.child, p.tree.q[d.child] + 1e-4)  # measured differs from predicted
    t = p.tree
    for i in range(len(t)):
        np.testing.assert_allclose(t.c2w[i], bridge.c2w(t.q[i]), atol=1e-12)
    expanded = sink.of(NodeExpanded)
    assert len(expanded) == len(t)
    for e in expanded:
        np.testing.assert_allclose(e.c2w, bridge.c2w(e.q), atol=1e-12)


def test_persistent_tree_keeps_subtree(scene: E3Scene, bridge: KinematicBridge) -> None:
    p = _planner(scene, bridge, budget_sims=60)
    p.reset(scene.home_q)
    p.set_goal(GOAL)
    d = p.search()
    kept = p.tree.subtree(d.child)
    c2w_before = p.tree.c2w[kept[1:]].copy()
    p.advance(d.child, p.tree.q[d.child])
    assert p.tree.root == d.child
    assert p.tree.subtree(p.tree.root) == kept
    np.testing.assert_array_equal(p.tree.c2w[kept[1:]], c2w_before)


def test_budget_in_seconds(scene: E3Scene, bridge: KinematicBridge) -> None:
    p = _planner(scene, bridge, budget_seconds=0.02)
    p.reset(scene.home_q)
    p.set_goal(GOAL)
    p.search()
    assert p.tree.visits[p.tree.root] > 10


def test_backup_events_match_tree(scene: E3Scene, bridge: KinematicBridge) -> None:
    sink = ListSink()
    p = _planner(scene, bridge, budget_sims=25, emitter=Emitter([sink]))
    p.reset(scene.home_q)
    p.set_goal(GOAL)
    p.search()
    (backups,) = sink.of(Backups)  # one event for the cycle, sent before the choice
    assert sink.events.index(backups) < next(
        i for i, e in enumerate(sink.events) if type(e).__name__ == "ActionChosen")
    assert len(backups.paths) == len(backups.values) == 25
    assert (backups.first_simulation, backups.last_simulation) == (1, 25)
    assert all(path[0] == p.tree.root for path in backups.paths)
    visits = [0] * len(p.tree)  # every node's visits are the paths through it
    for path in backups.paths:
        for i in path:
            visits[i] += 1
    assert visits == p.tree.visits
    best = [max((v for path, v in zip(backups.paths, backups.values) if i in path),
                default=-math.inf) for i in range(len(p.tree))]
    assert best == p.tree.max_value


# -- golden search ----------------------------------------------------------------------------
# Pinned from a reviewed run: a change to selection, expansion, backup or the sampler's
# random stream shows up here.
GOLDEN = {"nodes": 13, "root_visits": 64, "child_visits": [2, 60, 1, 1],
          "child_q": [0.684078, 0.786395, 0.59835, 0.679688], "chosen": 1}


def test_golden_seeded_search(scene: E3Scene, bridge: KinematicBridge) -> None:
    p = _planner(scene, bridge, seed=0, budget_sims=64)
    p.reset(scene.home_q)
    p.set_goal(GOAL)
    d = p.search()
    table = _root_table(p)
    kids, qs, visits = table.children, table.q, table.visits
    got = {"nodes": len(p.tree), "root_visits": p.tree.visits[p.tree.root],
           "child_visits": visits, "child_q": [round(q, 6) for q in qs],
           "chosen": kids.index(d.child)}
    assert got == GOLDEN


def test_same_seed_same_tree(scene: E3Scene, bridge: KinematicBridge) -> None:
    trees = []
    for _ in range(2):
        p = _planner(scene, bridge, seed=9, budget_sims=50)
        p.reset(scene.home_q)
        p.set_goal(GOAL)
        p.search()
        trees.append(p.snapshot())
    np.testing.assert_array_equal(trees[0].c2w, trees[1].c2w)
    np.testing.assert_array_equal(trees[0].visits, trees[1].visits)


def test_a_return_to_the_anchor_a_node_sits_at_is_not_offered(scene: E3Scene,
                                                              bridge: KinematicBridge) -> None:
    """At a step's root the arm is at the newest anchor: "returning" there is staying still
    (an action of about 1e-17 rad that FK's rounding may rank a hair closer), never a
    candidate; from elsewhere, a return that brings the TCP closer is offered."""
    memory = AnchorMemory()
    goal = GOAL.position
    cfg = SamplerConfig(kind="directed")
    sampler = make_sampler(cfg, bridge, memory)
    at = bridge.clip(scene.home_q + bridge.dls_step(scene.home_q, goal, damping=cfg.damping,
                                                    max_step=cfg.max_step_rad))
    memory.store_step(StepAnchor(step=1, goal_label="A", goal_position=goal, c2w=bridge.c2w(at),
                                 tcp=bridge.tcp(at), q=at))
    rng = np.random.default_rng(0)
    # Nudged by rounding-sized amounts, as the same configuration reached along other paths.
    for k in range(20):
        q = at + rng.normal(0.0, 1e-16, size=7) * (k > 0)
        assert sampler.sample(q, goal, rng, 4).shape == (4, 7)
    # From home, which is further from the goal, the return is the extra candidate.
    away = sampler.sample(scene.home_q, goal, rng, 4)
    assert away.shape == (5, 7)
    np.testing.assert_allclose(away[4], at - scene.home_q)
