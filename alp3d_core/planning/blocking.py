"""E3-O in the tree: what an obstacle does to the children the planner creates and scores.

A child whose motion the collision check blocks scores 0, keeps the scorer's own score as
its ``free_score`` (for the debugger), and is never expanded (the arm cannot get there).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from alp3d_core.planning.tree import Tree
from alp3d_core.robot.obstacles import CollisionChecker

__all__ = ["block_kept", "block_new", "choice_columns", "remember_free"]


def block_new(collision: CollisionChecker | None, q: NDArray[np.float64],
              qs: NDArray[np.float64], scores: list[float]
              ) -> tuple[list[float], list[bool] | None, list[float] | None]:
    """(scores with blocked children at 0, which are blocked, the scorer's own scores) of the
    candidate configurations ``qs`` reached from ``q``; (scores, None, None) without a check."""
    if collision is None:
        return scores, None, None
    blocked = collision.blocked(q, qs)
    return _zeroed(blocked, scores), blocked, scores


def remember_free(tree: Tree, nodes: list[int] | range, blocked: list[bool] | None,
                  free: list[float] | None) -> None:
    """Keep the scorer's own score of every blocked node among ``nodes`` (none unchecked)."""
    if blocked is None or free is None:
        return
    for n, b, v in zip(nodes, blocked, free):
        if b:
            tree.free_score[n] = v


def block_kept(tree: Tree, nodes: list[int], scores: list[float], on: bool
               ) -> tuple[list[float], list[bool] | None, list[float] | None]:
    """Re-scored kept ``nodes``: (scores with the blocked ones at 0, which are blocked, the
    scorer's own scores); (scores, None, None) when ``on`` is False."""
    if not on:
        return scores, None, None
    blocked = [tree.blocked[n] for n in nodes]
    remember_free(tree, nodes, blocked, scores)
    return _zeroed(blocked, scores), blocked, scores


def _zeroed(blocked: list[bool], scores: list[float]) -> list[float]:
    return [0.0 if b else v for b, v in zip(blocked, scores)]


def choice_columns(tree: Tree, children: list[int], on: bool
                   ) -> tuple[tuple[float, ...], tuple[bool, ...], tuple[float, ...]]:
    """ActionChosen's E3-O columns: each root child's own score, whether it is blocked, and
    what it would score without the obstacle (all empty when ``on`` is False)."""
    if not on:
        return (), (), ()
    return (tuple(float(tree.score[j]) for j in children),
            tuple(bool(tree.blocked[j]) for j in children),
            tuple(float(tree.free_score.get(j, math.nan)) for j in children))
