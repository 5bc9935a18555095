"""Rebuild planner views from an event stream alone.

:class:`TreeRebuilder` replays NodeExpanded, NodeEvaluated, Backups, StatsReset and RootAdvanced
events into a :class:`~alp3d_core.tree.Tree`, so that a recording (or any sink) can show the
same tree snapshots the live planner had, without touching the planner.
"""

from __future__ import annotations

import json
import math

from alp3d_core.events import (
    Backups,
    EpisodeStarted,
    Event,
    NodeEvaluated,
    NodeExpanded,
    PlanningStarted,
    RootAdvanced,
    StatsReset,
)
from alp3d_core.tree import NO_PARENT, Tree, TreeSnapshot

__all__ = ["TreeRebuilder", "split_backups"]


def split_backups(event: Backups) -> list[Backups]:
    """One Backups event per simulation of ``event``, in order (to step through a recorded
    cycle simulation by simulation)."""
    return [Backups(cycle=event.cycle, first_simulation=event.first_simulation + k,
                    paths=(path,), values=(value,))
            for k, (path, value) in enumerate(zip(event.paths, event.values))]


class TreeRebuilder:
    """An event sink that maintains the search tree the events describe."""

    wants_frames = False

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
        elif isinstance(event, Backups):
            visits, value_sum, max_value = t.visits, t.value_sum, t.max_value
            for path, value in zip(event.paths, event.values):
                for i in path:
                    visits[i] += 1
                    value_sum[i] += value
                    max_value[i] = max(max_value[i], value)
        elif isinstance(event, StatsReset):
            for i in event.nodes:
                t.visits[i], t.value_sum[i], t.max_value[i] = 0, 0.0, -math.inf
        elif isinstance(event, RootAdvanced):
            t.root = event.new_root
            if event.children_cleared:
                t.first_child[t.root], t.num_children[t.root] = -1, 0
            t.q[t.root], t.c2w[t.root], t.tcp[t.root] = event.q, event.c2w, event.tcp
            if event.depths_reset:
                base = t.depth[t.root]
                for i in t.subtree(t.root):
                    t.depth[i] -= base
        elif isinstance(event, PlanningStarted):
            self.cycle = event.cycle

    def snapshot(self) -> TreeSnapshot | None:
        """The tree as it stands, or None before the first node."""
        if not len(self.tree):
            return None
        return self.tree.snapshot(self.cycle, max_backup=self.max_backup)
