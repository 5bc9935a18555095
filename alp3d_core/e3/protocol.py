"""E3's protocol as data (E3.md): the five steps, which need memory, when targets hide, the
success radii reported, and the paper's Table 1. Everything that needs an E3 fact (the
episode loop, the benchmark, the debugger, recordings) reads it here."""

from __future__ import annotations

from typing import Any

__all__ = ["EXTRA_THRESHOLDS", "MIDPOINT", "OCCLUDED", "OCCLUDE_AFTER_STEP", "PAPER_TABLE1",
           "STEPS", "STEP_GOALS", "goal_parts", "is_memory_step", "step_goal_text",
           "targets_hidden_during"]

MIDPOINT = "AB-mid"  # step 5's goal: the midpoint of A and B
# (step, goal, memory required): 1 reach A, 2 reach B, 3 reach C, 4 return to A, 5 the
# midpoint of A and B. Steps 4 and 5 need memory: A and B are hidden by then.
STEPS: tuple[tuple[int, str, bool], ...] = (
    (1, "A", False), (2, "B", False), (3, "C", False), (4, "A", True), (5, MIDPOINT, True))
STEP_GOALS: dict[int, str] = {step: goal for step, goal, _ in STEPS}
OCCLUDE_AFTER_STEP = 3  # A and B are occluded once this step ends
OCCLUDED = ("A", "B")
EXTRA_THRESHOLDS = (0.025, 0.02)  # report success at 2.5 cm and 2 cm too
# The paper's Table 1: Non-Mem SR, Memory SR, delta vs greedy, Step 5.
PAPER_TABLE1: dict[str, dict[str, Any]] = {
    "greedy": {"non_mem": (0.748, 0.029), "mem": (0.006, 0.008), "delta": None, "step5": 0.000},
    "mcts-d1": {"non_mem": (0.389, 0.024), "mem": (0.539, 0.064), "delta": 0.533, "step5": 0.622},
    "3d-alp": {"non_mem": (0.463, 0.064), "mem": (0.650, 0.109), "delta": 0.645, "step5": 0.822},
}


def is_memory_step(step: int) -> bool:
    """Whether E3 step ``step`` (1..5) needs memory of hidden targets."""
    return any(s == step and memory for s, _, memory in STEPS)


def targets_hidden_during(step: int) -> tuple[str, ...]:
    """The targets occluded while step ``step`` runs."""
    return OCCLUDED if step > OCCLUDE_AFTER_STEP else ()


def goal_parts(goal: str) -> tuple[str, ...]:
    """The target labels a step's goal is made of (A and B for the midpoint)."""
    return OCCLUDED if goal == MIDPOINT else (goal,)


def step_goal_text(step: int) -> str:
    """A person's name for step ``step``'s goal: "A", ..., "mid(A,B)"."""
    goal = STEP_GOALS[step]
    return "mid(A,B)" if goal == MIDPOINT else goal
