"""The E3 episode loop, shared by every variant (E3.md, "Episode").

Steps: 1 reach A, 2 reach B, 3 reach C, 4 return to A (memory), 5 the midpoint of A and B
(memory). A and B are occluded once step 3 ends. At every decision point the agent gets the
current real frames of both cameras; perception finds the visible targets; agents with memory
fuse them into the anchor memory; the goal is resolved from what the variant may know; the
agent plans; the simulator executes; the anchor is FK of the measured configuration.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Generator, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from alp3d_core.config import AgentConfig, MCTSConfig, SceneConfig, check_run, config_to_dict
from alp3d_core.e3.factories import make_agent
from alp3d_core.e3.obstacles import sample_obstacles
from alp3d_core.e3.protocol import MIDPOINT, OCCLUDE_AFTER_STEP, OCCLUDED, STEPS, goal_parts
from alp3d_core.e3.targets import EpisodeTargets, episode_rng, sample_targets
from alp3d_core.events import (
    AnchorUpdated,
    Emitter,
    EpisodeEnded,
    EpisodeStarted,
    EventSink,
    MemoryUpdated,
    Perceived,
    RealFrame,
    StepEnded,
    StepStarted,
)
from alp3d_core.perception import AnchorMemory, Percept, StepAnchor, perceive
from alp3d_core.planning.selection import Decision, is_zero_action
from alp3d_core.planning.tree import TreeSnapshot
from alp3d_core.robot import (
    CAMERAS,
    LABELS,
    CollisionChecker,
    E3Scene,
    KinematicBridge,
    Simulator,
    build_scene,
)
from alp3d_core.scorers import Goal
from alp3d_core.world_models import (
    close_world_model,
    observe,
    place_scene_obstacles,
    wants_real_rgb,
)

__all__ = ["EpisodeResult", "EpisodeRunner", "StepResult", "run_episode"]

F64 = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class StepResult:
    """One step's outcome, measured at the true TCP against the true goal."""

    step: int
    success: bool
    final_distance_m: float
    min_distance_m: float
    actions: int
    memory_required: bool
    goal_known: bool
    # Compute and perception accounting (0 in results files written before they existed).
    decisions: int = 0  # planning decisions (one per physical action sent, holds included)
    moves: int = 0  # decisions that moved the arm (a non-zero action)
    goal_unknown: int = 0  # decisions taken with no estimate of the goal
    wm_calls: int = 0  # frames asked of the world model during the step
    # E3-O: physics checks that found the arm touching an obstacle, and the deepest contact.
    contacts: int = 0
    penetration_m: float = 0.0

    def success_at(self, threshold_m: float) -> bool:
        """Success at another radius."""
        return self.final_distance_m <= threshold_m

    def to_dict(self) -> dict[str, object]:
        """The results-file form (E3.md)."""
        return dataclasses.asdict(self)


@dataclass(frozen=True, slots=True)
class EpisodeResult:
    """One episode of one variant."""

    variant: str
    seed: int
    episode: int
    steps: tuple[StepResult, ...]
    targets: dict[str, list[float]] = field(default_factory=dict)
    obstacles: list[list[float]] = field(default_factory=list)  # E3-O: Obstacle.row() each

    def to_dict(self) -> dict[str, object]:
        """The results-file form (E3.md); E3-O episodes add their obstacles."""
        out: dict[str, object] = {"seed": self.seed, "episode": self.episode,
                                  "targets": self.targets,
                                  "steps": [s.to_dict() for s in self.steps]}
        if self.obstacles:
            out["obstacles"] = self.obstacles
        return out


def _true_goal(label: str, targets: dict[str, F64]) -> F64:
    return np.mean([targets[p] for p in goal_parts(label)], axis=0)


def _resolve_goal(label: str, percepts: dict[str, Percept],
                  memory: AnchorMemory | None) -> Goal | None:
    """The goal as this agent can know it: from memory, or from the current frames only."""
    positions = []
    c2w = None
    for p in goal_parts(label):
        if memory is not None:
            pos = memory.lookup(p)
            anchor = memory.targets.get(p)
            c2w = None if anchor is None else anchor.c2w
        else:
            pos = percepts[p].position if p in percepts else None
            c2w = percepts[p].c2w if p in percepts else None
        if pos is None:
            return None
        positions.append(pos)
    return Goal(position=np.mean(positions, axis=0), label=None if label == MIDPOINT else label,
                c2w=None if label == MIDPOINT else c2w)


class EpisodeRunner:
    """Runs one E3 episode step by step; the live debugger drives it one action at a time."""

    def __init__(self, config: AgentConfig, seed: int, episode: int, *,
                 scene_config: SceneConfig | None = None, sinks: Sequence[EventSink] = (),
                 scene: E3Scene | None = None, targets: EpisodeTargets | None = None) -> None:
        self.config = config
        self.seed, self.episode = check_run(seed, episode)
        self.scene = scene or build_scene(scene_config)
        self.bridge = KinematicBridge(self.scene)
        self.targets = targets or sample_targets(self.scene, seed, episode, self.bridge)
        # E3-O: the plates are static scene geometry every agent knows alike.
        self.obstacles = sample_obstacles(self.scene, self.targets, self.bridge).obstacles
        self.emitter = Emitter(sinks)
        self._emit = self.emitter.emit if self.emitter.active else None
        self.memory = AnchorMemory() if config.uses_memory else None
        self.collision = (CollisionChecker(self.scene, self.obstacles) if self.obstacles
                          else None)
        self.agent, self.world_model = make_agent(
            config, scene=self.scene, bridge=self.bridge, rng=episode_rng(seed, episode, 1),
            emitter=self.emitter, memory=self.memory, collision=self.collision)
        place_scene_obstacles(self.world_model, self.obstacles)
        self.sim = Simulator(self.scene, self.targets.positions, model=self.scene.sim_model())
        self.sim.place_obstacles(self.obstacles)
        self._contacts, self._depth = 0, 0.0
        self.results: list[StepResult] = []
        self.actions_total = 0
        self._side_cameras = [c for c in self.scene.cameras if c not in CAMERAS]
        if self._emit:
            labels = tuple(LABELS)
            self._emit(EpisodeStarted(
                seed=self.seed, episode=self.episode, variant=config.variant, labels=labels,
                targets=np.stack([self.targets.positions[k] for k in labels]),
                obstacles=tuple(o.row() for o in self.obstacles),
                config_json=json.dumps({"agent": config_to_dict(config),
                                        "scene": config_to_dict(self.scene.config)},
                                       sort_keys=True)))
        self.agent.reset(self.sim.q)

    # -- what a debugger may read or change between pause points -------------------------------
    def tree_snapshot(self) -> TreeSnapshot | None:
        """A copy of the agent's search tree (None for agents without one)."""
        return self.agent.snapshot()

    @property
    def planning_seconds(self) -> float:
        """Time the agent spent planning in this episode (the planner's own clock)."""
        return self.agent.planning_seconds

    @property
    def simulations(self) -> int:
        """Simulations the agent ran in this episode."""
        return self.agent.simulations

    def reconfigure(self, mcts: MCTSConfig) -> None:
        """Planner settings for the next decision on; the episode and the tree go on."""
        self.config = dataclasses.replace(self.config, mcts=mcts)
        self.agent.reconfigure(mcts)

    # -- one decision point --------------------------------------------------------------------
    def _observe(self, label: str) -> Goal | None:
        frames_wanted = self._emit is not None and self.emitter.frames_wanted
        model_rgb = wants_real_rgb(self.world_model)
        # RGB for the cameras a person watches: with the visual meshes when the world model
        # looks at it, or their light copies when only a debugger or recorder does.
        frames = self.sim.observe((*CAMERAS, *self._side_cameras),
                                  rgb=CAMERAS if frames_wanted or model_rgb else (),
                                  look="visual" if model_rgb else "lite")
        cfg = self.scene.config
        percepts = perceive(frames.values(), min_pixels=cfg.min_visible_pixels,
                            min_frame_pixels=cfg.min_frame_pixels,
                            radius=cfg.target_radius_m)
        emit = self._emit
        if emit:
            if frames_wanted:
                for cam in CAMERAS:
                    f = frames[cam]
                    assert f.intrinsics is not None
                    emit(RealFrame(camera=cam, c2w=f.c2w, intrinsics=f.intrinsics, rgb=f.rgb,
                                   depth=f.depth, segmentation=f.segmentation))
            labs = tuple(sorted(percepts))
            emit(Perceived(labels=labs,
                           positions=np.array([percepts[k].position for k in labs]).reshape(-1, 3),
                           pixels=tuple(percepts[k].pixels for k in labs)))
        if self.memory is not None:
            for anchor in self.memory.update(percepts):
                if emit:
                    emit(MemoryUpdated(entry="target", label=anchor.label,
                                       position=anchor.position.copy(), c2w=anchor.c2w.copy(),
                                       sightings=anchor.sightings))
            belief = self.memory.belief()
        else:
            belief = {k: p.position for k, p in percepts.items()}
        observe(self.world_model, frames, belief)
        goal = _resolve_goal(label, percepts, self.memory)
        if goal is None and self.memory is not None and emit:
            emit(MemoryUpdated(entry="lookup", label=label, position=np.full(3, np.nan),
                               c2w=np.eye(4), sightings=0, lookup_missed=True))
        return goal

    def run_step(self, step: int, label: str, memory_required: bool) -> StepResult:
        """Run one E3 step to its end; returns its result."""
        gen = self.iter_step(step, label, memory_required, fine=False)
        while True:
            try:
                next(gen)
            except StopIteration as stop:
                return stop.value  # type: ignore[no-any-return]

    def iter_step(self, step: int, label: str, memory_required: bool, *,
                  fine: bool = True) -> Generator[str, None, StepResult]:
        """One E3 step as a generator of pause points: ``"simulation"`` (only with ``fine``),
        ``"cycle"`` after each planning cycle and ``"action"`` after each physical action.
        Returns the step's result."""
        goal_true = _true_goal(label, self.targets.positions)
        emit = self._emit
        if emit:
            emit(StepStarted(step=step, goal_label=label, memory_required=memory_required,
                             goal_true=goal_true.copy()))
        dist = float(np.linalg.norm(self.sim.tcp() - goal_true))
        min_dist = dist
        actions = moves = unknown = 0
        self._contacts, self._depth = 0, 0.0
        calls0 = self.agent.world_model_calls
        goal: Goal | None = None
        while actions < self.config.actions_per_step:
            goal = self._observe(label)
            unknown += goal is None
            if goal is not None and self.config.stop_radius_m > 0:
                own_tcp = self.bridge.tcp(self.sim.q)
                if np.linalg.norm(own_tcp - goal.position) <= self.config.stop_radius_m:
                    break
            c2w_before = self.bridge.c2w(self.sim.q)
            if fine:
                planning = self.agent.decide_iter(goal)
                while True:
                    try:
                        next(planning)
                    except StopIteration as stop:
                        decision = stop.value
                        break
                    yield "simulation"
            else:
                decision = self.agent.decide(goal)
            yield "cycle"
            self._execute(decision, c2w_before)
            actions += 1
            moves += not is_zero_action(decision.action, self.config.mcts.zero_action_eps)
            dist = float(np.linalg.norm(self.sim.tcp() - goal_true))
            min_dist = min(min_dist, dist)
            yield "action"
        result = StepResult(step=step, success=dist <= self.config.threshold_m,
                            final_distance_m=dist, min_distance_m=min_dist, actions=actions,
                            memory_required=memory_required, goal_known=goal is not None,
                            decisions=actions, moves=moves, goal_unknown=unknown,
                            wm_calls=self.agent.world_model_calls - calls0,
                            contacts=self._contacts, penetration_m=self._depth)
        if self.memory is not None:
            c2w, tcp = self.bridge.c2w_tcp(self.sim.q)
            believed = goal.position if goal is not None else np.full(3, np.nan)
            self.memory.store_step(StepAnchor(step, label, believed, c2w, tcp, self.sim.q))
            if emit:
                emit(MemoryUpdated(entry="step", label=label, position=tcp, c2w=c2w,
                                   sightings=step))
        if emit:
            emit(StepEnded(step=step, success=result.success, final_distance_m=dist,
                           min_distance_m=min_dist, actions=actions, goal_known=result.goal_known,
                           contacts=self._contacts))
        if step == OCCLUDE_AFTER_STEP:
            self.sim.occlude(OCCLUDED)
        self.results.append(result)
        return result

    def iter_episode(self, *, fine: bool = True) -> Generator[str, None, EpisodeResult]:
        """The whole episode as pause points (see :meth:`iter_step`), plus ``"step"`` after
        each E3 step. Returns the episode's result."""
        for step, label, memory_required in STEPS[len(self.results):]:
            yield from self.iter_step(step, label, memory_required, fine=fine)
            yield "step"
        return self.finish()

    def _execute(self, decision: Decision, c2w_before: F64) -> None:
        execution = self.sim.execute(decision.action)
        self.actions_total += 1
        self._contacts += execution.contacts
        self._depth = max(self._depth, execution.penetration_m)
        if self._emit:
            c2w, tcp = self.bridge.c2w_tcp(execution.q_measured)
            self._emit(AnchorUpdated(action_index=self.actions_total,
                                     q_command=execution.q_command, q_measured=execution.q_measured,
                                     c2w_before=c2w_before, c2w_after=c2w, tcp=tcp,
                                     contacts=execution.contacts,
                                     penetration_m=execution.penetration_m))
        self.agent.advance(decision, execution.q_measured)

    def finish(self) -> EpisodeResult:
        """Close the episode and return its result."""
        if self._emit:
            self._emit(EpisodeEnded(
                seed=self.seed, episode=self.episode,
                success=tuple(r.success for r in self.results),
                final_distance_m=tuple(r.final_distance_m for r in self.results),
                min_distance_m=tuple(r.min_distance_m for r in self.results)))
        self.sim.close()
        close_world_model(self.world_model)
        return EpisodeResult(self.config.variant, self.seed, self.episode, tuple(self.results),
                             {k: [round(float(x), 6) for x in v]
                              for k, v in self.targets.positions.items()},
                             [[round(v, 6) for v in o.row()] for o in self.obstacles])


def run_episode(config: AgentConfig, seed: int, episode: int, *,
                scene_config: SceneConfig | None = None,
                sinks: Sequence[EventSink] = ()) -> EpisodeResult:
    """Run one whole E3 episode of ``config.variant``; events go to ``sinks``."""
    runner = EpisodeRunner(config, seed, episode, scene_config=scene_config, sinks=sinks)
    for step, label, memory_required in STEPS:
        runner.run_step(step, label, memory_required)
    return runner.finish()


