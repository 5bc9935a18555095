"""What the page reads out besides the 3D scene: the status line and its progress bar, the
Why and E3 tabs, the camera images and, for a recording, the position slider. Each is sent
only when it changed."""

from __future__ import annotations

from typing import Any

import viser

from alp3d_core.planning import TreeSnapshot
from alp3d_viz.figures import success_chart
from alp3d_viz.live.panels import RunTab
from alp3d_viz.live.tables import status_text, steps_markdown, why_markdown
from alp3d_viz.live.view_state import ViewState
from alp3d_viz.session import Session

__all__ = ["Readouts"]


class Readouts:
    """Text and images that follow the session."""

    def __init__(self, *, status_md: viser.GuiMarkdownHandle,
                 progress: Any, why_md: viser.GuiMarkdownHandle,
                 steps_md: viser.GuiMarkdownHandle, chart_img: viser.GuiImageHandle,
                 run_tab: RunTab, view: ViewState) -> None:
        self.status_md, self.progress = status_md, progress
        self.why_md, self.steps_md, self.chart_img = why_md, steps_md, chart_img
        self.run_tab, self.view = run_tab, view
        self._chart_rows: dict[str, list[float]] = {}
        self._shown_frames: dict[str, Any] = {}

    def status(self, session: Session, snap: TreeSnapshot | None) -> None:
        """The status line, the progress bar of a running cycle, and the slider's position."""
        st = session.status()
        self.status_md.content = status_text(st, snap)
        show = st.planning and st.running and st.budget > 0
        self.progress.visible = show
        if show:
            self.progress.value = min(  # type: ignore[misc]
                100.0, 100.0 * st.cycle_simulations / st.budget)
        self.run_tab.follow(session)

    def tables(self, ep: Any) -> None:
        """The Why and E3 tabs."""
        if ep.last_choice is not None:
            self.why_md.content = why_markdown(ep.last_choice)
        plates = [int(o[8]) for o in ep.obstacles] if ep.obstacles else None
        self.steps_md.content = steps_markdown(ep.steps, plates)
        table = self.view.step_success_table()
        if table and table != self._chart_rows:
            self._chart_rows = table
            self.chart_img.image = success_chart(table)

    def cameras(self, frames: dict[str, Any]) -> None:
        """A camera image, only when a new frame arrived."""
        for name, img in (("wrist", self.run_tab.wrist_img),
                          ("workspace", self.run_tab.workspace_img)):
            f = frames.get(name)
            if f is not None and f.rgb is not None and f is not self._shown_frames.get(name):
                self._shown_frames[name] = f
                img.image = f.rgb
