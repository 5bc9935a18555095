"""The latent world model: training lowers the loss, checkpoints round-trip and are checked,
the world-model contract holds, Eq. 2 is applied exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from alp3d_core import STEPS, AgentConfig, Alp3dError, MCTSConfig, build_scene, check_world_model
from alp3d_core.e3.episode import EpisodeRunner
from alp3d_core.events import AnchorUpdated, BaseSink
from alp3d_core.frames import Frame
from alp3d_core.robot.bridge import KinematicBridge
from alp3d_core.scorers import Goal, LatentScorer
from alp3d_core.training.latent import train_latent
from alp3d_core.world_models.latent import (
    CHECKPOINT,
    LatentConfig,
    LatentWorldModel,
    blend,
    load_checkpoint,
    load_latent_world_model,
)
from alp3d_viz.live.app import LiveApp
from alp3d_viz.record.rerun_sink import RerunSink
from alp3d_viz.record.rrd_io import read_events
from alp3d_viz.session import RecordedSession
from tests.browser import free_port

torch = pytest.importorskip("torch")

TINY = LatentConfig(steps=100, batch=32, scenes=4, poses_per_scene=12)


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("wm") / "tiny.pt"
    return out, train_latent(build_scene(), TINY, out=out)


def test_training_lowers_the_loss(trained) -> None:
    _, result = trained
    h = result["history"]
    assert h[-1]["loss"] < 0.95 * h[0]["loss"]
    assert h[-1]["latent_std"] > h[0]["latent_std"]  # the collapse guard spreads the latents


def test_checkpoint_round_trips(trained) -> None:
    path, result = trained
    enc, _, cfg, header = load_checkpoint(path)
    assert cfg == TINY and header["format"] == "alp3d-latent-1"
    for a, b in zip(enc.state_dict().values(), result["encoder"].state_dict().values()):
        assert torch.equal(a, b)


def test_corrupt_and_missing_checkpoints_are_refused(trained, tmp_path: Path) -> None:
    path, _ = trained
    data = bytearray(path.read_bytes())
    data[-10] ^= 0xFF
    bad = tmp_path / "bad.pt"
    bad.write_bytes(bytes(data))
    with pytest.raises(Alp3dError, match="corrupt"):
        load_checkpoint(bad)
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"\x05\x00\x00\x00\x00\x00\x00\x00hello")
    with pytest.raises(Alp3dError, match=r"corrupt|not an alp3d"):
        load_checkpoint(junk)
    with pytest.raises(Alp3dError, match="missing"):
        load_checkpoint(tmp_path / "none.pt")


def test_shipped_checkpoint_obeys_the_world_model_contract() -> None:
    scene = build_scene()
    bridge = KinematicBridge(scene)
    assert CHECKPOINT.stat().st_size <= 20 * 2**20
    wm = load_latent_world_model(scene)
    poses = [bridge.c2w(scene.home_q), bridge.c2w(bridge.clip(scene.home_q + 0.2))]
    check_world_model(wm, poses)
    frames = wm.render_batch(np.stack(poses))
    assert all(f.latent is not None and f.latent.shape == (wm.cfg.latent_dim,) for f in frames)
    scores = LatentScorer(wm).score_batch(frames, Goal(position=np.array([0.4, 0.1, 0.3])))
    assert all(0.0 <= s <= 1.0 for s in scores)


def test_anchor_blend_is_equation_2(trained) -> None:
    path, _ = trained
    scene = build_scene()
    enc, pred, cfg, _ = load_checkpoint(path)
    wm = LatentWorldModel(scene, enc, pred, cfg, alpha=0.7)
    rng = np.random.default_rng(0)
    img1 = rng.integers(0, 255, (120, 160, 3), dtype=np.uint8)
    img2 = rng.integers(0, 255, (120, 160, 3), dtype=np.uint8)
    frame = lambda img: {"wrist": Frame(c2w=np.eye(4), tcp=np.zeros(3), rgb=img)}  # noqa: E731
    wm.observe(frame(img1), {})
    z1 = wm.z_ref.copy()
    np.testing.assert_array_equal(z1, wm.encode(img1))  # the first frame anchors directly
    wm.observe(frame(img2), {})
    np.testing.assert_allclose(wm.z_ref, 0.7 * wm.encode(img2) + 0.3 * z1, rtol=1e-6)
    np.testing.assert_allclose(blend(np.ones(3, np.float32), np.zeros(3, np.float32), 0.7),
                               np.full(3, 0.7, np.float32))


def test_real_frames_are_kept_for_the_nearest_frame_lookup(trained) -> None:
    path, _ = trained
    scene = build_scene()
    bridge = KinematicBridge(scene)
    enc, pred, cfg, _ = load_checkpoint(path)
    wm = LatentWorldModel(scene, enc, pred, cfg)
    assert wm.nearest_real(np.ones(cfg.latent_dim, np.float32)) is None
    rng = np.random.default_rng(1)
    imgs = [rng.integers(0, 255, (120, 160, 3), dtype=np.uint8) for _ in range(3)]
    poses = [bridge.c2w(bridge.clip(scene.home_q + d)) for d in (0.0, 0.1, 0.2)]
    for img, c2w in zip(imgs, poses):
        wm.observe({"wrist": Frame(c2w=c2w, tcp=np.zeros(3), rgb=img)}, {})
    assert [h.observation for h in wm.history] == [0, 1, 2]
    for h, img, c2w in zip(wm.history, imgs, poses):
        np.testing.assert_array_equal(h.rgb, img)
        np.testing.assert_array_equal(h.c2w, c2w)
        found = wm.nearest_real(wm.encode(img))
        assert found is not None and found[0] is h and found[1] == pytest.approx(1.0, abs=1e-5)
    # the scorer's value is the world model's goal similarity, for the same node
    frames = wm.render_batch(np.stack(poses))
    goal = Goal(position=np.array([0.4, 0.1, 0.3]))
    sims = wm.goal_similarity(np.stack([f.latent for f in frames]), np.stack(poses),
                              np.stack([f.tcp for f in frames]), goal.position)
    assert LatentScorer(wm).score_batch(frames, goal) == sims.tolist()


class _AnchorProbe(BaseSink):
    """The agent's latent reference after every physical action (the ground truth)."""

    wants_frames = False

    def __init__(self) -> None:
        self.runner = None
        self.z_refs: list[np.ndarray] = []

    def handle(self, event: object) -> None:

        if isinstance(event, AnchorUpdated) and self.runner is not None:
            self.z_refs.append(self.runner.world_model.z_ref.copy())


def test_inspector_reads_the_latent_space_live_and_recorded(tmp_path: Path) -> None:


    cfg = AgentConfig(world_model="latent", scorer="latent", actions_per_step=3,
                      mcts=MCTSConfig(budget_sims=16))
    # Recorded: the reference rebuilt from the recorded wrist frames is the agent's own.
    out = tmp_path / "latent.rrd"
    rec = rr.RecordingStream("alp3d", recording_id="latent")
    rec.save(str(out))
    sink, probe = RerunSink(rec, imagined_every=0), _AnchorProbe()
    runner = EpisodeRunner(cfg, 0, 0, sinks=[sink, probe])
    probe.runner = runner
    for step in STEPS[:2]:
        runner.run_step(*step)
    runner.finish()
    sink.close()
    session = RecordedSession(read_events(out))
    try:
        assert session.latent_model() is None  # nothing replayed yet: no reference
        for z_ref in probe.z_refs:
            session.step("action")
            np.testing.assert_array_equal(session.latent_model().z_ref, z_ref)
        session.step_back("action")
        np.testing.assert_array_equal(session.latent_model().z_ref, probe.z_refs[-2])
    finally:
        session.close()

    # Live: the inspector shows a node's similarity to the goal and the nearest real frame.
    app = LiveApp(cfg, port=free_port(), start_playing=False)
    try:
        app.session.step("cycle")
        assert app.session.wait_for(lambda s: s.cycles >= 1 and s.last_point == "cycle")
        app.redraw(force=True)
        _, snap = app.session.snapshot()
        node = int(snap.children(snap.root)[0])
        app.select_node(node)
        text = app.inspect_tab.text.content
        assert "similarity to the goal" in text and "nearest real frame" in text, text
        wm = app.session.latent_model()
        z = wm.predict(snap.c2w[node][None])[0]
        real, cos = wm.nearest_real(z)
        assert f"cosine {cos:.4f}" in text
        # with the latent scorer, the similarity shown is the node's score
        _, ep, _ = app.view.read()
        sim = wm.goal_similarity(z[None], snap.c2w[node][None], snap.tcp[node][None],
                                 ep.planning_goal)[0]
        assert sim == pytest.approx(float(snap.score[node]), abs=1e-6)
        assert f"| similarity to the goal | {sim:.4f} |" in text
        nearest = app.inspect_tab.nearest
        assert nearest.visible and nearest.image.shape == real.rgb.shape
    finally:
        app.close()
