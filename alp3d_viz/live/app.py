"""``alp3d live``: watch 3D-ALP plan in the browser.

Threads: the planner runs in the session's worker thread and feeds events to a
:class:`ViewState`; a drawing thread wakes a few times a second, and when the session published
a new snapshot or the view state changed, redraws inside ``server.atomic()``; viser's own
threads run the GUI callbacks, which only send commands to the session.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import socket
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import viser
from numpy.typing import NDArray

from alp3d_core.config import SCORERS, VARIANTS, WORLD_MODELS, AgentConfig, config_from_dict
from alp3d_core.errors import Alp3dError
from alp3d_core.geometry import mat_to_quat, so3_angle_deg
from alp3d_core.scene import TARGET_RGBA, E3Scene, build_scene
from alp3d_core.tree import TreeSnapshot
from alp3d_core.world_models import MuJoCoWorldModel
from alp3d_viz.colors import GOLD, legend_html
from alp3d_viz.live.robot_view import GhostRobot, LiveRobot
from alp3d_viz.live.session import PlannerSession
from alp3d_viz.live.tree_view import TreeOptions, TreeView
from alp3d_viz.live.view_state import BREAKPOINTS, ViewState

__all__ = ["LiveApp", "check_port_free"]

_GL_TO_CV = np.diag([1.0, -1.0, -1.0])  # OpenGL camera axes -> viser's OpenCV frustum axes


def check_port_free(host: str, port: int) -> None:
    """Raise a clear error if ``host:port`` cannot be bound."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, port))
        except OSError as exc:
            raise Alp3dError(f"port {port} on {host} is in use or not allowed ({exc.strerror}); "
                             "choose another with --port") from None


def _wxyz(R: NDArray[np.float64]) -> tuple[float, float, float, float]:
    q = mat_to_quat(R)
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def _fmt_vec(v: NDArray[np.float64], digits: int = 3) -> str:
    return "[" + ", ".join(f"{x:+.{digits}f}" for x in v) + "]"


def load_failures(path: str | Path) -> tuple[list[dict[str, Any]], dict[str, AgentConfig]]:
    """Failures and per-variant configs of an E3 results file (E3.md's shape)."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text())
    except FileNotFoundError:
        raise Alp3dError(f"--results {p}: no such file") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise Alp3dError(f"--results {p} is not an E3 results file (JSON): {exc}") from None
    if not isinstance(doc, dict) or doc.get("protocol") != "E3" or "failures" not in doc:
        raise Alp3dError(f"--results {p} is not an E3 results file: it needs "
                         "\"protocol\": \"E3\" and a \"failures\" list (alp3d e3 --out)")
    configs = {v: config_from_dict(AgentConfig, c)
               for v, c in doc.get("config", {}).get("variants", {}).items()}
    return list(doc["failures"]), configs


class LiveApp:
    """The live debugger: a viser server, its GUI and the drawing loop."""

    def __init__(self, config: AgentConfig, *, host: str = "127.0.0.1", port: int = 8080,
                 seed: int = 0, episode: int = 0, results: str | None = None,
                 speed: float = 2.0, start_playing: bool = True,
                 session: Any = None) -> None:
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
        self.view = ViewState(on_break=self._on_break)
        self.recorded = session is not None
        if session is None:
            session = PlannerSession(config, seed=seed, episode=episode, sinks=[self.view])
        else:
            session.attach(self.view, reset=self.view.reset)
        self.session = session
        self.session.set_speed(speed)
        self.robot = LiveRobot(self.server, self.scene)
        self.ghost = GhostRobot(self.server, self.scene)
        self.tree = TreeView(self.server, on_pick=self.select_node)
        self.options = TreeOptions()
        self.selected: int | None = None
        self._imagine = MuJoCoWorldModel(self.scene, hw=self.scene.config.wrist_hw)
        self._snap: TreeSnapshot | None = None
        self._drawn = (-1, -1)
        self._chart_rows: dict[str, list[float]] = {}
        self._stop = threading.Event()
        self._draw_lock = threading.Lock()
        self._build_static()
        self._build_gui()
        if not self.recorded:
            self.session.restart(seed=seed, episode=episode)
        if start_playing:
            self.session.play()
        self._thread = threading.Thread(target=self._draw_loop, name="alp3d-draw", daemon=True)
        self._thread.start()

    # -- static scene ---------------------------------------------------------------------------
    def _build_static(self) -> None:
        sc = self.server.scene
        sc.add_grid("/grid", width=2.0, height=2.0, cell_size=0.1, section_size=0.5,
                    position=(0.4, 0.0, 0.0005))
        lo, hi = np.array(self.scene.config.target_box_min), np.array(
            self.scene.config.target_box_max)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        edges = [(a, b) for a in range(8) for b in range(a + 1, 8)
                 if bin(a ^ b).count("1") == 1]
        sc.add_line_segments("/workspace/target_box", np.array([[corners[a], corners[b]]
                                                              for a, b in edges], np.float32),
                             (120, 120, 120), thickness=1.0, thickness_units="screen")

    # -- GUI ------------------------------------------------------------------------------------
    def _build_gui(self) -> None:
        gui = self.server.gui
        gui.add_markdown("**alp3d** · 3D-Anchored Lookahead Planning")
        self.status_md = gui.add_markdown("starting…")
        tabs = gui.add_tab_group()
        with tabs.add_tab("Run", icon=None):
            row = gui.add_button_group("", ["Play", "Pause"])

            @row.on_click
            def _(e: Any) -> None:
                (self.session.play if e.target.value == "Play" else self.session.pause)()

            self.btn_sim = gui.add_button("Step one simulation")
            self.btn_cycle = gui.add_button("Step one planning cycle")
            self.btn_action = gui.add_button("Step one physical action")
            self.btn_step = gui.add_button("Step one E3 step")
            self.btn_episode = gui.add_button("Step one episode")
            for btn, gran in ((self.btn_sim, "simulation"), (self.btn_cycle, "cycle"),
                              (self.btn_action, "action"), (self.btn_step, "step"),
                              (self.btn_episode, "episode")):
                btn.on_click(self._stepper(gran))
            self.speed = gui.add_slider("Actions / s (0 = max)", 0.0, 20.0, 0.5, 4.0)

            @self.speed.on_update
            def _(_e: Any) -> None:
                self.session.set_speed(float(self.speed.value))

            restart = gui.add_button("Restart episode")
            restart.on_click(lambda _e: self.session.restart())
            if self.recorded:
                back = gui.add_button_group("Back one", ["cycle", "action", "step"])
                back.on_click(lambda e: self.session.step_back(e.target.value))
            self.frame_img = gui.add_image(np.zeros((120, 160, 3), np.uint8),
                                           label="workspace camera")
            self.wrist_img = gui.add_image(np.zeros((120, 160, 3), np.uint8),
                                           label="wrist camera (anchor)")
        with tabs.add_tab("Planner"):
            cfg = self.session.config
            self.in_variant = gui.add_dropdown("variant", list(VARIANTS), initial_value=cfg.variant)
            self.in_depth = gui.add_number("D (depth)", cfg.mcts.depth, min=1, max=6, step=1)
            self.in_branch = gui.add_number("B (branching)", cfg.mcts.branching, min=1, max=16,
                                            step=1)
            self.in_c = gui.add_number("c (UCB, with F4)", cfg.mcts.c, min=0.0, step=0.005)
            self.in_budget = gui.add_number("budget (simulations)", cfg.mcts.budget_sims, min=1,
                                            step=1)
            self.in_f = [gui.add_checkbox(label, value) for label, value in (
                ("F1 max-Q choice, no zero action", cfg.mcts.f1_max_q),
                ("F2 reset depths on re-root", cfg.mcts.f2_reset_depths),
                ("F3 max backup", cfg.mcts.f3_max_backup),
                ("F4 c = 0.02 (off: sqrt 2)", cfg.mcts.f4_small_c))]
            self.in_scorer = gui.add_dropdown("scorer", list(SCORERS), initial_value=cfg.scorer)
            self.in_wm = gui.add_dropdown("world model", list(WORLD_MODELS),
                                          initial_value=cfg.world_model)
            self.in_seed = gui.add_number("seed", self.session.seed, min=0, step=1)
            self.in_episode = gui.add_number("episode", self.session.episode, min=0, step=1)
            apply = gui.add_button("Apply (next planning cycle)")
            apply.on_click(lambda _e: self._apply_settings())
            self.settings_md = gui.add_markdown("")
        with tabs.add_tab("Inspect"):
            self.inspect_md = gui.add_markdown("Click a node of the tree.")
            self.imagined_img = gui.add_image(np.zeros((120, 160, 3), np.uint8),
                                              label="imagined frame")
            self.nearest_img = gui.add_image(np.zeros((120, 160, 3), np.uint8),
                                             label="nearest real frame (latent lookup)",
                                             visible=False)
            self.legend = gui.add_html(legend_html(0.0, 1.0))
            self.in_min_visits = gui.add_slider("hide nodes with fewer visits than", 0, 50, 1, 0)
            self.in_whole = gui.add_checkbox("whole persistent tree (off: this cycle)", True)
            for h in (self.in_min_visits, self.in_whole):
                h.on_update(lambda _e: self._options_changed())
        with tabs.add_tab("Why"):
            self.why_md = gui.add_markdown("No choice made yet.")
        with tabs.add_tab("E3"):
            self.steps_md = gui.add_markdown("")
            self.chart_img = gui.add_image(np.full((10, 10, 3), 255, np.uint8),
                                           label="per-step success this session")
        with tabs.add_tab("Failures"):
            self.break_boxes = {}
            for key, text in BREAKPOINTS.items():
                box = gui.add_checkbox(f"pause when {text}", False)
                box.on_update(self._breaker(key, box))
                self.break_boxes[key] = box
            if self.failures:
                labels = [self._failure_label(i, f) for i, f in enumerate(self.failures)]
                self.in_failure = gui.add_dropdown("failed step", labels, initial_value=labels[0])
                replay = gui.add_button("Replay it (pauses at the start of the step)")
                replay.on_click(lambda _e: self.replay_failure(
                    labels.index(self.in_failure.value)))
            else:
                gui.add_markdown("Start with `alp3d live --results r.json` (from `alp3d e3 "
                                 "--out r.json`) to browse its failed steps here.")

    def _stepper(self, granularity: str) -> Any:
        def step(_event: Any) -> None:
            self.session.step(granularity)

        return step

    def _breaker(self, key: str, box: Any) -> Any:
        def toggle(_event: Any) -> None:
            self.view.breakpoints[key] = bool(box.value)

        return toggle

    @staticmethod
    def _failure_label(i: int, f: dict[str, Any]) -> str:
        d = f.get("final_distance_m")
        dist = f", {d * 100:.1f} cm" if isinstance(d, (int, float)) else ""
        return f"#{i} {f['variant']} seed {f['seed']} ep {f['episode']} step {f['step']}{dist}"

    # -- commands -------------------------------------------------------------------------------
    def _apply_settings(self) -> None:
        cfg = self.session.config
        try:
            mcts = dataclasses.replace(
                cfg.mcts, depth=int(self.in_depth.value), branching=int(self.in_branch.value),
                c=float(self.in_c.value), budget_sims=int(self.in_budget.value),
                f1_max_q=self.in_f[0].value, f2_reset_depths=self.in_f[1].value,
                f3_max_backup=self.in_f[2].value, f4_small_c=self.in_f[3].value)
            new = dataclasses.replace(cfg, variant=self.in_variant.value, mcts=mcts,
                                      scorer=self.in_scorer.value,
                                      world_model=self.in_wm.value)
        except Alp3dError as exc:
            self.settings_md.content = f"⚠️ {exc}"
            return
        self.session.configure(new, seed=int(self.in_seed.value),
                               episode=int(self.in_episode.value))
        self.settings_md.content = "applied"

    def replay_failure(self, index: int) -> None:
        """Replay a failed case exactly, paused at the start of its failing step."""
        f = self.failures[index]
        cfg = self.failure_configs.get(f["variant"])
        if cfg is None:
            self.settings_md.content = f"⚠️ the results file has no config for {f['variant']}"
            return
        self.session.configure(cfg, seed=int(f["seed"]), episode=int(f["episode"]))
        self.session.restart(seed=int(f["seed"]), episode=int(f["episode"]),
                             pause_at_step=int(f["step"]))

    def _on_break(self, reason: str) -> None:
        self.session.pause(reason)

    def _options_changed(self) -> None:
        self.options = TreeOptions(min_visits=int(self.in_min_visits.value),
                                   whole_tree=bool(self.in_whole.value))
        self._drawn = (-1, -1)

    # -- inspection -----------------------------------------------------------------------------
    def select_node(self, node: int) -> None:
        """Show everything about one node of the latest snapshot."""
        snap = self._snap
        if snap is None or node >= snap.size:
            return
        self.selected = node
        _, ep, _ = self.view.read()
        cfg = self.session.config
        parent = int(snap.parent[node])
        c = cfg.mcts.exploration_c
        n_parent = int(snap.visits[parent]) if parent >= 0 else 0
        n = int(snap.visits[node])
        explore = c * math.sqrt(math.log(n_parent) / n) if n > 0 and n_parent > 1 else math.inf
        q = float(snap.q_value[node])
        depth = int(snap.depth[node] - snap.depth[snap.root])
        kept = ", kept from an earlier cycle" if snap.created_cycle[node] < snap.cycle else ""
        lines = [
            f"**node {node}** (parent {parent}, depth {depth} below the root, created in cycle "
            f"{int(snap.created_cycle[node])}{kept})",
            "",
            "| | |", "|---|---|",
            f"| visits | {n} |", f"| Q | {q:.5f} |",
            f"| max value | {float(snap.max_value[node]):.5f} |",
            f"| score | {float(snap.score[node]):.5f} |",
            f"| UCB exploration | {explore:.5f} |", f"| UCB total | {q + explore:.5f} |",
            f"| action Δq (rad) | {_fmt_vec(snap.action[node])} |",
            f"| q (rad) | {_fmt_vec(snap.q[node])} |",
            f"| TCP (m) | {_fmt_vec(snap.tcp[node])} |",
        ]
        c2w = snap.c2w[node]
        lines += self._latent_lines(c2w, snap.tcp[node], ep.planning_goal, cfg.world_model)
        lines += ["", "c2w:", "```", *(" ".join(f"{x:+.4f}" for x in row) for row in c2w), "```"]
        self.inspect_md.content = "\n".join(lines)
        self.ghost.show(snap.q[node])
        frame = self.view.imagined_frame(node)
        if frame is not None and frame.rgb is not None:
            self.imagined_img.image = frame.rgb
        else:
            # Not rendered during planning (the geometric oracle has no pixels): render it now,
            # from what the agent believes (its memory, else what it perceives), never truth.
            belief = dict(ep.remembered) or dict(ep.perceived)
            self._imagine.set_belief(belief)
            img = self._imagine.render(c2w).rgb
            if img is not None:
                self.imagined_img.image = img
        self.server.scene.add_icosphere("/inspect/selected", radius=0.012, color=GOLD,
                                        position=tuple(snap.tcp[node]), opacity=0.6)

    def _latent_lines(self, c2w: np.ndarray, tcp: np.ndarray, goal: np.ndarray | None,
                      world_model: str) -> list[str]:
        """With the learned world model: the node's latent similarity to the goal (what the
        latent scorer scores) and the real wrist frame of this episode nearest to its latent
        in latent space (a lookup among the frames the model was anchored on, not a decoder),
        with how far that frame's camera was from the node's."""
        wm = self.session.latent_model()
        if wm is None:
            self.nearest_img.visible = False
            if world_model == "latent":
                return ["", "_latent: no real wrist frame yet (or none recorded), so no "
                        "reference to predict from_"]
            return []
        z = wm.predict(c2w[None])[0]
        lines = ["", "**latent space** (learned world model, from the current reference)",
                 "", "| | |", "|---|---|"]
        if goal is not None:
            sim = float(wm.goal_similarity(z[None], c2w[None], tcp[None], goal)[0])
            lines.append(f"| similarity to the goal | {sim:.4f} |")
        found = wm.nearest_real(z)
        if found is None:
            self.nearest_img.visible = False
            return lines
        real, cos = found
        offset = float(np.linalg.norm(real.c2w[:3, 3] - c2w[:3, 3]))
        turn = so3_angle_deg(real.c2w[:3, :3], c2w[:3, :3])
        lines += [f"| nearest real frame | observation {real.observation}, cosine {cos:.4f} |",
                  f"| its camera from this node's | {offset * 100:.1f} cm, {turn:.1f}° |"]
        self.nearest_img.image = real.rgb
        self.nearest_img.visible = True
        return lines

    # -- drawing --------------------------------------------------------------------------------
    def _draw_loop(self) -> None:
        # A few redraws a second while paused or stepping; while playing, two per second
        # are enough to follow and leave the interpreter to the planner.
        while not self._stop.wait(0.5 if self.session.status().playing else 0.12):
            try:
                self.redraw()
            except Exception as exc:
                self.status_md.content = f"⚠️ drawing failed: {type(exc).__name__}: {exc}"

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
                self._draw_world(ep, frames)
                if snap is not None:
                    self._snap = snap
                    choice = ep.last_choice
                    chosen = choice.chosen if choice is not None and choice.root == snap.root \
                        else None
                    self.tree.draw(snap, self.options, chosen)
                    self.legend.content = legend_html(*self.tree.q_range, title="Q (viridis)")
                self._draw_tables(ep)
            self._status(snap)

    def _status(self, snap: TreeSnapshot | None) -> None:
        st = self.session.status()
        state = "▶ playing" if st.playing else f"⏸ {st.paused_reason or 'paused'}"
        nodes = int(snap.alive.sum()) if snap is not None else 0
        self.status_md.content = (
            f"{state} · **{st.variant}** seed {st.seed} episode {st.episode} · step {st.step}/5 "
            f"· {st.cycles} cycles, {st.simulations} simulations · tree {nodes} nodes")

    def _draw_world(self, ep: Any, frames: dict[str, Any]) -> None:
        sc = self.server.scene
        if ep.q_measured is not None:
            self.robot.pose(ep.q_measured)
        else:
            self.robot.pose(self.scene.home_q)
        if ep.targets is not None:
            for i, lab in enumerate(ep.labels):
                rgba = TARGET_RGBA[lab]
                color = (int(255 * rgba[0]), int(255 * rgba[1]), int(255 * rgba[2]))
                occluded = lab in ep.occluded
                sc.add_icosphere(f"/targets/{lab}", radius=self.scene.config.target_radius_m,
                                 color=color, position=tuple(ep.targets[i]),
                                 opacity=0.25 if occluded else 1.0)
                sc.add_label(f"/targets/{lab}/label", f"{lab} (occluded)" if occluded else lab,
                             position=(0.0, 0.0, 0.035))
        for lab, pos in ep.remembered.items():
            sc.add_icosphere(f"/memory/{lab}", radius=0.006, color=(255, 255, 255),
                             position=tuple(pos), opacity=0.8)
        if ep.goal_true is not None:
            arms = 0.03 * np.eye(3)
            cross = np.stack([ep.goal_true - arms, ep.goal_true + arms], axis=1).astype(
                np.float32)
            sc.add_line_segments("/goal", cross, (230, 30, 30), thickness=4.0,
                                 thickness_units="screen")
        if len(ep.trajectory) > 1:
            pts = np.array([p for p, _, _ in ep.trajectory])
            mem = np.array([m for _, _, m in ep.trajectory[1:]])
            seg = np.stack([pts[:-1], pts[1:]], axis=1).astype(np.float32)
            colors = np.where(mem[:, None, None], np.array(GOLD, np.uint8),
                              np.array((20, 160, 180), np.uint8))
            sc.add_line_segments("/trajectory", seg, np.broadcast_to(colors, seg.shape).copy(),
                                 thickness=3.0, thickness_units="screen")
        if ep.anchor_c2w is not None:
            c2w = ep.anchor_c2w
            sc.add_frame("/anchor", axes_length=0.06, axes_radius=0.003,
                         wxyz=_wxyz(c2w[:3, :3]), position=tuple(c2w[:3, 3]))
        wrist = frames.get("wrist")
        if wrist is not None and wrist.rgb is not None:
            c2w = wrist.c2w
            h, w = wrist.rgb.shape[:2]
            sc.add_camera_frustum("/anchor_frustum", fov=math.radians(
                self.scene.config.wrist_fovy_deg), aspect=w / h, scale=0.04, image=wrist.rgb,
                wxyz=_wxyz(c2w[:3, :3] @ _GL_TO_CV), position=tuple(c2w[:3, 3]),
                color=GOLD)
            self.wrist_img.image = wrist.rgb
        ws = frames.get("workspace")
        if ws is not None and ws.rgb is not None:
            self.frame_img.image = ws.rgb

    def _draw_tables(self, ep: Any) -> None:
        choice = ep.last_choice
        if choice is not None:
            rule = {"max-q": "max-Q over moving children (F1)",
                    "most-visited": "most-visited child (F1 off: the zero action may win)",
                    "greedy": "best immediate score (greedy)",
                    "random": "uniformly at random: no goal estimate", "cem": "CEM best sample",
                    "stay": "no usable child: stay",
                    "hold": "no moving child beats staying: hold, draw new candidates (F1)",
                    }.get(choice.rule, choice.rule)
            rows = ["| child | Q | visits | explore | total | |", "|---|---|---|---|---|---|"]
            for k, node in enumerate(choice.children):
                mark = "⭐ chosen" if node == choice.chosen else ""
                if choice.zero and choice.zero[k]:
                    mark += " (zero action)"
                rows.append(f"| {node} | {choice.q[k]:.5f} | {choice.visits[k]} | "
                            f"{choice.explore[k]:.5f} | {choice.total[k]:.5f} | {mark} |")
            self.why_md.content = f"**Cycle {choice.cycle}** — rule: {rule}\n\n" + "\n".join(rows)
        rows = ["| step | goal | memory | success | final (cm) | min (cm) | actions |",
                "|---|---|---|---|---|---|---|"]
        goals = {1: "A", 2: "B", 3: "C", 4: "A", 5: "mid(A,B)"}
        for s in ep.steps:
            rows.append(f"| {s.step} | {goals[s.step]} | {'yes' if s.step > 3 else ''} | "
                        f"{'✅' if s.success else '❌'} | {s.final_distance_m * 100:.1f} | "
                        f"{s.min_distance_m * 100:.1f} | {s.actions} |")
        self.steps_md.content = "\n".join(rows)
        table = self.view.step_success_table()
        if table and table != self._chart_rows:
            self._chart_rows = table
            self.chart_img.image = _success_chart(table)

    def close(self) -> None:
        """Stop drawing, planning and serving."""
        self._stop.set()
        self._thread.join(timeout=5)
        self.session.close()
        self.server.stop()


def _success_chart(table: dict[str, list[float]]) -> NDArray[np.uint8]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.2, 2.6), dpi=100)
    ax.axvspan(3.5, 5.5, color="#f59e0b", alpha=0.15)
    for v, rates in table.items():
        ax.plot(range(1, 6), rates, marker="o", label=v)
    ax.set_xticks(range(1, 6))
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel("E3 step (shaded: memory)")
    ax.set_ylabel("success")
    ax.legend(fontsize=7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    from PIL import Image

    buf.seek(0)
    return np.asarray(Image.open(buf).convert("RGB"))


def serve(app: LiveApp) -> None:
    """Block until Ctrl-C."""
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    finally:
        app.close()


