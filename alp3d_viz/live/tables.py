"""The debugger's tables as Markdown, from events alone: why the last action was chosen, and
how each E3 step went. Plain words and ASCII marks only: no glyph a font may lack."""

from __future__ import annotations

from collections.abc import Sequence

from alp3d_core.e3.protocol import is_memory_step, step_goal_text
from alp3d_core.events import ActionChosen, StepEnded
from alp3d_core.planning import RULE_TEXT, Rule

__all__ = ["rule_text", "steps_markdown", "why_markdown"]


def rule_text(rule: str) -> str:
    """A person's words for the rule that chose an action."""
    try:
        return RULE_TEXT[Rule(rule)]
    except ValueError:
        return rule


def why_markdown(choice: ActionChosen) -> str:
    """The root's children with Q, visits, exploration and total, the winner marked."""
    rows = ["| child | Q | visits | explore | total | |", "|---|---|---|---|---|---|"]
    for k, node in enumerate(choice.children):
        mark = "**chosen**" if node == choice.chosen else ""
        if choice.zero and choice.zero[k]:
            mark += " (zero action)"
        rows.append(f"| {node} | {choice.q[k]:.5f} | {choice.visits[k]} | "
                    f"{choice.explore[k]:.5f} | {choice.total[k]:.5f} | {mark} |")
    return f"**Cycle {choice.cycle}**: rule: {rule_text(choice.rule)}\n\n" + "\n".join(rows)


def steps_markdown(steps: Sequence[StepEnded]) -> str:
    """One row per finished E3 step: goal, memory, success, distances, actions."""
    rows = ["| step | goal | memory | success | final (cm) | min (cm) | actions |",
            "|---|---|---|---|---|---|---|"]
    for s in steps:
        rows.append(f"| {s.step} | {step_goal_text(s.step)} | "
                    f"{'yes' if is_memory_step(s.step) else ''} | "
                    f"{'yes' if s.success else 'FAILED'} | {s.final_distance_m * 100:.1f} | "
                    f"{s.min_distance_m * 100:.1f} | {s.actions} |")
    return "\n".join(rows)
