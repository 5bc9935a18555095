"""The planner and the replayer share the tree's rules: a tree rebuilt from the event stream
alone equals the planner's own tree, array by array, after every planning cycle and every
physical action, with each fix on and off."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from alp3d_core import AgentConfig, MCTSConfig
from alp3d_core.e3 import EpisodeRunner
from alp3d_core.planning import TreeRebuilder, TreeSnapshot
from alp3d_core.planning.selection import exploration, make_selector, root_table
from alp3d_core.planning.tree import Tree

BASE = AgentConfig(actions_per_step=3, mcts=MCTSConfig(budget_sims=24))
SWITCHES = [None, "f1_max_q", "f2_reset_depths", "f3_max_backup", "f4_small_c",
            "hold_when_no_gain"]


def _assert_same(live: TreeSnapshot, rebuilt: TreeSnapshot, where: str) -> None:
    assert (live.root, live.cycle, live.size) == (rebuilt.root, rebuilt.cycle, rebuilt.size), where
    for field in dataclasses.fields(TreeSnapshot):
        a, b = getattr(live, field.name), getattr(rebuilt, field.name)
        if isinstance(a, np.ndarray):
            assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), f"{field.name} {where}"


@pytest.mark.parametrize("switch_off", SWITCHES)
def test_rebuilt_tree_equals_the_planners(switch_off: str | None) -> None:
    mcts = BASE.mcts if switch_off is None else dataclasses.replace(BASE.mcts,
                                                                    **{switch_off: False})
    rebuilder = TreeRebuilder()
    runner = EpisodeRunner(dataclasses.replace(BASE, mcts=mcts), 0, 2, sinks=[rebuilder])
    gen = runner.iter_episode(fine=False)
    checked = 0
    while True:
        try:
            point = next(gen)
        except StopIteration:
            break
        if point in ("cycle", "action"):
            live, rebuilt = runner.tree_snapshot(), rebuilder.snapshot()
            assert live is not None and rebuilt is not None
            _assert_same(live, rebuilt, f"after {point} {checked}")
            checked += 1
    assert checked >= 10


def _random_tree(rng: np.random.Generator) -> Tree:
    t = Tree()
    z7, z3, e4 = np.zeros((1, 7)), np.zeros((1, 3)), np.eye(4)[None]
    t.add_nodes(-1, 0, 0, z7, z7, e4, z3, [0.5])
    t.add_nodes(0, 1, 0, np.zeros((4, 7)), rng.normal(size=(4, 7)), np.tile(e4, (4, 1, 1)),
                np.zeros((4, 3)), rng.random(4).tolist())
    for _ in range(30):
        leaf = 1 + int(rng.integers(4))
        if rng.random() < 0.2:
            continue  # leave some children unvisited now and then
        t.backup([0, leaf], float(rng.random()))
    return t


def test_selection_uses_the_exploration_term_it_reports() -> None:
    """The selector descends to the child of max Q + exploration(...) (the Why panel's and the
    inspector's number), or to an unvisited child first."""
    rng = np.random.default_rng(0)
    for _ in range(50):
        t = _random_tree(rng)
        for max_backup in (True, False):
            c = float(rng.choice([0.02, math.sqrt(2.0)]))
            table = root_table(t, c=c, max_backup=max_backup, zero_eps=1e-6)
            unvisited = [j for j, v in zip(table.children, table.visits) if v == 0]
            expected = unvisited[0] if unvisited else table.children[int(np.argmax(table.total))]
            assert make_selector(t, c, max_backup)(0) == expected
            for v, e in zip(table.visits, table.explore):
                assert e == exploration(c, t.visits[0], v)


def test_subtree_is_breadth_first_over_every_descendant() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        t = Tree()
        t.add_nodes(-1, 0, 0, np.zeros((1, 7)), np.zeros((1, 7)), np.zeros((1, 4, 4)),
                    np.zeros((1, 3)), [0.0])
        for _ in range(300):
            parent = int(rng.integers(len(t)))
            if t.num_children[parent] == 0:
                b = int(rng.integers(1, 6))
                t.add_nodes(parent, t.depth[parent] + 1, 0, np.zeros((b, 7)),
                            np.zeros((b, 7)), np.zeros((b, 4, 4)), np.zeros((b, 3)), [0.0] * b)
        for root in rng.integers(len(t), size=5).tolist():
            expected, queue = [], [root]  # the plain queue-based walk
            while queue:
                node = queue.pop(0)
                expected.append(node)
                queue += [k for k in range(len(t)) if t.parent[k] == node]
            assert t.subtree(root) == expected
