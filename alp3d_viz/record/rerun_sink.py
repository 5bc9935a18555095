"""A rerun sink: the event stream as a ``.rrd`` recording.

Everything is logged through the :class:`rerun.RecordingStream` the sink is handed (never the
global one). Entity layout::

    world/robot/<body>          body poses per physical action (meshes static, once)
    world/tree/{nodes,edges,chosen}   the search tree after each planning cycle
    world/targets/{true,perceived,remembered}   targets as known to the world / the agent
    world/goal, world/tcp_path  the step's goal and the TCP trajectory
    world/anchor                the c2w anchor (transform + pinhole + real wrist frame)
    cameras/workspace           the workspace camera's real frame
    imagined                    imagined frames of evaluated nodes (all, or every k-th)
    metrics/task/*, metrics/planner/*   best Q, distance, success; simulations per cycle
    log                         a text log of events
    events                      every event as JSON, in order: the file alone rebuilds them

Timelines: ``event`` (index of the event), ``simulation``, ``action``, ``step``, ``episode``.
The recording is flushed at the end of every E3 step, so a crash or Ctrl-C leaves a file that
rerun opens up to the last complete step.
"""

from __future__ import annotations

import base64
import json
import math
import zlib

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from alp3d_core.config import SceneConfig, config_from_dict
from alp3d_core.events import (
    ActionChosen,
    AnchorUpdated,
    Backups,
    EpisodeEnded,
    EpisodeStarted,
    Event,
    ImaginedFrame,
    MemoryUpdated,
    NodeEvaluated,
    NodeExpanded,
    Perceived,
    PlanningEnded,
    PlanningStarted,
    RealFrame,
    RootAdvanced,
    StatsReset,
    StepEnded,
    StepStarted,
    event_from_dict,
    event_to_dict,
)
from alp3d_core.replay import TreeRebuilder
from alp3d_core.scene import TARGET_RGBA, E3Scene, build_scene
from alp3d_viz.colors import GOLD, q_colors

__all__ = ["EVENTS_ENTITY", "RerunSink", "blueprint", "decode_event", "encode_event"]

EVENTS_ENTITY = "events"
_ROBOT_BODIES = ("link0", "link1", "link2", "link3", "link4", "link5", "link6", "link7", "hand",
                 "left_finger", "right_finger")


# What the planner sends while it searches: handled in bulk after the cycle.
_SEARCH_EVENTS = frozenset({Backups, NodeExpanded, NodeEvaluated, ImaginedFrame, StatsReset,
                            PlanningStarted, PlanningEnded, ActionChosen, RootAdvanced})


def encode_event(event: Event) -> str:
    """An event as stored in a recording: JSON (``j:``), or for large events (frames) JSON
    zlib-compressed and base64-encoded (``z:``, about 5x smaller)."""
    raw = json.dumps(event_to_dict(event), separators=(",", ":"))
    if len(raw) < 4096:
        return "j:" + raw
    return "z:" + base64.b64encode(zlib.compress(raw.encode(), 6)).decode()


def decode_event(text: str) -> Event:
    """Inverse of :func:`encode_event`."""
    if text.startswith("j:"):
        return event_from_dict(json.loads(text[2:]))
    if text.startswith("z:"):
        return event_from_dict(json.loads(zlib.decompress(base64.b64decode(text[2:]))))
    raise ValueError("unknown event encoding")


def blueprint() -> rrb.Blueprint:
    """3D view beside the camera images, time series and the text log."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="world", name="scene and search tree"),
            rrb.Vertical(
                rrb.Horizontal(
                    rrb.Spatial2DView(origin="world/anchor/camera", name="wrist (anchor)"),
                    rrb.Spatial2DView(origin="cameras/workspace", name="workspace"),
                    rrb.Spatial2DView(origin="imagined", name="imagined"),
                ),
                rrb.TimeSeriesView(origin="metrics/task", name="task"),
                rrb.TimeSeriesView(origin="metrics/planner", name="planner"),
                rrb.TextLogView(origin="log", name="events"),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def _color(rgba: tuple[float, ...]) -> list[int]:
    return [int(255 * c) for c in rgba[:3]]


class RerunSink:
    """Turns events into a rerun recording (see the module docstring)."""

    def __init__(self, rec: rr.RecordingStream, *, frames: bool = True,
                 imagined_every: int = 1) -> None:
        """``frames``: log real camera frames; ``imagined_every``: log every k-th imagined
        frame (0: none)."""
        self.rec = rec
        self.wants_frames = frames
        self.wants_imagined_frames = imagined_every > 0
        self._frames = frames
        self._imagined_every = imagined_every
        self._imagined_seen = 0
        self._index = 0
        self._pending: list[Event] = []  # not yet encoded into the file
        self._applied = 0  # how many of them have been applied (tree, timelines, frames)
        self._choice: ActionChosen | None = None
        self._planning: list[Event] = []
        self._simulation = 0
        self._tree = TreeRebuilder()
        self._scene: E3Scene | None = None
        self._data: mujoco.MjData | None = None
        self._goal: np.ndarray | None = None
        self._path: list[np.ndarray] = []
        self._episode = 0
        self._static_done = False
        rec.send_blueprint(blueprint())
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    # -- helpers --------------------------------------------------------------------------------
    def _log_robot_meshes(self, scene: E3Scene) -> None:
        m = scene.model
        for name in _ROBOT_BODIES:
            b = m.body(name).id
            verts, faces, colors, offset = [], [], [], 0
            for g in range(m.ngeom):
                # Collision meshes: a few thousand triangles for the whole arm, where the
                # visual ones have 136k (megabytes in every recording).
                if m.geom_bodyid[g] != b or m.geom_group[g] != 3 or \
                        m.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
                    continue
                mid = m.geom_dataid[g]
                va, vn = m.mesh_vertadr[mid], m.mesh_vertnum[mid]
                fa, fn = m.mesh_faceadr[mid], m.mesh_facenum[mid]
                R = np.zeros(9)
                mujoco.mju_quat2Mat(R, m.geom_quat[g])
                v = m.mesh_vert[va:va + vn] @ R.reshape(3, 3).T + m.geom_pos[g]
                dark = name in ("hand", "left_finger", "right_finger")
                rgba = (0.3, 0.3, 0.3, 1.0) if dark else (0.92, 0.92, 0.94, 1.0)
                verts.append(v)
                faces.append(m.mesh_face[fa:fa + fn] + offset)
                colors.append(np.tile(np.array(_color(tuple(rgba)), np.uint8), (vn, 1)))
                offset += vn
            if verts:
                self.rec.log(f"world/robot/{name}/mesh", rr.Mesh3D(
                    vertex_positions=np.concatenate(verts).astype(np.float32),
                    triangle_indices=np.concatenate(faces).astype(np.uint32),
                    vertex_colors=np.concatenate(colors)), static=True)

    def _log_body_poses(self, q: np.ndarray) -> None:
        assert self._scene is not None and self._data is not None
        d = self._data
        d.qpos[self._scene.qpos_adr] = q
        mujoco.mj_kinematics(self._scene.model, d)
        for name in _ROBOT_BODIES:
            b = self._scene.model.body(name).id
            self.rec.log(f"world/robot/{name}", rr.Transform3D(
                translation=d.xpos[b].copy(), mat3x3=d.xmat[b].reshape(3, 3).copy()))

    def _log_tree(self) -> None:
        snap = self._tree.snapshot()
        if snap is None:
            return
        choice = self._choice
        if choice is not None and choice.chosen >= 0 and choice.root >= 0 \
                and choice.chosen < snap.size:
            self.rec.log("world/tree/chosen", rr.LineStrips3D(
                [[snap.tcp[choice.root], snap.tcp[choice.chosen]]], radii=0.003, colors=[GOLD]))
        ids = np.nonzero(snap.alive)[0]
        q = snap.q_value[ids]
        finite = q[np.isfinite(q)]
        lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
        self.rec.log("world/tree/nodes", rr.Points3D(
            snap.tcp[ids], colors=q_colors(q, lo, hi),
            radii=(0.004 + 0.002 * np.log1p(snap.visits[ids])).astype(np.float32),
            labels=[str(i) for i in ids]))
        kids = ids[snap.parent[ids] >= 0]
        kids = kids[snap.alive[snap.parent[kids]]]
        strips = np.stack([snap.tcp[snap.parent[kids]], snap.tcp[kids]], axis=1)
        self.rec.log("world/tree/edges", rr.LineStrips3D(
            strips.astype(np.float32),
            radii=(0.0008 + 0.0006 * np.log1p(snap.visits[kids])).astype(np.float32),
            colors=[200, 200, 200]))

    # -- the sink ----------------------------------------------------------------------------
    def handle(self, event: Event) -> None:
        """Translate one event."""
        # While the planner searches, an event is only appended: the tree it describes is
        # rebuilt, imagined frames are logged and everything is encoded once the arm moves
        # (or a step ends), so that recording adds almost nothing to planning time.
        self._pending.append(event)
        if type(event) in _SEARCH_EVENTS:
            return
        self._catch_up()
        rec = self.rec
        rec.set_time("event", sequence=self._index - 1)
        rec.set_time("simulation", sequence=self._simulation)
        if isinstance(event, EpisodeStarted):
            self._episode = event.episode
            rec.set_time("episode", sequence=event.episode)
            cfg = json.loads(event.config_json)
            self._scene = build_scene(config_from_dict(SceneConfig, cfg["scene"]))
            self._data = self._scene.new_data()
            if not self._static_done:
                self._log_robot_meshes(self._scene)
                self._static_done = True
            self._log_body_poses(self._scene.home_q)
            rec.log("world/targets/true", rr.Points3D(
                event.targets, radii=self._scene.config.target_radius_m,
                colors=[_color(TARGET_RGBA[k]) for k in event.labels], labels=list(event.labels)))
            self._path = []
            rec.log("log", rr.TextLog(f"episode {event.episode} (seed {event.seed}, "
                                      f"{event.variant})", level=rr.TextLogLevel.INFO))
        elif isinstance(event, StepStarted):
            rec.set_time("step", sequence=event.step)
            self._goal = event.goal_true
            rec.log("world/goal", rr.Points3D([event.goal_true], radii=0.012, colors=[230, 30, 30],
                                              labels=[f"goal {event.goal_label}"]))
            rec.log("log", rr.TextLog(f"step {event.step}: reach {event.goal_label}"
                                      f"{' (memory)' if event.memory_required else ''}"))
        elif isinstance(event, AnchorUpdated):
            self._log_planning()
            # The tree the planner just chose from is drawn here, after the planning cycle,
            # so that drawing it never slows the search down.
            rec.set_time("action", sequence=event.action_index - 1)
            self._log_tree()
            self._flush_events()
            rec.set_time("action", sequence=event.action_index)
            self._log_body_poses(event.q_measured)
            c2w = event.c2w_after
            rec.log("world/anchor", rr.Transform3D(translation=c2w[:3, 3].copy(),
                                                   mat3x3=c2w[:3, :3].copy()))
            self._path.append(event.tcp)
            if len(self._path) > 1:
                rec.log("world/tcp_path", rr.LineStrips3D([np.array(self._path)], radii=0.002,
                                                          colors=[20, 160, 180]))
            if self._goal is not None:
                rec.log("metrics/task/distance_to_goal_m",
                        rr.Scalars(float(np.linalg.norm(event.tcp - self._goal))))
        elif isinstance(event, RealFrame) and self._frames:
            h, w = (event.rgb if event.rgb is not None else event.depth).shape[:2]  # type: ignore[union-attr]
            path = "world/anchor/camera" if event.camera == "wrist" else "cameras/workspace"
            if event.camera == "wrist":
                rec.log(path, rr.Pinhole(image_from_camera=event.intrinsics, resolution=[w, h],
                                         camera_xyz=rr.ViewCoordinates.RUB,
                                         image_plane_distance=0.05))
            if event.rgb is not None:
                rec.log(f"{path}/rgb", rr.Image(event.rgb).compress(jpeg_quality=85))
        elif isinstance(event, Perceived):
            if len(event.labels):
                rec.log("world/targets/perceived", rr.Points3D(
                    event.positions, radii=0.008, colors=[[255, 255, 255]] * len(event.labels),
                    labels=[f"seen {k}" for k in event.labels]))
            else:
                rec.log("world/targets/perceived", rr.Clear(recursive=False))
        elif isinstance(event, MemoryUpdated) and event.entry == "target":
            rec.log(f"world/targets/remembered/{event.label}", rr.Points3D(
                [event.position], radii=0.006, colors=[255, 200, 0],
                labels=[f"memory {event.label} ({event.sightings})"]))
        elif isinstance(event, StepEnded):
            rec.log("metrics/task/step_success", rr.Scalars(1.0 if event.success else 0.0))
            rec.log("metrics/task/final_distance_m", rr.Scalars(event.final_distance_m))
            rec.log("log", rr.TextLog(
                f"step {event.step} {'succeeded' if event.success else 'FAILED'}: "
                f"{event.final_distance_m * 100:.1f} cm after {event.actions} actions",
                level=rr.TextLogLevel.INFO if event.success else rr.TextLogLevel.WARN))
            if event.step == 3:
                rec.log("log", rr.TextLog("A and B are occluded from now on"))
            self._flush_events()
            rec.flush()  # a crash from here on still leaves every complete step readable
        elif isinstance(event, EpisodeEnded):
            rec.log("metrics/task/episode_success_rate", rr.Scalars(float(np.mean(event.success))))
            self._flush_events()
            rec.flush()

    def _log_planning(self) -> None:
        for e in self._planning:
            if isinstance(e, PlanningEnded):
                if not math.isnan(e.best_q):
                    self.rec.log("metrics/task/best_q", rr.Scalars(e.best_q))
                self.rec.log("metrics/planner/simulations_per_cycle",
                             rr.Scalars(float(e.simulations)))
            elif isinstance(e, ActionChosen):
                self.rec.log("log", rr.TextLog(f"cycle {e.cycle}: {e.rule} -> node {e.chosen}",
                                               level=rr.TextLogLevel.DEBUG))
        self._planning = []

    def _catch_up(self) -> None:
        """Apply the events appended since the last call (see :meth:`handle`), in order."""
        for event in self._pending[self._applied:]:
            self._index += 1
            self._tree.handle(event)
            if isinstance(event, Backups):
                self._simulation = event.last_simulation
            elif isinstance(event, (PlanningEnded, ActionChosen)):
                self._planning.append(event)  # logged with the tree, after the cycle
                if isinstance(event, ActionChosen):
                    self._choice = event
            elif isinstance(event, ImaginedFrame):
                self._imagined_seen += 1
                k = self._imagined_every
                if k > 0 and (self._imagined_seen - 1) % k == 0 and event.rgb is not None:
                    self.rec.set_time("event", sequence=self._index - 1)
                    self.rec.set_time("simulation", sequence=self._simulation)
                    self.rec.log("imagined", rr.Image(event.rgb).compress(jpeg_quality=85))
        self._applied = len(self._pending)

    def _flush_events(self) -> None:
        # Raw events go out in columns, one send per planning cycle: logging them one by one
        # would cost more than the planning that made them.
        if not self._pending:
            return
        first = self._index - len(self._pending)
        values = [encode_event(e) for e in self._pending]
        self._pending, self._applied = [], 0
        self.rec.send_columns(
            EVENTS_ENTITY,
            indexes=[rr.TimeColumn("event", sequence=range(first, first + len(values)))],
            columns=rr.AnyValues.columns(json=values))

    def close(self) -> None:
        """Flush everything and finish the file (writes its footer)."""
        self._catch_up()
        self._log_planning()
        self._flush_events()
        self.rec.flush()
        self.rec.disconnect()

