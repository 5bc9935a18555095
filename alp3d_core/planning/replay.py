"""Rebuild planner views from an event stream alone.

:class:`TreeRebuilder` replays NodeExpanded, NodeEvaluated, Backups, StatsReset and RootAdvanced
events into a :class:`~alp3d_core.planning.tree.Tree`, so that a recording (or any sink) can
show the same tree snapshots the live planner had, without touching the planner.
"""

from __future__ import annotations

import json

from alp3d_core.events import (
    Backups,
    BaseSink,
    EpisodeStarted,
    Event,
    NodeEvaluated,
    NodeExpanded,
    PlanningStarted,
    RootAdvanced,
    StatsReset,
)
from alp3d_core.planning.tree import NO_PARENT, Tree, TreeSnapshot

__all__ = ["TreeRebuilder", "split_backups"]


def split_backups(event: Backups) -> list[Backups]:
    """One Backups event per simulation of ``event``, in order (to step through a recorded
    cycle simulation by simulation)."""
    return [Backups(cycle=event.cycle, first_simulation=event.first_simulation + k,
                    paths=(path,), values=(value,))
            for k, (path, value) in enumerate(zip(event.paths, event.values))]


class TreeRebuilder(BaseSink):
    """An event sink that maintains the search tree the events describe, through the same
    tree rules the planner uses (:meth:`Tree.backup`, :meth:`Tree.reset_stats`,
    :meth:`Tree.reroot`)."""

    def __init__(self) -> None:
        self.tree = Tree()
        self.cycle = 0
        self.max_backup = True
        self.nodes_expanded = 0

    def handle(self, event: Event) -> None:
        """Apply one event."""
        t = self.tree
        if isinstance(event, EpisodeStarted):
            cfg = json.loads(event.config_json).get("agent", {})
            self.max_backup = bool(cfg.get("mcts", {}).get("f3_max_backup", True))
            self.tree, self.cycle, self.nodes_expanded = Tree(), 0, 0
        elif isinstance(event, NodeExpanded):
            if event.parent == NO_PARENT:
                self.tree = t = Tree()
            t.append_node(event.node, event.parent, event.depth, event.cycle, event.q,
                          event.action, event.c2w, event.tcp, 0.0)
            if event.parent == NO_PARENT:
                t.root = event.node
            self.nodes_expanded += 1
        elif isinstance(event, NodeEvaluated):
            if event.node < len(t):
                t.score[event.node] = event.score
                t.blocked[event.node] = event.blocked
                if event.blocked:
                    t.free_score[event.node] = event.free_score
        elif isinstance(event, Backups):
            for path, value in zip(event.paths, event.values):
                t.backup(path, value)
        elif isinstance(event, StatsReset):
            t.reset_stats(event.nodes)
        elif isinstance(event, RootAdvanced):
            t.reroot(event.new_root, event.q, event.c2w, event.tcp,
                     reset_depths=event.depths_reset, clear_children=event.children_cleared)
        elif isinstance(event, PlanningStarted):
            self.cycle = event.cycle

    def snapshot(self) -> TreeSnapshot | None:
        """The tree as it stands, or None before the first node."""
        if not len(self.tree):
            return None
        return self.tree.snapshot(self.cycle, max_backup=self.max_backup)
