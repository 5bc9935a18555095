"""Planning: the search tree, the selection rules, the MCTS engine with the paper's four
fixes, candidate samplers, the agents built on them, and the replayer that rebuilds a tree
from events. It knows nothing of E3: goals come in, decisions go out."""

from alp3d_core.planning.agents import (
    Agent,
    CEMAgent,
    GreedyAgent,
    MCTSAgent,
)
from alp3d_core.planning.mcts import MCTSPlanner
from alp3d_core.planning.replay import TreeRebuilder, split_backups
from alp3d_core.planning.samplers import CandidateSampler, make_sampler
from alp3d_core.planning.selection import (
    RULE_TEXT,
    Decision,
    Rule,
    exploration,
    is_zero_action,
    rule_text,
)
from alp3d_core.planning.tree import NO_PARENT, Tree, TreeSnapshot

__all__ = ["NO_PARENT", "RULE_TEXT", "Agent", "CEMAgent", "CandidateSampler", "Decision",
           "GreedyAgent", "MCTSAgent", "MCTSPlanner", "Rule", "Tree", "TreeRebuilder",
           "TreeSnapshot", "exploration", "is_zero_action", "make_sampler",
           "rule_text", "split_backups"]
