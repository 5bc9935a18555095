"""Selection rules: how a simulation walks the tree (UCB1) and how a planning cycle picks the
action to execute (F1), as pure functions over a :class:`~alp3d_core.planning.tree.Tree`.

The planner, the debugger's "Why" panel and its inspector all read these, so the numbers a
person sees are the numbers the planner used.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from alp3d_core.planning.tree import Tree

__all__ = ["RULE_TEXT", "Decision", "RootTable", "Rule", "choose_child", "exploration",
           "is_zero_action", "make_selector", "root_table", "rule_text"]

F64 = NDArray[np.float64]


class Rule(enum.StrEnum):
    """Why an action was chosen. The value is the name events and recordings carry."""

    MAX_Q = "max-q"  # F1: the moving root child of max Q
    MOST_VISITED = "most-visited"  # F1 off: UCB1's usual final choice, the zero action allowed
    HOLD = "hold"  # F1 with hold: no moving child beats staying; stay and draw new candidates
    STAY = "stay"  # no usable child at all
    GREEDY = "greedy"  # best immediate score among the candidates
    RANDOM = "random"  # no goal estimate: a candidate uniformly at random
    CEM = "cem"  # the best sample of the cross-entropy method


RULE_TEXT: dict[Rule, str] = {
    Rule.MAX_Q: "max-Q over moving children (F1)",
    Rule.MOST_VISITED: "most-visited child (F1 off: the zero action may win)",
    Rule.HOLD: "no moving child beats staying: hold, draw new candidates (F1)",
    Rule.STAY: "no usable child: stay",
    Rule.GREEDY: "best immediate score (greedy)",
    Rule.RANDOM: "uniformly at random: no goal estimate",
    Rule.CEM: "CEM best sample",
}


def rule_text(rule: str) -> str:
    """A person's words for the rule that chose an action (the rule's name if unknown)."""
    try:
        return RULE_TEXT[Rule(rule)]
    except ValueError:
        return rule


@dataclass(frozen=True, slots=True)
class Decision:
    """The action a planning cycle chose and why."""

    action: F64  # (7,) joint change to execute from the measured configuration
    child: int  # root child it leads to, or -1 ("stay": no usable child)
    rule: Rule
    is_zero: bool  # a zero action is chosen (never with F1 on; "hold" executes no motion)


def is_zero_action(action: F64, eps: float) -> bool:
    """Whether a joint change (7,) is "stay still": every joint moves by at most ``eps``."""
    return bool(np.max(np.abs(action)) <= eps)


def exploration(c: float, parent_visits: int, visits: int) -> float:
    """UCB1's exploration term ``c * sqrt(ln N_parent / N_child)``; infinite for an unvisited
    child (it is tried first), and 0 while the parent has at most one visit (ln 1 = 0)."""
    if visits <= 0:
        return math.inf
    log_n = math.log(parent_visits) if parent_visits > 1 else 0.0
    return c * math.sqrt(log_n / visits)


def make_selector(tree: Tree, c: float, max_backup: bool) -> Callable[[int], int]:
    """UCB1 selection over ``tree``: a function from a node with children to the child a
    simulation descends to, the first unvisited child, else the one of highest
    ``Q + exploration`` (ties to the lower id).

    The planner calls it once per level of every simulation, so it binds the tree's lists
    once and writes the term of :func:`exploration` out rather than calling it per child.
    Build a new one when the tree object, ``c`` or ``max_backup`` change.
    """
    visits, max_value, value_sum = tree.visits, tree.max_value, tree.value_sum
    first_child, num_children = tree.first_child, tree.num_children
    log, sqrt, neg_inf = math.log, math.sqrt, -math.inf

    def select(node: int) -> int:
        nv = visits[node]
        log_n = log(nv) if nv > 1 else 0.0
        best, best_u = -1, neg_inf
        fc = first_child[node]
        for j in range(fc, fc + num_children[node]):
            vj = visits[j]
            if vj == 0:
                return j
            qj = max_value[j] if max_backup else value_sum[j] / vj
            u = qj + c * sqrt(log_n / vj)
            if u > best_u:
                best_u, best = u, j
        return best

    return select


@dataclass(frozen=True, slots=True)
class RootTable:
    """The root's children as the final choice sees them."""

    children: list[int]
    q: list[float]  # NaN for unvisited children
    visits: list[int]
    explore: list[float]  # :func:`exploration` of each child
    zero: list[bool]  # which children are the zero action

    @property
    def total(self) -> list[float]:
        """``Q + exploration``: the UCB value of each child."""
        return [q + e for q, e in zip(self.q, self.explore)]


def root_table(tree: Tree, *, c: float, max_backup: bool, zero_eps: float) -> RootTable:
    """Q, visits, exploration terms and zero-action flags of the root's children."""
    kids = list(tree.children(tree.root))
    n_root = tree.visits[tree.root]
    visits = [tree.visits[j] for j in kids]
    zero = (np.abs(tree.action[kids]).max(axis=1) <= zero_eps).tolist() if kids else []
    return RootTable(children=kids,
                     q=[tree.q_value(j, max_backup=max_backup) for j in kids],
                     visits=visits, explore=[exploration(c, n_root, v) for v in visits],
                     zero=zero)


def choose_child(tree: Tree, table: RootTable, *, f1_max_q: bool, hold_when_no_gain: bool,
                 max_backup: bool) -> tuple[int, Rule]:
    """The root child to execute and the rule that picked it; -1 when none is executed.

    F1 on: the visited moving child of max Q (ties: more visits, then the lower id); with
    ``hold_when_no_gain``, hold instead when its Q does not beat the root's own score. F1
    off: the most-visited child, the zero action allowed.
    """
    chosen = -1
    if f1_max_q:
        best: tuple[float, int, int] | None = None
        for j, q, v, z in zip(table.children, table.q, table.visits, table.zero):
            if z or v == 0:
                continue
            key = (q, v, -j)
            if best is None or key > best:
                best, chosen = key, j
        # No moving child improves on where the arm already is: hold still this action and
        # draw fresh candidates next cycle, rather than be forced (zero action filtered)
        # off a reached goal or into a worse state.
        if (chosen >= 0 and hold_when_no_gain
                and tree.q_value(chosen, max_backup=max_backup) <= tree.score[tree.root]):
            return -1, Rule.HOLD
        return (chosen, Rule.MAX_Q) if chosen >= 0 else (-1, Rule.STAY)
    best_v = 0
    for j, v in zip(table.children, table.visits):
        if v > best_v:
            best_v, chosen = v, j
    return (chosen, Rule.MOST_VISITED) if chosen >= 0 else (-1, Rule.STAY)
