"""The debugger's control tabs, each built by one function that returns its handles."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import viser

from alp3d_core.config import (
    MAX_BRANCHING,
    MAX_BUDGET_SIMS,
    MAX_C,
    MAX_DEPTH,
    SCORERS,
    VARIANTS,
    WORLD_MODELS,
    AgentConfig,
    check_run,
)
from alp3d_core.errors import Alp3dError
from alp3d_viz.live.failures import failure_label
from alp3d_viz.live.view_state import BREAKPOINTS
from alp3d_viz.session import GRANULARITIES, Rewindable, Session

__all__ = ["PlannerTab", "RunTab", "build_failures_tab", "build_planner_tab", "build_run_tab",
           "whole"]


def whole(value: object) -> Any:
    """A GUI number as an int when it is whole; anything else is passed on as it is, for
    the config's validation to refuse by name (NaN, 2.5, 1e12)."""
    if isinstance(value, float) and value.is_integer():
        return int(value)
    return value


_STEP_LABELS = {"simulation": "Step one simulation", "cycle": "Step one planning cycle",
                "action": "Step one physical action", "step": "Step one E3 step",
                "episode": "Step one episode"}


@dataclass
class RunTab:
    """The Run tab: play, pause, step at every granularity, speed, restart, the cameras."""

    steps: dict[str, viser.GuiButtonHandle]
    stop: viser.GuiButtonHandle
    frame: viser.GuiButtonHandle
    speed: viser.GuiSliderHandle[float]
    workspace_img: viser.GuiImageHandle
    wrist_img: viser.GuiImageHandle
    scrub: viser.GuiSliderHandle[int] | None = None  # a recording's position, in events
    followed: int = -1  # the session's position the scrub bar was last moved to

    def follow(self, session: Session) -> None:
        """Move the scrub bar to where the session is, once each time the session moves
        (without seeking again). Only then: a position the user has just entered, whose seek
        has not run yet, differs from the session's, and writing the session's over it would
        lose the entry (the draw loop runs beside the GUI's callbacks)."""
        if self.scrub is not None and isinstance(session, Rewindable):
            position = session.position
            if position != self.followed:
                self.followed = position
                if int(self.scrub.value) != position:
                    self.scrub.value = position  # type: ignore[misc]


def build_run_tab(gui: Any, session: Session, speed_now: float) -> RunTab:
    """The Run tab's widgets, wired to ``session`` (call inside the tab's context); the
    speed slider starts at ``speed_now`` (actions per second)."""
    row = gui.add_button_group("", ["Play", "Pause"])

    @row.on_click
    def _(e: Any) -> None:
        (session.play if e.target.value == "Play" else session.pause)()

    stop = gui.add_button("Stop (interrupt a running cycle)", color="red")
    steps = {}
    for granularity in GRANULARITIES:
        btn = gui.add_button(_STEP_LABELS[granularity])
        btn.on_click(lambda _e, g=granularity: session.step(g))
        steps[granularity] = btn
    frame = gui.add_button("Frame the tree")
    speed = gui.add_slider("Actions / s (0 = max)", 0.0, 20.0, 0.5, speed_now)

    @speed.on_update
    def _(_e: Any) -> None:
        session.set_speed(float(speed.value))

    restart = gui.add_button("Restart episode")
    restart.on_click(lambda _e: session.restart())
    scrub = None
    if isinstance(session, Rewindable):  # recordings can go backwards, and jump
        back = gui.add_button_group("Back one", ["cycle", "action", "step"])
        back.on_click(lambda e: session.step_back(e.target.value))
        scrub = gui.add_slider("Position (events; ticks: E3 steps)", 0, max(1, session.length),
                               1, session.position, marks=session.marks() or None)

        @scrub.on_update
        def _(_e: Any) -> None:
            wanted = whole(scrub.value)  # a raw message may send anything: only a position
            if not (isinstance(wanted, int) and 0 <= wanted <= session.length):
                scrub.value = session.position  # refused: the bar shows where the session is
            elif wanted != session.position:
                session.seek(wanted)
    blank = np.zeros((120, 160, 3), np.uint8)
    return RunTab(steps=steps, stop=stop, frame=frame, speed=speed,
                  workspace_img=gui.add_image(blank, label="workspace camera"),
                  wrist_img=gui.add_image(blank, label="wrist camera (anchor)"), scrub=scrub)


@dataclass
class PlannerTab:
    """The Planner tab: variant, planner settings, F1-F4, scorer, world model, seed, episode."""

    variant: viser.GuiDropdownHandle[str]
    depth: viser.GuiNumberHandle[int]
    branching: viser.GuiNumberHandle[int]
    c: viser.GuiNumberHandle[float]
    budget: viser.GuiNumberHandle[int]
    fixes: list[viser.GuiCheckboxHandle]
    scorer: viser.GuiDropdownHandle[str]
    world_model: viser.GuiDropdownHandle[str]
    seed: viser.GuiNumberHandle[int]
    episode: viser.GuiNumberHandle[int]
    message: viser.GuiMarkdownHandle

    def values(self, base: AgentConfig) -> tuple[AgentConfig, int, int]:
        """(settings, seed, episode) from the tab, checked by the core's validation; an
        :class:`~alp3d_core.errors.Alp3dError` names the first value that is not allowed."""
        try:
            config = self.config(base)
        except (TypeError, ValueError, OverflowError) as exc:
            if isinstance(exc, Alp3dError):
                raise
            raise Alp3dError(f"a planner field holds a value that is not a number: {exc}") \
                from None
        seed, episode = check_run(whole(self.seed.value), whole(self.episode.value))
        return config, seed, episode

    def config(self, base: AgentConfig) -> AgentConfig:
        """``base`` with the tab's values (the configs validate them)."""
        mcts = dataclasses.replace(
            base.mcts, depth=whole(self.depth.value), branching=whole(self.branching.value),
            c=float(self.c.value), budget_sims=whole(self.budget.value),
            f1_max_q=self.fixes[0].value, f2_reset_depths=self.fixes[1].value,
            f3_max_backup=self.fixes[2].value, f4_small_c=self.fixes[3].value)
        return dataclasses.replace(base, variant=self.variant.value, mcts=mcts,
                                   scorer=self.scorer.value, world_model=self.world_model.value)


def build_planner_tab(gui: Any, session: Session, on_apply: Callable[[], None]) -> PlannerTab:
    """The Planner tab's widgets, initialised from ``session`` (call inside the tab)."""
    cfg = session.config
    fields = dict(
        variant=gui.add_dropdown("variant", list(VARIANTS), initial_value=cfg.variant),
        # The page's limits are the core's (a raw message past them is refused by it).
        depth=gui.add_number("D (depth)", cfg.mcts.depth, min=1, max=MAX_DEPTH, step=1),
        branching=gui.add_number("B (branching)", cfg.mcts.branching, min=1,
                                 max=MAX_BRANCHING, step=1),
        c=gui.add_number("c (UCB, with F4)", cfg.mcts.c, min=0.0, max=MAX_C, step=0.005),
        budget=gui.add_number("budget (simulations)", cfg.mcts.budget_sims, min=1,
                              max=MAX_BUDGET_SIMS, step=1),
        fixes=[gui.add_checkbox(label, value) for label, value in (
            ("F1 max-Q choice, no zero action", cfg.mcts.f1_max_q),
            ("F2 reset depths on re-root", cfg.mcts.f2_reset_depths),
            ("F3 max backup", cfg.mcts.f3_max_backup),
            ("F4 c = 0.02 (off: sqrt 2)", cfg.mcts.f4_small_c))],
        scorer=gui.add_dropdown("scorer", list(SCORERS), initial_value=cfg.scorer),
        world_model=gui.add_dropdown("world model", list(WORLD_MODELS),
                                     initial_value=cfg.world_model),
        seed=gui.add_number("seed", session.seed, min=0, step=1),
        episode=gui.add_number("episode", session.episode, min=0, step=1))
    apply = gui.add_button("Apply (next planning cycle)")
    apply.on_click(lambda _e: on_apply())
    return PlannerTab(**fields, message=gui.add_markdown(""))


def build_failures_tab(gui: Any, breakpoints: dict[str, bool], failures: list[dict[str, Any]],
                       replay: Callable[[int], None]) -> dict[str, viser.GuiCheckboxHandle]:
    """Breakpoint switches (they set ``breakpoints``), and the failed steps of a results file
    with a button that replays the chosen one. Returns the switches."""
    boxes = {}
    for key, text in BREAKPOINTS.items():
        box = gui.add_checkbox(f"pause when {text}", False)
        box.on_update(lambda _e, k=key, b=box: breakpoints.__setitem__(k, bool(b.value)))
        boxes[key] = box
    if failures:
        labels = [failure_label(i, f) for i, f in enumerate(failures)]
        chosen = gui.add_dropdown("failed step", labels, initial_value=labels[0])
        button = gui.add_button("Replay it (pauses at the start of the step)")
        button.on_click(lambda _e: replay(labels.index(chosen.value)))
    else:
        gui.add_markdown("Start with `alp3d live --results r.json` (from `alp3d e3 "
                         "--out r.json`) to browse its failed steps here.")
    return boxes
