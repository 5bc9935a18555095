"""The search tree as a struct of arrays, indexed by node id.

Node ids are stable for a whole episode and never reused, so events, snapshots and the
debugger can refer to them. Per-node scalars live in Python lists (the hot selection loop reads
them element by element, where lists beat numpy); per-node vectors live in growable numpy
arrays. Nothing is freed when the root advances: nodes outside the new root's subtree are
simply no longer reachable. Memory therefore grows with the nodes created in an episode, which
is bounded by (physical actions) x (B + B^2 + ... + B^D) for depth D and branching B.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["NO_PARENT", "Tree", "TreeSnapshot"]

NO_PARENT = -1
F64 = NDArray[np.float64]


@dataclass(frozen=True, slots=True, eq=False)
class TreeSnapshot:
    """A copy of the tree for drawing and inspection; safe to read while planning goes on.

    Arrays are over every node created so far (N); ``alive`` marks the current root's subtree.
    """

    root: int
    cycle: int
    parent: NDArray[np.int64]  # (N,)
    depth: NDArray[np.int64]  # (N,) as stored (relative to the root when F2 is on)
    created_cycle: NDArray[np.int64]  # (N,)
    visits: NDArray[np.int64]  # (N,)
    q_value: NDArray[np.float64]  # (N,) NaN for unvisited nodes
    max_value: NDArray[np.float64]  # (N,) NaN for unvisited nodes
    score: NDArray[np.float64]  # (N,)
    alive: NDArray[np.bool_]  # (N,)
    q: NDArray[np.float64]  # (N, 7)
    action: NDArray[np.float64]  # (N, 7)
    c2w: NDArray[np.float64]  # (N, 4, 4)
    tcp: NDArray[np.float64]  # (N, 3)
    blocked: NDArray[np.bool_]  # (N,) E3-O: the motion to the node hits an obstacle (score 0)

    @property
    def size(self) -> int:
        """Number of nodes created so far."""
        return int(self.parent.shape[0])

    def children(self, node: int) -> NDArray[np.int64]:
        """Ids of the children of ``node``."""
        return np.nonzero(self.parent == node)[0]


class Tree:
    """Struct-of-arrays search tree. Children of a node are contiguous ids."""

    def __init__(self, capacity: int = 256) -> None:
        self.parent: list[int] = []
        self.depth: list[int] = []
        self.first_child: list[int] = []
        self.num_children: list[int] = []
        self.visits: list[int] = []
        self.value_sum: list[float] = []
        self.max_value: list[float] = []
        self.score: list[float] = []
        self.created_cycle: list[int] = []
        self.blocked: list[bool] = []  # E3-O: never expanded, scored 0
        self.free_score: dict[int, float] = {}  # E3-O: a blocked node's score without obstacles
        self._q = np.zeros((capacity, 7))
        self._action = np.zeros((capacity, 7))
        self._c2w = np.zeros((capacity, 4, 4))
        self._tcp = np.zeros((capacity, 3))
        self.root = 0

    def __len__(self) -> int:
        return len(self.parent)

    def _grow(self, needed: int) -> None:
        cap = self._q.shape[0]
        if needed <= cap:
            return
        new = max(needed, 2 * cap)
        for name in ("_q", "_action", "_c2w", "_tcp"):
            old = getattr(self, name)
            arr = np.zeros((new, *old.shape[1:]))
            arr[:cap] = old
            setattr(self, name, arr)

    @property
    def q(self) -> F64:
        """(N, 7) configurations (a view; do not keep it across additions)."""
        return self._q[: len(self)]

    @property
    def action(self) -> F64:
        """(N, 7) actions from each node's parent."""
        return self._action[: len(self)]

    @property
    def c2w(self) -> F64:
        """(N, 4, 4) camera poses."""
        return self._c2w[: len(self)]

    @property
    def tcp(self) -> F64:
        """(N, 3) TCP positions."""
        return self._tcp[: len(self)]

    def add_nodes(self, parent: int, depth: int, cycle: int, qs: F64, actions: F64, c2ws: F64,
                  tcps: F64, scores: list[float], blocked: list[bool] | None = None) -> int:
        """Append len(qs) sibling nodes under ``parent``; returns the first new id.
        ``blocked``: which of them an obstacle blocks (none by default)."""
        first = len(self)
        n = len(qs)
        self._grow(first + n)
        self._q[first:first + n] = qs
        self._action[first:first + n] = actions
        self._c2w[first:first + n] = c2ws
        self._tcp[first:first + n] = tcps
        self.parent.extend([parent] * n)
        self.depth.extend([depth] * n)
        self.first_child.extend([-1] * n)
        self.num_children.extend([0] * n)
        self.visits.extend([0] * n)
        self.value_sum.extend([0.0] * n)
        self.max_value.extend([-np.inf] * n)
        self.score.extend(scores)
        self.created_cycle.extend([cycle] * n)
        self.blocked.extend(blocked if blocked is not None else [False] * n)
        if parent != NO_PARENT:
            self.first_child[parent] = first
            self.num_children[parent] = n
        return first

    def append_node(self, node: int, parent: int, depth: int, cycle: int, q: F64, action: F64,
                    c2w: F64, tcp: F64, score: float) -> None:
        """Add one node with a known id (rebuilding a tree from events, in id order)."""
        if node != len(self):
            raise ValueError(f"node {node} arrives out of order (expected {len(self)})")
        self.add_nodes(NO_PARENT, depth, cycle, q[None], action[None], c2w[None], tcp[None],
                       [score])
        self.parent[node] = parent
        if parent != NO_PARENT:
            if self.first_child[parent] < 0:
                self.first_child[parent] = node
            self.num_children[parent] += 1

    def children(self, node: int) -> range:
        """Ids of the children of ``node``."""
        fc = self.first_child[node]
        return range(fc, fc + self.num_children[node]) if fc >= 0 else range(0)

    def q_value(self, node: int, *, max_backup: bool) -> float:
        """Q of a node: its max backed-up value (F3) or the mean; NaN when unvisited."""
        v = self.visits[node]
        if v == 0:
            return float("nan")
        return self.max_value[node] if max_backup else self.value_sum[node] / v

    # -- the tree's rules: every change of statistics or structure after creation ------------
    # The planner and the replayer (:class:`~alp3d_core.planning.replay.TreeRebuilder`) both
    # go through these, so a recording rebuilds exactly the tree the planner had.
    def backup(self, path: list[int] | tuple[int, ...], value: float) -> None:
        """One simulation's backup: every node on ``path`` gets a visit, ``value`` added to its
        sum and folded into its max (F3 reads the max, plain MCTS the mean)."""
        visits, value_sum, max_value = self.visits, self.value_sum, self.max_value
        for i in path:
            visits[i] += 1
            value_sum[i] += value
            max_value[i] = max(max_value[i], value)

    def reset_stats(self, nodes: list[int] | tuple[int, ...]) -> None:
        """Forget the visits and values of ``nodes`` (their Q answered another goal)."""
        for i in nodes:
            self.visits[i], self.value_sum[i], self.max_value[i] = 0, 0.0, -math.inf

    def reroot(self, new_root: int, q: F64, c2w: F64, tcp: F64, *, reset_depths: bool,
               clear_children: bool) -> list[int]:
        """Make ``new_root`` the root, anchored at the measured configuration: its q, c2w and
        TCP are replaced. ``clear_children`` drops its children (after a hold, fresh
        candidates are drawn); ``reset_depths`` (F2) counts depths from the new root again.
        Returns the ids kept (the new root's subtree)."""
        self.root = new_root
        self.blocked[new_root] = False  # the arm is there: whatever blocked it did not
        self.free_score.pop(new_root, None)
        if clear_children:
            self.first_child[new_root], self.num_children[new_root] = -1, 0
        self._q[new_root], self._c2w[new_root], self._tcp[new_root] = q, c2w, tcp
        kept = self.subtree(new_root)
        if reset_depths:
            base = self.depth[new_root]
            depth = self.depth
            for i in kept:
                depth[i] -= base
        return kept

    def subtree(self, node: int) -> list[int]:
        """Ids of ``node`` and all its descendants, breadth first (each level in the order
        of its parents, each node's children in id order)."""
        n = len(self)
        first = np.fromiter(self.first_child, dtype=np.int64, count=n)
        count = np.fromiter(self.num_children, dtype=np.int64, count=n)
        levels = [np.array([node], dtype=np.int64)]
        level = levels[0]
        while True:
            f, c = first[level], count[level]
            has = f >= 0
            f, c = f[has], c[has]
            total = int(c.sum())
            if total == 0:
                break
            # Each parent's children are the contiguous ids f .. f + c - 1: one arange for the
            # whole level, shifted per parent.
            starts = np.cumsum(c) - c
            level = np.arange(total, dtype=np.int64) + np.repeat(f - starts, c)
            levels.append(level)
        return np.concatenate(levels).tolist()

    def snapshot(self, cycle: int, *, max_backup: bool) -> TreeSnapshot:
        """Copy everything a drawing needs."""
        n = len(self)
        visits = np.array(self.visits, dtype=np.int64)
        vsum = np.array(self.value_sum, dtype=np.float64)
        vmax = np.array(self.max_value, dtype=np.float64)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(visits > 0, vsum / np.maximum(visits, 1), np.nan)
        vmax = np.where(visits > 0, vmax, np.nan)
        alive = np.zeros(n, dtype=bool)
        if n:
            alive[self.subtree(self.root)] = True
        return TreeSnapshot(
            root=self.root, cycle=cycle,
            parent=np.array(self.parent, dtype=np.int64),
            depth=np.array(self.depth, dtype=np.int64),
            created_cycle=np.array(self.created_cycle, dtype=np.int64),
            visits=visits, q_value=vmax if max_backup else mean, max_value=vmax,
            score=np.array(self.score, dtype=np.float64), alive=alive,
            q=self.q.copy(), action=self.action.copy(), c2w=self.c2w.copy(),
            tcp=self.tcp.copy(), blocked=np.array(self.blocked, dtype=bool))
