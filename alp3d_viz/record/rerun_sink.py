"""A rerun sink: the event stream as a ``.rrd`` recording.

Everything is logged through the :class:`rerun.RecordingStream` the sink is handed (never the
global one). Entity layout::

    world/robot/<body>          body poses per physical action (meshes static, once)
    world/tree/{nodes,edges,chosen}   the search tree after each planning cycle
    world/targets/{true,perceived,remembered}   targets as known to the world / the agent
    world/obstacles             E3-O's plates (a mesh per episode; cleared on E3)
    world/goal, world/tcp_path  the step's goal and the TCP trajectory
    world/anchor                the c2w anchor (transform + pinhole + real wrist frame)
    cameras/workspace           the workspace camera's real frame
    imagined                    imagined frames of evaluated nodes (all, or every k-th)
    metrics/task/*, metrics/planner/*   best Q, distance, success; simulations per cycle
    log                         a text log of events
    events                      every event, in order (JSON text; arrays, frames in a blob):
                                the file alone rebuilds them (``record.codec``, format 4)

Timelines: ``event`` (index of the event), ``simulation``, ``action``, ``step``, ``episode``.
The recording is flushed at the end of every E3 step, so a crash or Ctrl-C leaves a file that
rerun opens up to the last complete step.

The translation runs on a thread of the sink's own (:class:`~alp3d_viz.record.threaded.
ThreadedSink`), a planning cycle at a time, while the episode goes on; the episode waits for
it only at the end of each step, until the step is on disk.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np
import rerun as rr

from alp3d_core.config import SceneConfig, config_from_dict
from alp3d_core.e3.protocol import targets_hidden_during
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
)
from alp3d_core.planning import TreeRebuilder, rule_text
from alp3d_core.robot import TARGET_RGBA, E3Scene, build_scene
from alp3d_viz.plates import PLATE_RGB, blocked_note, plate_mesh
from alp3d_viz.record.codec import FORMAT, encode_event, jpeg
from alp3d_viz.record.scene_log import (
    blueprint,
    log_body_poses,
    log_robot_meshes,
    log_tree,
    rgb255,
)
from alp3d_viz.record.threaded import ThreadedSink

__all__ = ["CAMERA_IMAGES", "EVENTS_ENTITY", "RerunSink", "decision_text"]

EVENTS_ENTITY = "events"
# Where real frames are shown; a real frame's event takes its RGB from there.
CAMERA_IMAGES = ("world/anchor/camera/rgb", "cameras/workspace/rgb")
# What the planner sends while it searches: handled in bulk after the cycle.
_SEARCH_EVENTS = frozenset({Backups, NodeExpanded, NodeEvaluated, ImaginedFrame, StatsReset,
                            PlanningStarted, PlanningEnded, ActionChosen, RootAdvanced})


def decision_text(e: ActionChosen) -> str:
    """One line of the text log: which child a cycle chose, by which rule, against what."""
    if not e.children:
        return f"cycle {e.cycle}: {rule_text(e.rule)}"
    k = e.children.index(e.chosen) if e.chosen in e.children else -1
    chosen = (f"node {e.chosen} (Q {e.q[k]:.4f}, {e.visits[k]} visits)" if k >= 0
              else f"node {e.chosen}")
    best_other = max((q for j, q in enumerate(e.q) if j != k and not math.isnan(q)),
                     default=math.nan)
    note = blocked_note(e).replace("**", "")
    return (f"cycle {e.cycle}: {rule_text(e.rule)} -> {chosen} of {len(e.children)} "
            f"children; best other Q {best_other:.4f}" + (f". {note}" if note else ""))


class RerunSink(ThreadedSink):
    """Turns events into a rerun recording (see the module docstring), on a thread of its
    own; :meth:`handle` returns at a step's end once the step is on disk."""

    batched = _SEARCH_EVENTS
    barriers = (StepEnded, EpisodeEnded)
    quiet = (PlanningStarted, PlanningEnded)

    def __init__(self, rec: rr.RecordingStream, *, frames: bool = True,
                 imagined_every: int = 1, lossless: bool = False) -> None:
        """``frames``: log real camera frames; ``imagined_every``: log every k-th imagined
        frame (0: none); ``lossless``: store the frames' pixels exactly (PNG and zlib, not
        JPEG and 1 mm depth steps; see :mod:`alp3d_viz.record.codec`). Runs with the learned
        world model always store them exactly."""
        super().__init__("alp3d-rrd")
        self.rec = rec
        self._lossless_asked = self._lossless = lossless
        self._rgb_refs: dict[int, str] = {}  # event index -> the camera image holding its RGB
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
        self.steps_written = 0  # complete E3 steps in the file
        self._handlers: dict[type[Event], Callable[[Any], None]] = {
            EpisodeStarted: self._episode_started, StepStarted: self._step_started,
            AnchorUpdated: self._anchor_updated, RealFrame: self._real_frame,
            Perceived: self._perceived, MemoryUpdated: self._memory_updated,
            StepEnded: self._step_ended, EpisodeEnded: self._episode_ended}
        rec.send_blueprint(blueprint())  # the default scene; every E3 scene has this box
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log(EVENTS_ENTITY, rr.AnyValues(format=FORMAT), static=True)

    # -- the sink (on its own thread: ThreadedSink) -------------------------------------------
    def translate(self, event: Event) -> None:
        """One event into the recording. While the planner searches, an event is only
        appended: the tree it describes is rebuilt, imagined frames are logged and everything
        is encoded once the arm moves (or a step ends)."""
        self._pending.append(event)
        if type(event) in _SEARCH_EVENTS:
            return
        self._catch_up()
        self.rec.set_time("event", sequence=self._index - 1)
        self.rec.set_time("simulation", sequence=self._simulation)
        handler = self._handlers.get(type(event))
        if handler is not None:
            handler(event)

    def _episode_started(self, event: EpisodeStarted) -> None:
        rec = self.rec
        self._episode = event.episode
        rec.set_time("episode", sequence=event.episode)
        cfg = json.loads(event.config_json)
        # The inspector rebuilds a learned world model's latent reference from the recorded
        # wrist frames (Eq. 2 replayed): that needs them exact, so such runs store frames
        # losslessly whatever was asked.
        self._lossless = self._lossless_asked or cfg["agent"].get("world_model") == "latent"
        self._scene = build_scene(config_from_dict(SceneConfig, cfg["scene"]))
        self._data = self._scene.new_data()
        if not self._static_done:
            log_robot_meshes(rec, self._scene)
            self._static_done = True
        log_body_poses(rec, self._scene, self._data, self._scene.home_q)
        rec.log("world/targets/true", rr.Points3D(
            event.targets, radii=self._scene.config.target_radius_m,
            colors=[rgb255(TARGET_RGBA[k]) for k in event.labels], labels=list(event.labels)))
        if event.obstacles:
            vertices, faces = plate_mesh(event.obstacles)
            rec.log("world/obstacles", rr.Mesh3D(vertex_positions=vertices,
                                                 triangle_indices=faces,
                                                 albedo_factor=[*PLATE_RGB, 255]))
        else:
            rec.log("world/obstacles", rr.Clear(recursive=False))
        self._path = []
        plates = f", {len(event.obstacles)} plates" if event.obstacles else ""
        rec.log("log", rr.TextLog(f"episode {event.episode} (seed {event.seed}, "
                                  f"{event.variant}{plates})", level=rr.TextLogLevel.INFO))

    def _step_started(self, event: StepStarted) -> None:
        rec = self.rec
        rec.set_time("step", sequence=event.step)
        self._goal = event.goal_true
        rec.log("world/goal", rr.Points3D([event.goal_true], radii=0.012, colors=[230, 30, 30],
                                          labels=[f"goal {event.goal_label}"]))
        rec.log("log", rr.TextLog(f"step {event.step}: reach {event.goal_label}"
                                  f"{' (memory)' if event.memory_required else ''}"))

    def _anchor_updated(self, event: AnchorUpdated) -> None:
        rec = self.rec
        self._log_planning()
        # The tree the planner just chose from is drawn here, after the planning cycle,
        # so that drawing it never slows the search down.
        rec.set_time("action", sequence=event.action_index - 1)
        snap = self._tree.snapshot()
        if snap is not None:
            log_tree(rec, snap, self._choice)
        self._flush_events()
        rec.set_time("action", sequence=event.action_index)
        assert self._scene is not None and self._data is not None
        log_body_poses(rec, self._scene, self._data, event.q_measured)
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

    def _real_frame(self, event: RealFrame) -> None:
        if not self._frames:
            return
        rec = self.rec
        h, w = (event.rgb if event.rgb is not None else event.depth).shape[:2]  # type: ignore[union-attr]
        path = CAMERA_IMAGES[0 if event.camera == "wrist" else 1].removesuffix("/rgb")
        if event.camera == "wrist":
            rec.log(path, rr.Pinhole(image_from_camera=event.intrinsics, resolution=[w, h],
                                     camera_xyz=rr.ViewCoordinates.RUB,
                                     image_plane_distance=0.05))
        if event.rgb is not None:
            rec.log(f"{path}/rgb", rr.EncodedImage(contents=jpeg(event.rgb),
                                                   media_type="image/jpeg"))
            if not self._lossless:  # the event points at this image instead of a copy
                self._rgb_refs[self._index - 1] = f"{path}/rgb"

    def _perceived(self, event: Perceived) -> None:
        if len(event.labels):
            self.rec.log("world/targets/perceived", rr.Points3D(
                event.positions, radii=0.008, colors=[[255, 255, 255]] * len(event.labels),
                labels=[f"seen {k}" for k in event.labels]))
        else:
            self.rec.log("world/targets/perceived", rr.Clear(recursive=False))

    def _memory_updated(self, event: MemoryUpdated) -> None:
        if event.entry == "target":
            self.rec.log(f"world/targets/remembered/{event.label}", rr.Points3D(
                [event.position], radii=0.006, colors=[255, 200, 0],
                labels=[f"memory {event.label} ({event.sightings})"]))

    def _step_ended(self, event: StepEnded) -> None:
        rec = self.rec
        rec.log("metrics/task/step_success", rr.Scalars(1.0 if event.success else 0.0))
        rec.log("metrics/task/final_distance_m", rr.Scalars(event.final_distance_m))
        rec.log("log", rr.TextLog(
            f"step {event.step} {'succeeded' if event.success else 'FAILED'}: "
            f"{event.final_distance_m * 100:.1f} cm after {event.actions} actions",
            level=rr.TextLogLevel.INFO if event.success else rr.TextLogLevel.WARN))
        hidden = targets_hidden_during(event.step + 1)
        if hidden and not targets_hidden_during(event.step):
            rec.log("log", rr.TextLog(f"{' and '.join(hidden)} are occluded from now on"))
        self._flush_events()
        rec.flush()  # a crash from here on still leaves every complete step readable
        self.steps_written += 1

    def _episode_ended(self, event: EpisodeEnded) -> None:
        self.rec.log("metrics/task/episode_success_rate",
                     rr.Scalars(float(np.mean(event.success))))
        self._flush_events()
        self.rec.flush()

    def _log_planning(self) -> None:
        for e in self._planning:
            if isinstance(e, PlanningEnded):
                if not math.isnan(e.best_q):
                    self.rec.log("metrics/task/best_q", rr.Scalars(e.best_q))
                self.rec.log("metrics/planner/simulations_per_cycle",
                             rr.Scalars(float(e.simulations)))
            elif isinstance(e, ActionChosen):
                self.rec.log("log", rr.TextLog(decision_text(e)))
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
                    self.rec.log("imagined", rr.EncodedImage(contents=jpeg(event.rgb),
                                                             media_type="image/jpeg"))
        self._applied = len(self._pending)

    def _flush_events(self) -> None:
        # Raw events go out in columns, one send per planning cycle: logging them one by one
        # would cost more than the planning that made them.
        if not self._pending:
            return
        first = self._index - len(self._pending)
        rows = [encode_event(e, lossless=self._lossless, rgb_ref=self._rgb_refs.pop(first + k,
                                                                                   None))
                for k, e in enumerate(self._pending)]
        self._pending, self._applied = [], 0
        self.rec.send_columns(
            EVENTS_ENTITY,
            indexes=[rr.TimeColumn("event", sequence=range(first, first + len(rows)))],
            columns=rr.AnyValues.columns(json=[t for t, _ in rows],
                                         blob=[np.frombuffer(b, np.uint8) for _, b in rows]))

    def finish(self) -> None:
        """Flush everything and finish the file (writes its footer)."""
        try:
            self._catch_up()
            self._log_planning()
            self._flush_events()
        finally:
            self.rec.flush()
            self.rec.disconnect()
