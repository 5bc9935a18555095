"""The debugger's tables as Markdown, from events alone: why the last action was chosen, and
how each E3 step went. Plain words and ASCII marks only: no glyph a font may lack."""

from __future__ import annotations

from collections.abc import Sequence

from alp3d_core.e3.protocol import STEPS, is_memory_step, step_goal_text
from alp3d_core.events import ActionChosen, StepEnded
from alp3d_core.planning import TreeSnapshot, rule_text
from alp3d_viz.plates import blocked_note
from alp3d_viz.session import SessionStatus

__all__ = ["rule_text", "status_text", "steps_markdown", "stop_reason", "why_markdown"]


def why_markdown(choice: ActionChosen) -> str:
    """The root's children with Q, visits, exploration and total, the winner marked; on
    E3-O each child's own score instead of the exploration term (total = Q + exploration),
    which children an obstacle blocks, and a sentence when it blocked the best one."""
    e3o = len(choice.blocked) == len(choice.children) > 0
    rows = (["| child | Q | visits | total | own score | |", "|---|---|---|---|---|---|"] if e3o
            else ["| child | Q | visits | explore | total | |", "|---|---|---|---|---|---|"])
    for k, node in enumerate(choice.children):
        mark = "**chosen**" if node == choice.chosen else ""
        if choice.zero and choice.zero[k]:
            mark += " (zero action)"
        if e3o:
            if choice.blocked[k]:
                mark += f" BLOCKED (free: {choice.free_score[k]:.4f})"
            rows.append(f"| {node} | {choice.q[k]:.5f} | {choice.visits[k]} | "
                        f"{choice.total[k]:.5f} | {choice.immediate[k]:.5f} | {mark} |")
        else:
            rows.append(f"| {node} | {choice.q[k]:.5f} | {choice.visits[k]} | "
                        f"{choice.explore[k]:.5f} | {choice.total[k]:.5f} | {mark} |")
    note = blocked_note(choice) if e3o else ""
    return (f"**Cycle {choice.cycle}**: rule: {rule_text(choice.rule)}"
            + (f"\n\n{note}" if note else "") + "\n\n" + "\n".join(rows))


def steps_markdown(steps: Sequence[StepEnded], plates: Sequence[int] | None = None) -> str:
    """One row per finished E3 step: goal, memory, success, distances, actions; on E3-O
    (``plates``: the steps that have a plate) whether a plate blocks it and the contacts."""
    head = "| step | goal | memory | success | final (cm) | min (cm) | actions |"
    if plates is not None:
        head += " plate | contacts |"
    rows = [head, "|---" * (head.count("|") - 1) + "|"]
    for s in steps:
        extra = "" if plates is None else (
            f" {'yes' if s.step in plates else ''} | {s.contacts or ''} |")
        rows.append(f"| {s.step} | {step_goal_text(s.step)} | "
                    f"{'yes' if is_memory_step(s.step) else ''} | "
                    f"{'yes' if s.success else 'FAILED'} | {s.final_distance_m * 100:.1f} | "
                    f"{s.min_distance_m * 100:.1f} | {s.actions} |{extra}")
    return "\n".join(rows)


def status_text(st: SessionStatus, snap: TreeSnapshot | None) -> str:
    """The status line: what runs now, and counters that say what they count."""
    n = len(STEPS)
    if st.planning and st.running:
        total = f" / {st.budget}" if st.budget else ""
        state = (f"**planning cycle {st.cycles + 1}**: {st.cycle_simulations}{total} "
                 "simulations (Stop interrupts it)")
    elif st.running:
        state = "**playing**" if st.playing else "**running**"
    elif st.finished:
        state = "**episode finished**: press Play or Step for the next"
    else:
        state = f"**paused** ({st.paused_reason or 'paused'})"
    if st.step == 0:
        where = "before step 1"
    else:
        done = st.finished or st.last_point == "step"
        where = f"step {st.step} of {n} {'done' if done else 'running'}"
    if st.position:
        where += f" · {st.position}"
    tree = ""
    if snap is not None:
        alive = snap.alive
        old = alive & (snap.created_cycle < snap.cycle)
        old[snap.root] = False  # the root is where the arm is, not a kept prediction
        kept = int(old.sum())
        n_alive = int(alive.sum())
        tree = (f", {n_alive:,} node{'' if n_alive == 1 else 's'} alive, {kept:,} kept from "
                "earlier cycles")
        if 0 < st.node_cap <= snap.size:
            tree += (f" · **tree-size cap reached** ({snap.size:,} nodes this episode, cap "
                     f"{st.node_cap:,}): simulations go on, the tree no longer grows")
    sims = f"{st.cycle_simulations} simulation{'' if st.cycle_simulations == 1 else 's'}"
    if st.planning and not st.running:  # paused inside a cycle: the one under way
        of = f" of {st.budget}" if st.budget else ""
        cycle = f"in cycle {st.cycles + 1}, {sims}{of} so far{tree}"
    elif st.cycles:  # while a cycle runs, the state above gives its count
        cycle = f"cycle {st.cycles} done{'' if st.planning else ', ' + sims}{tree}"
    else:
        cycle = "no planning cycle yet"
    hint = ""
    if not st.running and st.cycles <= 1 and not st.finished:
        hint = "\n\nPress **Play**, or a **Step** button, to go on; click a node to inspect it."
    return (f"{state} · {st.variant} seed {st.seed} episode {st.episode} · {where} · "
            f"{cycle}{hint}")


def stop_reason(st: SessionStatus) -> str:
    """Why the session is paused after Stop: where the running cycle was interrupted."""
    if not st.planning:
        return f"stopped after {st.last_point}"
    of = f" of {st.budget}" if st.budget else ""
    return f"stopped in cycle {st.cycles + 1} after {st.cycle_simulations}{of} simulations"
