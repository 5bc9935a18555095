"""The latent world model: training lowers the loss, checkpoints round-trip and are checked,
the world-model contract holds, Eq. 2 is applied exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("torch")

from alp3d_core import Alp3dError, build_scene, check_world_model
from alp3d_core.bridge import KinematicBridge
from alp3d_core.frames import Frame
from alp3d_core.latent import (
    CHECKPOINT,
    LatentConfig,
    LatentScorer,
    LatentWorldModel,
    blend,
    load_checkpoint,
    load_latent_world_model,
    train_latent,
)
from alp3d_core.scorers import Goal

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
    import torch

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
