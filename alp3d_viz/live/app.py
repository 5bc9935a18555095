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

from alp3d_core.config import AgentConfig, SceneConfig, check_run
from alp3d_core.errors import Alp3dError
from alp3d_core.planning import TreeSnapshot
from alp3d_core.robot import E3Scene, build_scene
from alp3d_viz.colors import legend_html
from alp3d_viz.framing import frame_camera, target_box
from alp3d_viz.live.access import AccessGate
from alp3d_viz.live.failures import load_failures
from alp3d_viz.live.inspector import Inspector, build_inspect_tab
from alp3d_viz.live.panels import build_failures_tab, build_planner_tab, build_run_tab
from alp3d_viz.live.readouts import Readouts
from alp3d_viz.live.tables import stop_reason
from alp3d_viz.live.tree_view import TreeOptions, TreeView
from alp3d_viz.live.view_state import ViewState
from alp3d_viz.live.world_view import WorldView
from alp3d_viz.session import PlannerSession, Session

__all__ = ["LiveApp", "check_port_free", "frame_camera", "serve"]


def check_port_free(host: str, port: int) -> None:
    """Raise a clear error if ``host:port`` cannot be bound."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        # As the server will bind: connections of a previous run left in TIME_WAIT do not
        # hold the port.
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError as exc:
            raise Alp3dError(f"port {port} on {host} is in use or not allowed ({exc.strerror}); "
                             "choose another with --port") from None


class LiveApp:
    """The live debugger: a viser server, its GUI and the drawing loop."""

    # How often the draw loop looks for progress when nothing wakes it (seconds).
    paused_tick_s = 0.12
    playing_tick_s = 0.5

    def __init__(self, config: AgentConfig, *, host: str = "127.0.0.1", port: int = 8080,
                 seed: int = 0, episode: int = 0, results: str | None = None,
                 speed: float = 1.0, start_playing: bool = True, first_cycle: bool = False,
                 detailed_robot: bool = False, session: Session | None = None,
                 token: str | None = None, scene_config: SceneConfig | None = None) -> None:
        """``session``: drive this session (e.g. a recording) instead of a live planner.
        ``token``: only clients that connect with it may change anything (see ``access``).
        ``first_cycle``: run one planning cycle, then pause (the default of ``alp3d live``),
        so the first view has a tree to look at. ``detailed_robot``: the arm's visual meshes
        (needs a GPU in the browser; the default collision meshes stay fluid without one).
        ``scene_config``: the task's scene (E3 by default, E3-O with obstacles)."""
        self.failures: list[dict[str, Any]] = []
        self.failure_configs: dict[str, AgentConfig] = {}
        if results is not None:
            self.failures, self.failure_configs = load_failures(results)
        check_port_free(host, port)
        self.scene: E3Scene = build_scene(scene_config)
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.server.gui.configure_theme(control_width="large", dark_mode=False)
        self.server.scene.set_up_direction("+z")
        # Shadows are the largest cost of a frame in software WebGL (no GPU): seconds per
        # change of the scene.
        self.server.scene.configure_default_lights(cast_shadow=False)
        if not detailed_robot:
            # The next largest is image-based lighting: sampling the environment map for every
            # pixel of the arm costs about 0.1 s a frame there. A sky light does for the plain
            # collision meshes; the visual meshes' materials want the environment.
            self.server.scene.configure_environment_map(None)
            self.server.scene.add_light_hemisphere("/lights/sky", sky_color=(255, 255, 255),
                                                   ground_color=(120, 120, 120), intensity=2.0)
        position, look_at = frame_camera(target_box(self.scene))
        self.server.initial_camera.position = position
        self.server.initial_camera.look_at = look_at
        self.access = AccessGate(self.server, token)
        self.url = self.access.url(host, self.server.get_port())
        self._wake = threading.Event()
        self.view = ViewState(on_break=self.session_pause)
        self.recorded = session is not None
        if session is None:
            session = PlannerSession(config, seed=seed, episode=episode, sinks=[self.view],
                                     scene_config=scene_config)
        else:
            session.attach(self.view, reset=self.view.reset)
        session.on_point = self._wake.set  # a stop (a step, a jump) redraws at once
        self.session: Session = session
        self._speed = min(20.0, max(0.0, speed))
        self.session.set_speed(self._speed)
        self.world = WorldView(self.server, self.scene, detailed_robot=detailed_robot)
        self.tree = TreeView(self.server, on_pick=self.select_node)
        self.options = TreeOptions()
        self._snap: TreeSnapshot | None = None
        self._episode: Any = None  # the view state's episode last drawn
        self._synced = (self.session.seed, self.session.episode)
        self._drawn = (-1, -1)
        self._stop = threading.Event()
        self._draw_lock = threading.Lock()
        self._build_gui()
        if not self.recorded:
            self.session.restart(seed=seed, episode=episode)
        if start_playing:
            self.session.play()
        elif first_cycle:
            self.session.step("cycle")
        self._thread = threading.Thread(target=self._draw_loop, name="alp3d-draw", daemon=True)
        self._thread.start()

    def _build_gui(self) -> None:
        gui = self.server.gui
        gui.add_markdown("**alp3d** · 3D-Anchored Lookahead Planning")
        self.status_md = gui.add_markdown("starting…")
        tabs = gui.add_tab_group()
        self.progress = gui.add_progress_bar(0.0, visible=False)
        with tabs.add_tab("Run"):
            self.run_tab = build_run_tab(gui, self.session, self._speed)
            self.run_tab.stop.on_click(lambda _e: self._stop_cycle())
            self.run_tab.frame.on_click(lambda e: self.frame_tree(e.client))
        with tabs.add_tab("Planner"):
            self.planner_tab = build_planner_tab(gui, self.session, self._apply_settings)
        with tabs.add_tab("Inspect"):
            self.inspect_tab = build_inspect_tab(gui)
            for h in (self.inspect_tab.min_visits, self.inspect_tab.max_depth,
                      self.inspect_tab.whole_tree):
                h.on_update(lambda _e: self._options_changed())
        self.inspector = Inspector(self.server, self.scene, self.inspect_tab, self.session,
                                   self.view)
        self.inspect_tab.find.on_click(lambda _e: self.inspector.find(
            self.inspect_tab.find_id.value, self._snap))
        with tabs.add_tab("Why"):
            self.why_md = gui.add_markdown("No choice made yet.")
        with tabs.add_tab("E3"):
            self.steps_md = gui.add_markdown("")
            self.chart_img = gui.add_image(np.full((10, 10, 3), 255, np.uint8),
                                           label="per-step success this session")
        with tabs.add_tab("Failures"):
            self.break_boxes = build_failures_tab(gui, self.view.breakpoints, self.failures,
                                                  self.replay_failure)
        self.readouts = Readouts(status_md=self.status_md, progress=self.progress,
                                 why_md=self.why_md, steps_md=self.steps_md,
                                 chart_img=self.chart_img, run_tab=self.run_tab, view=self.view)

    def _apply_settings(self) -> None:
        tab = self.planner_tab
        try:  # every value, however it arrived (a raw websocket message too), is checked
            new, seed, episode = tab.values(self.session.config)
        except Alp3dError as exc:
            tab.message.content = f"not applied: {exc}"
            return
        tab.message.content = self.session.configure(new, seed=seed, episode=episode)

    def replay_failure(self, index: int) -> None:
        """Replay a failed case exactly, paused at the start of its failing step."""
        f = self.failures[index]
        try:
            seed, episode = check_run(f.get("seed"), f.get("episode"))
        except Alp3dError as exc:
            self.planner_tab.message.content = f"not replayed: the results file's {exc}"
            return
        cfg = self.failure_configs.get(f["variant"])
        if cfg is None:
            self.planner_tab.message.content = (f"not replayed: the results file has no config "
                                                f"for {f['variant']}")
            return
        self.session.configure(cfg, seed=seed, episode=episode)
        self.session.restart(seed=seed, episode=episode, pause_at_step=int(f["step"]))

    def session_pause(self, reason: str) -> None:
        """Pause the session (a breakpoint fired)."""
        self.session.pause(reason)

    def _stop_cycle(self) -> None:
        self.session.pause(stop_reason(self.session.status()))

    def _options_changed(self) -> None:
        depth = int(self.inspect_tab.max_depth.value)
        self.options = TreeOptions(min_visits=int(self.inspect_tab.min_visits.value),
                                   whole_tree=bool(self.inspect_tab.whole_tree.value),
                                   max_depth=depth if depth > 0 else None)
        self._drawn = (-1, -1)

    def frame_tree(self, client: viser.ClientHandle | None = None) -> None:
        """Point the camera(s) at the target box and the live tree."""
        pts = target_box(self.scene)
        snap = self._snap
        if snap is not None:
            pts = np.vstack([pts, snap.tcp[snap.alive]])
        position, look_at = frame_camera(pts)
        for c in [client] if client is not None else self.server.get_clients().values():
            with c.atomic():
                c.camera.position, c.camera.look_at = position, look_at

    def select_node(self, node: int) -> None:
        """Show everything about one node of the latest snapshot."""
        if self._snap is not None:
            self.inspector.show(self._snap, node)

    @property
    def selected(self) -> int | None:
        """The node the inspector shows."""
        return self.inspector.selected

    def _draw_loop(self) -> None:
        # A few redraws a second while paused or stepping; while playing, two per second
        # are enough to follow and leave the interpreter to the planner.
        while not self._stop.is_set():
            # Wakes at once when the session reaches a pause point, else a few times a second
            # for progress.
            if self._wake.wait(self.playing_tick_s if self.session.status().playing
                               else self.paused_tick_s):
                self._wake.clear()
            if self._stop.is_set():
                return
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
                self.readouts.status(self.session, snap)
                return
            self._drawn = (serial, version)
            with self.server.atomic():
                if ep is not self._episode:
                    self._new_episode(ep)
                self.world.draw(ep, frames)
                self.readouts.cameras(frames)
                if snap is not None:
                    self._snap = snap
                    choice = ep.last_choice
                    chosen = choice.chosen if choice is not None and choice.root == snap.root \
                        else None
                    self.tree.draw(snap, self.options, chosen, self.inspector.selected)
                    self.inspector.revalidate(snap)
                    self.inspect_tab.legend.content = legend_html(*self.tree.q_range,
                                                                  title="Q (viridis)")
                self.readouts.tables(ep)
                self._sync_planner_tab()
            self.readouts.status(self.session, snap)

    def _new_episode(self, ep: Any) -> None:
        """A new (or restarted) episode: nothing of the old one stays drawn. Another episode
        key means another tree, whose node ids mean other nodes: the tree is drawn afresh and
        the selection goes. The same key (a restart, a jump in a recording) means the same
        nodes: the drawn tree is kept, so the next redraw sends only what differs, and the
        selection stays while the node exists."""
        had, old = self.inspector.selected, self._episode
        same = old is not None and old.key == ep.key
        self._episode = ep
        self._snap = None
        if not same:
            self.tree.reset()
        self.world.reset()
        if had is not None and not same:
            self.inspector.clear(f"node {had} belonged to the previous episode's tree; click "
                                 "a node of this one")

    def _sync_planner_tab(self) -> None:
        """The Planner tab's seed and episode follow the running episode."""
        now = (self.session.seed, self.session.episode)
        if now != self._synced:
            self._synced = now
            self.planner_tab.seed.value = now[0]  # type: ignore[misc]
            self.planner_tab.episode.value = now[1]  # type: ignore[misc]

    def close(self) -> None:
        """Stop drawing, planning and serving."""
        self._stop.set()
        self._wake.set()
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
