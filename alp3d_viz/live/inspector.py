"""The Inspect tab: everything about one clicked node of the latest tree snapshot, the ghost
arm in its configuration, its imagined frame, and with the learned world model its place in
latent space."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import viser
from numpy.typing import NDArray

from alp3d_core.geometry import so3_angle_deg
from alp3d_core.planning import TreeSnapshot, exploration
from alp3d_core.robot import E3Scene
from alp3d_core.world_models import MuJoCoWorldModel
from alp3d_viz.colors import GOLD, legend_html
from alp3d_viz.live.panels import whole
from alp3d_viz.live.robot_view import GhostRobot
from alp3d_viz.live.view_state import ViewState
from alp3d_viz.session import Session

__all__ = ["InspectTab", "Inspector", "build_inspect_tab"]

F64 = NDArray[np.float64]


def _fmt_vec(v: F64, digits: int = 3) -> str:
    return "[" + ", ".join(f"{x:+.{digits}f}" for x in v) + "]"


@dataclass
class InspectTab:
    """The handles of the Inspect tab."""

    text: viser.GuiMarkdownHandle
    imagined: viser.GuiImageHandle
    nearest: viser.GuiImageHandle
    legend: viser.GuiHtmlHandle
    min_visits: viser.GuiSliderHandle[int]
    max_depth: viser.GuiSliderHandle[int]
    whole_tree: viser.GuiCheckboxHandle
    find_id: viser.GuiNumberHandle[int]
    find: viser.GuiButtonHandle


def build_inspect_tab(gui: Any) -> InspectTab:
    """The Inspect tab's widgets (call inside the tab's context)."""
    blank = np.zeros((120, 160, 3), np.uint8)
    return InspectTab(
        text=gui.add_markdown("Click a node of the tree."),
        imagined=gui.add_image(blank, label="imagined frame"),
        nearest=gui.add_image(blank, label="nearest real frame (latent lookup)", visible=False),
        legend=gui.add_html(legend_html(0.0, 1.0)),
        min_visits=gui.add_slider("hide nodes with fewer visits than", 0, 50, 1, 0),
        max_depth=gui.add_slider("deepest level shown (0: all)", 0, 8, 1, 0),
        whole_tree=gui.add_checkbox("whole persistent tree (off: this cycle)", True),
        find_id=gui.add_number("node id", 0, min=0, step=1),
        find=gui.add_button("Show this node"))


class Inspector:
    """Shows one node: its statistics, exploration term (the planner's own formula), action,
    configuration and c2w, a ghost arm, its imagined frame and, with the learned world model,
    its latent similarity to the goal and the nearest real frame."""

    def __init__(self, server: viser.ViserServer, scene: E3Scene, tab: InspectTab,
                 session: Session, view: ViewState) -> None:
        self.server, self.tab, self.session, self.view = server, tab, session, view
        self.ghost = GhostRobot(server, scene)
        self._imagine = MuJoCoWorldModel(scene, hw=scene.config.wrist_hw)
        self.selected: int | None = None

    def find(self, value: object, snap: TreeSnapshot | None) -> None:
        """Show the node whose id a user typed (anything not a node id is named)."""
        node = whole(value)
        if snap is None or not isinstance(node, int) or isinstance(node, bool) or node < 0:
            self.clear(f"no node {value!r} to show: node ids are integers >= 0 of the tree")
        else:
            self.show(snap, node)

    def clear(self, message: str) -> None:
        """Show nothing selected, with ``message`` saying why."""
        self.selected = None
        self.tab.text.content = message
        self.tab.imagined.image = np.zeros((120, 160, 3), np.uint8)
        self.tab.nearest.visible = False
        self.ghost.hide()
        self.server.scene.add_frame("/inspect/selected", show_axes=False)

    def revalidate(self, snap: TreeSnapshot) -> None:
        """After the tree changed: refresh the selected node, or say it is gone."""
        node = self.selected
        if node is None:
            return
        if node < snap.size and snap.alive[node]:
            self.show(snap, node)
        else:
            self.clear(f"node {node} is not in the current tree any more (the root moved past "
                       "it, or the episode restarted); click a node of the current tree")

    def show(self, snap: TreeSnapshot, node: int) -> None:
        """Show ``node`` of ``snap``."""
        if node >= snap.size or not snap.alive[node]:
            self.clear(f"node {node} is not in the current tree (it has {snap.size} node "
                       "ids; the live ones are drawn)")
            return
        self.selected = node
        _, ep, _ = self.view.read()
        cfg = self.session.config
        parent = int(snap.parent[node])
        n_parent = int(snap.visits[parent]) if parent >= 0 else 0
        n = int(snap.visits[node])
        explore = exploration(cfg.mcts.exploration_c, n_parent, n)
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
        self.tab.text.content = "\n".join(lines)
        self.ghost.show(snap.q[node])
        frame = self.view.imagined_frame(node)
        if frame is not None and frame.rgb is not None:
            self.tab.imagined.image = frame.rgb
        else:
            # Not rendered during planning (the geometric oracle has no pixels): render it now,
            # from what the agent believes (its memory, else what it perceives), never truth.
            self._imagine.set_belief(dict(ep.remembered) or dict(ep.perceived))
            img = self._imagine.render(c2w).rgb
            if img is not None:
                self.tab.imagined.image = img
        self.server.scene.add_icosphere("/inspect/selected", radius=0.012, color=GOLD,
                                        position=tuple(snap.tcp[node]), opacity=0.6)

    def _latent_lines(self, c2w: F64, tcp: F64, goal: F64 | None, world_model: str) -> list[str]:
        """With the learned world model: the node's latent similarity to the goal (what the
        latent scorer scores) and the real wrist frame of this episode nearest to its latent
        in latent space (a lookup among the frames the model was anchored on, not a decoder),
        with how far that frame's camera was from the node's."""
        wm = self.session.latent_model()
        if wm is None:
            self.tab.nearest.visible = False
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
            self.tab.nearest.visible = False
            return lines
        real, cos = found
        offset = float(np.linalg.norm(real.c2w[:3, 3] - c2w[:3, 3]))
        turn = so3_angle_deg(real.c2w[:3, :3], c2w[:3, :3])
        lines += [f"| nearest real frame | observation {real.observation}, cosine {cos:.4f} |",
                  f"| its camera from this node's | {offset * 100:.1f} cm, {turn:.1f}° |"]
        self.tab.nearest.image = real.rgb
        self.tab.nearest.visible = True
        return lines
