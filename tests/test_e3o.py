"""E3-O: plates in the compiled model and in the frames, placed by the rules, checked alike for
every agent, solid in physics, and reported in the results file."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from alp3d_core import AgentConfig
from alp3d_core.config import SceneConfig
from alp3d_core.e3.benchmark import run_e3, variant_configs
from alp3d_core.e3.episode import EpisodeRunner, run_episode
from alp3d_core.e3.factories import make_agent
from alp3d_core.e3.obstacles import CLEARANCE_M, sample_obstacles, task_of, task_scene
from alp3d_core.e3.protocol import STEPS, goal_parts
from alp3d_core.e3.targets import episode_rng, sample_targets
from alp3d_core.events import ActionChosen, ListSink, NodeEvaluated
from alp3d_core.events.sinks import Emitter
from alp3d_core.frames import SEG_LABELS
from alp3d_core.perception import AnchorMemory
from alp3d_core.robot import CollisionChecker, KinematicBridge, Obstacle, Simulator, build_scene
from alp3d_core.robot.obstacles import plate_distance
from alp3d_core.scorers import Goal

SCENE = task_scene("e3-o")


def _episode_with_plates(minimum: int = 1) -> tuple[int, int]:
    scene = build_scene(SCENE)
    for ep in range(20):
        targets = sample_targets(scene, 0, ep)
        if len(sample_obstacles(scene, targets).obstacles) >= minimum:
            return 0, ep
    raise AssertionError("no episode of seed 0 has plates")


def test_plates_are_in_the_model_and_in_the_frames() -> None:
    scene = build_scene(SCENE)
    assert len(scene.obstacle_geom) == 5
    assert not build_scene().obstacle_geom  # plain E3 has none
    seed, ep = _episode_with_plates()
    runner = EpisodeRunner(AgentConfig(variant="greedy-memory"), seed, ep, scene_config=SCENE)
    assert runner.obstacles
    for o, gid in zip(runner.obstacles, scene.obstacle_geom):
        assert np.allclose(runner.sim.model.geom_size[gid][:2], (o.radius, o.half))
        assert np.allclose(runner.sim.data.geom_xpos[gid], o.centre)
        axis = runner.sim.data.geom_xmat[gid].reshape(3, 3)[:, 2]
        assert abs(float(axis @ o.normal)) > 0.999
    frames = runner.sim.observe()
    seen = sum(int((f.segmentation == SEG_LABELS["obstacle"]).sum()) for f in frames.values())
    assert seen > 100, "the plates show in no camera"


def test_plates_follow_the_placement_rules() -> None:
    scene = build_scene(SCENE)
    bridge = KinematicBridge(scene)
    counts = []
    for ep in range(6):
        targets = sample_targets(scene, 0, ep, bridge)
        placed = sample_obstacles(scene, targets, bridge)
        counts.append(len(placed.obstacles))
        points = [scene.home_tcp()] + [
            np.mean([targets.positions[p] for p in goal_parts(label)], axis=0)
            for _, label, _ in STEPS]
        for o in placed.obstacles:
            start, goal = points[o.step - 1], points[o.step]
            # square to the step's straight segment, and crossing it
            assert abs(float(o.normal @ (goal - start)) / np.linalg.norm(goal - start)) > 0.999
            closest = min(plate_distance(o, start + t * (goal - start))
                          for t in np.linspace(0, 1, 201))
            assert closest == 0.0
            assert all(plate_distance(o, p) >= CLEARANCE_M - 1e-9
                       for p in [*points, *targets.positions.values()])
        again = sample_obstacles(scene, targets, bridge)
        assert [o.row() for o in again.obstacles] == [o.row() for o in placed.obstacles]
    assert sum(counts) >= 6, counts


def _plate_ahead(scene: object) -> tuple[Obstacle, np.ndarray]:
    bridge = KinematicBridge(scene)  # type: ignore[arg-type]
    tcp = bridge.tcp(scene.home_q)  # type: ignore[attr-defined]
    plate = Obstacle(tcp + np.array([0.12, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), 0.09, 0.01, 1)
    return plate, tcp + np.array([0.3, 0.0, 0.0])


@pytest.mark.parametrize("variant", ["greedy", "greedy-memory", "cem-memory", "mcts-d1",
                                     "3d-alp"])
def test_a_candidate_through_a_plate_is_blocked_for_every_agent(variant: str) -> None:
    scene = build_scene(SCENE)
    bridge = KinematicBridge(scene)
    plate, behind = _plate_ahead(scene)
    checker = CollisionChecker(scene, (plate,))
    sink = ListSink()
    cfg = dataclasses.replace(AgentConfig(variant=variant), candidates=8)
    agent, _ = make_agent(cfg, scene=scene, bridge=bridge, rng=episode_rng(0, 0, 1),
                          emitter=Emitter([sink]), memory=AnchorMemory(), collision=checker)
    agent.reset(scene.home_q)
    goal = Goal(position=behind, label="A")
    straight = bridge.dls_step(scene.home_q, behind, damping=0.05, max_step=0.6)
    assert checker.motion_collides(scene.home_q, scene.home_q + straight)
    if variant == "cem-memory":  # CEM reports only its best: check its evaluations directly
        _, scores = agent._evaluate(straight[None], goal)  # type: ignore[attr-defined]
        assert scores == [0.0]
        return
    agent.decide(goal)
    if variant.startswith("greedy"):
        choice = next(e for e in sink.events if isinstance(e, ActionChosen))
        assert choice.blocked[1] and choice.immediate[1] == 0.0  # the full DLS step
        assert choice.free_score[1] > 0.5
        assert choice.chosen != 1
    else:
        blocked = [e for e in sink.events if isinstance(e, NodeEvaluated) and e.blocked]
        assert blocked and all(e.score == 0.0 and e.free_score > 0.0 for e in blocked)
        snap = agent.snapshot()
        assert snap is not None
        assert snap.blocked[blocked[0].node]
        # a blocked node is never expanded: the arm cannot get there
        assert not any(snap.parent[j] in {e.node for e in blocked} for j in range(snap.size))


def test_the_arm_stops_at_a_plate() -> None:
    scene = build_scene(SCENE)
    bridge = KinematicBridge(scene)
    plate, behind = _plate_ahead(scene)
    sim = Simulator(scene, sample_targets(scene, 0, 0).positions)
    sim.place_obstacles((plate,))
    q_goal, _ = bridge.solve_ik(behind, scene.home_q)
    contacts, depth = 0, 0.0
    for _ in range(3):
        e = sim.execute(np.clip(q_goal - sim.q, -0.6, 0.6))
        contacts += e.contacts
        depth = max(depth, e.penetration_m)
    assert contacts > 0
    assert depth <= 0.005
    assert float((sim.tcp() - plate.centre) @ plate.normal) < 0.0  # still on the near side


def test_a_short_episode_never_sinks_into_a_plate() -> None:
    seed, ep = _episode_with_plates(2)
    cfg = dataclasses.replace(AgentConfig(variant="greedy-memory"), actions_per_step=4)
    result = run_episode(cfg, seed, ep, scene_config=SCENE)
    assert result.obstacles
    assert all(s.penetration_m <= 0.005 for s in result.steps)


def test_results_file_names_the_task_and_the_plates(tmp_path: object) -> None:
    import json  # noqa: PLC0415

    from alp3d_viz.live.failures import load_failures, results_scene  # noqa: PLC0415 - viz

    seed, ep = _episode_with_plates()
    configs = variant_configs(dataclasses.replace(AgentConfig(), actions_per_step=3),
                              ["greedy-memory", "3d-alp"])
    doc = run_e3(configs, seeds=[seed], episodes=ep + 1, scene_config=SCENE)
    assert doc["config"]["task"] == "e3-o" and task_of(SceneConfig()) == "e3"
    for s in doc["variants"].values():
        assert s["episodes"][ep]["obstacles"]
        assert "blocked_sr" in s["obstacles"] and "overall_sr" in s
    # Its failures replay on E3-O: the debugger takes the scene from the file.
    path = tmp_path / "e3o.json"  # type: ignore[operator]
    path.write_text(json.dumps(doc))
    failures, _ = load_failures(path)
    assert failures and results_scene(path) == SCENE
    plain = run_e3(configs, seeds=[seed], episodes=1)
    assert plain["config"]["task"] == "e3"
    assert "obstacles" not in plain["variants"]["3d-alp"]


def test_a_recording_keeps_the_plates_and_the_blocked_nodes(tmp_path: object) -> None:
    from alp3d_core.events import EpisodeStarted  # noqa: PLC0415 - with the viz below
    from alp3d_core.planning.replay import TreeRebuilder  # noqa: PLC0415
    from alp3d_viz.record.recorder import record_episodes  # noqa: PLC0415 - the viz extra
    from alp3d_viz.record.rrd_io import read_events  # noqa: PLC0415

    seed, ep = _episode_with_plates()
    out = tmp_path / "e3o.rrd"  # type: ignore[operator]
    cfg = dataclasses.replace(AgentConfig(), actions_per_step=2)
    record_episodes(cfg, seed=seed, episodes=[ep], out=out, frames=False, imagined_every=0,
                    progress=False, scene_config=SCENE)
    events = read_events(out)
    started = next(e for e in events if isinstance(e, EpisodeStarted))
    live = EpisodeRunner(cfg, seed, ep, scene_config=SCENE)
    assert started.obstacles == tuple(o.row() for o in live.obstacles)
    rebuilt = TreeRebuilder()
    blocked_seen = 0
    for e in events:
        rebuilt.handle(e)
        if isinstance(e, NodeEvaluated) and e.blocked:
            blocked_seen += 1
    snap = rebuilt.snapshot()
    assert snap is not None
    for step, label, memory in STEPS:  # the same episode, unrecorded
        live.run_step(step, label, memory)
    mine = live.tree_snapshot()
    assert mine is not None and blocked_seen > 0
    assert np.array_equal(mine.blocked, snap.blocked)
