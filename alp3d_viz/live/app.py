"""The live debugger: a viser server, its GUI and the drawing loop.

Threads: the planner runs in the session's worker thread and feeds events to a
:class:`~alp3d_viz.live.view_state.ViewState`; a drawing thread reads the view state and the
session's tree snapshots a few times a second and updates the scene in one ``atomic()``
batch; GUI callbacks only send commands to the session.
"""

from __future__ import annotations

import socket
import threading
import time
from typing import Any

import numpy as np
import viser

from alp3d_core.config import AgentConfig
from alp3d_core.errors import Alp3dError
from alp3d_core.planning import TreeSnapshot
from alp3d_core.robot import E3Scene, build_scene
from alp3d_viz.colors import legend_html
from alp3d_viz.figures import success_chart
from alp3d_viz.live.failures import failure_label, load_failures
from alp3d_viz.live.inspector import Inspector, build_inspect_tab
from alp3d_viz.live.panels import build_planner_tab, build_run_tab
from alp3d_viz.live.tables import steps_markdown, why_markdown
from alp3d_viz.live.tree_view import TreeOptions, TreeView
from alp3d_viz.live.view_state import BREAKPOINTS, ViewState
from alp3d_viz.live.world_view import WorldView
from alp3d_viz.session import PlannerSession, Session

__all__ = ["LiveApp", "check_port_free", "serve"]


def check_port_free(host: str, port: int) -> None:
    """Raise a clear error if ``host:port`` cannot be bound."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, port))
        except OSError as exc:
            raise Alp3dError(f"port {port} on {host} is in use or not allowed ({exc.strerror}); "
                             "choose another with --port") from None


class LiveApp:
    """The live debugger: a viser server, its GUI and the drawing loop."""

    def __init__(self, config: AgentConfig, *, host: str = "127.0.0.1", port: int = 8080,
                 seed: int = 0, episode: int = 0, results: str | None = None,
                 speed: float = 2.0, start_playing: bool = True,
                 session: Session | None = None) -> None:
        """``session``: drive this session (e.g. a recording) instead of a live planner."""
        self.failures: list[dict[str, Any]] = []
        self.failure_configs: dict[str, AgentConfig] = {}
        if results is not None:
            self.failures, self.failure_configs = load_failures(results)
        check_port_free(host, port)
        self.scene: E3Scene = build_scene()
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.server.gui.configure_theme(control_width="large", dark_mode=False)
        self.server.scene.set_up_direction("+z")
        self.server.initial_camera.position = (1.6, -1.3, 1.1)
        self.server.initial_camera.look_at = (0.4, 0.0, 0.3)
        self.url = f"http://{host}:{self.server.get_port()}"
        self.view = ViewState(on_break=self.session_pause)
        self.recorded = session is not None
        if session is None:
            session = PlannerSession(config, seed=seed, episode=episode, sinks=[self.view])
        else:
            session.attach(self.view, reset=self.view.reset)
        self.session: Session = session
        self.session.set_speed(speed)
        self.world = WorldView(self.server, self.scene)
        self.tree = TreeView(self.server, on_pick=self.select_node)
        self.options = TreeOptions()
        self._snap: TreeSnapshot | None = None
        self._drawn = (-1, -1)
        self._chart_rows: dict[str, list[float]] = {}
        self._stop = threading.Event()
        self._draw_lock = threading.Lock()
        self._build_gui()
        if not self.recorded:
            self.session.restart(seed=seed, episode=episode)
        if start_playing:
            self.session.play()
        self._thread = threading.Thread(target=self._draw_loop, name="alp3d-draw", daemon=True)
        self._thread.start()

    # -- GUI ------------------------------------------------------------------------------------
    def _build_gui(self) -> None:
        gui = self.server.gui
        gui.add_markdown("**alp3d** · 3D-Anchored Lookahead Planning")
        self.status_md = gui.add_markdown("starting…")
        tabs = gui.add_tab_group()
        with tabs.add_tab("Run"):
            self.run_tab = build_run_tab(gui, self.session)
        with tabs.add_tab("Planner"):
            self.planner_tab = build_planner_tab(gui, self.session, self._apply_settings)
        with tabs.add_tab("Inspect"):
            self.inspect_tab = build_inspect_tab(gui)
            for h in (self.inspect_tab.min_visits, self.inspect_tab.whole_tree):
                h.on_update(lambda _e: self._options_changed())
        self.inspector = Inspector(self.server, self.scene, self.inspect_tab, self.session,
                                   self.view)
        with tabs.add_tab("Why"):
            self.why_md = gui.add_markdown("No choice made yet.")
        with tabs.add_tab("E3"):
            self.steps_md = gui.add_markdown("")
            self.chart_img = gui.add_image(np.full((10, 10, 3), 255, np.uint8),
                                           label="per-step success this session")
        with tabs.add_tab("Failures"):
            self._build_failures_tab(gui)

    def _build_failures_tab(self, gui: Any) -> None:
        self.break_boxes = {}
        for key, text in BREAKPOINTS.items():
            box = gui.add_checkbox(f"pause when {text}", False)
            box.on_update(lambda _e, k=key, b=box: self.view.breakpoints.__setitem__(
                k, bool(b.value)))
            self.break_boxes[key] = box
        if self.failures:
            labels = [failure_label(i, f) for i, f in enumerate(self.failures)]
            self.in_failure = gui.add_dropdown("failed step", labels, initial_value=labels[0])
            replay = gui.add_button("Replay it (pauses at the start of the step)")
            replay.on_click(lambda _e: self.replay_failure(labels.index(self.in_failure.value)))
        else:
            gui.add_markdown("Start with `alp3d live --results r.json` (from `alp3d e3 "
                             "--out r.json`) to browse its failed steps here.")

    # -- commands -------------------------------------------------------------------------------
    def _apply_settings(self) -> None:
        tab = self.planner_tab
        try:
            new = tab.config(self.session.config)
        except Alp3dError as exc:
            tab.message.content = f"not applied: {exc}"
            return
        self.session.configure(new, seed=int(tab.seed.value), episode=int(tab.episode.value))
        tab.message.content = "applied"

    def replay_failure(self, index: int) -> None:
        """Replay a failed case exactly, paused at the start of its failing step."""
        f = self.failures[index]
        cfg = self.failure_configs.get(f["variant"])
        if cfg is None:
            self.planner_tab.message.content = (f"not replayed: the results file has no config "
                                                f"for {f['variant']}")
            return
        self.session.configure(cfg, seed=int(f["seed"]), episode=int(f["episode"]))
        self.session.restart(seed=int(f["seed"]), episode=int(f["episode"]),
                             pause_at_step=int(f["step"]))

    def session_pause(self, reason: str) -> None:
        """Pause the session (a breakpoint fired)."""
        self.session.pause(reason)

    def _options_changed(self) -> None:
        self.options = TreeOptions(min_visits=int(self.inspect_tab.min_visits.value),
                                   whole_tree=bool(self.inspect_tab.whole_tree.value))
        self._drawn = (-1, -1)

    def select_node(self, node: int) -> None:
        """Show everything about one node of the latest snapshot."""
        if self._snap is not None:
            self.inspector.show(self._snap, node)

    @property
    def selected(self) -> int | None:
        """The node the inspector shows."""
        return self.inspector.selected

    # -- drawing --------------------------------------------------------------------------------
    def _draw_loop(self) -> None:
        # A few redraws a second while paused or stepping; while playing, two per second
        # are enough to follow and leave the interpreter to the planner.
        while not self._stop.wait(0.5 if self.session.status().playing else 0.12):
            try:
                self.redraw()
            except Exception as exc:
                self.status_md.content = f"drawing failed: {type(exc).__name__}: {exc}"

    def redraw(self, force: bool = False) -> None:
        """Redraw what changed since the last call."""
        with self._draw_lock:
            serial, snap = self.session.snapshot()
            version, ep, frames = self.view.read()
            if not force and (serial, version) == self._drawn:
                self._status(snap)
                return
            self._drawn = (serial, version)
            with self.server.atomic():
                self.world.draw(ep, frames)
                self._draw_cameras(frames)
                if snap is not None:
                    self._snap = snap
                    choice = ep.last_choice
                    chosen = choice.chosen if choice is not None and choice.root == snap.root \
                        else None
                    self.tree.draw(snap, self.options, chosen)
                    self.inspect_tab.legend.content = legend_html(*self.tree.q_range,
                                                                  title="Q (viridis)")
                self._draw_tables(ep)
            self._status(snap)

    def _draw_cameras(self, frames: dict[str, Any]) -> None:
        for name, img in (("wrist", self.run_tab.wrist_img),
                          ("workspace", self.run_tab.workspace_img)):
            f = frames.get(name)
            if f is not None and f.rgb is not None:
                img.image = f.rgb

    def _status(self, snap: TreeSnapshot | None) -> None:
        st = self.session.status()
        state = "playing" if st.playing else f"paused ({st.paused_reason or 'paused'})"
        nodes = int(snap.alive.sum()) if snap is not None else 0
        self.status_md.content = (
            f"{state} · **{st.variant}** seed {st.seed} episode {st.episode} · step {st.step}/5 "
            f"· {st.cycles} cycles, {st.simulations} simulations · tree {nodes} nodes")

    def _draw_tables(self, ep: Any) -> None:
        if ep.last_choice is not None:
            self.why_md.content = why_markdown(ep.last_choice)
        self.steps_md.content = steps_markdown(ep.steps)
        table = self.view.step_success_table()
        if table and table != self._chart_rows:
            self._chart_rows = table
            self.chart_img.image = success_chart(table)

    def close(self) -> None:
        """Stop drawing, planning and serving."""
        self._stop.set()
        self._thread.join(timeout=5)
        self.session.close()
        self.server.stop()


def serve(app: LiveApp) -> None:
    """Block until Ctrl-C."""
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    finally:
        app.close()
