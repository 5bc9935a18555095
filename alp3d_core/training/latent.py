"""Training the latent world model: frames rendered by the MuJoCo world model at sampled wrist
poses in E3 scenes, a JEPA-style prediction loss with VICReg terms against collapse."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from alp3d_core.e3.targets import sample_targets
from alp3d_core.robot.bridge import KinematicBridge
from alp3d_core.robot.scene import E3Scene
from alp3d_core.world_models.latent.checkpoint import save_checkpoint
from alp3d_core.world_models.latent.model import (
    LatentConfig,
    build_networks,
    pose_features,
    torch_module,
)
from alp3d_core.world_models.mujoco_render import MuJoCoWorldModel

__all__ = ["render_dataset", "train_latent"]

F64 = NDArray[np.float64]


def render_dataset(scene: E3Scene, cfg: LatentConfig, *, scenes: int, seed: int,
                   progress: Callable[[int, int], None] | None = None
                   ) -> tuple[NDArray[np.uint8], F64, NDArray[np.int64]]:
    """(images (N, S, S, 3), poses (N, 4, 4), scene ids (N,)) rendered by the MuJoCo world
    model at wrist poses of random arm configurations, in E3 scenes of random targets."""
    bridge = KinematicBridge(scene)
    wm = MuJoCoWorldModel(scene, hw=(cfg.image_size, cfg.image_size), depth=False,
                          segmentation=False)
    rng = np.random.default_rng(seed)
    imgs, poses, ids = [], [], []
    for s in range(scenes):
        wm.set_belief(sample_targets(scene, 10_000 + seed, s, bridge).positions)
        for _ in range(cfg.poses_per_scene):
            q = bridge.clip(scene.home_q + rng.normal(0.0, 0.35, 7))
            c2w = bridge.c2w(q)
            f = wm.render(c2w)
            assert f.rgb is not None
            imgs.append(f.rgb)
            poses.append(c2w)
            ids.append(s)
        if progress:
            progress(s + 1, scenes)
    return np.stack(imgs), np.stack(poses), np.array(ids)


def _loss(encoder: Any, predictor: Any, imgs: Any, poses: Any, idx_ref: NDArray[np.int64],
          idx_q: NDArray[np.int64], cfg: LatentConfig) -> Any:
    torch = torch_module()
    z_ref = encoder(imgs[idx_ref])
    z_q = encoder(imgs[idx_q])
    inp = torch.cat([z_ref, poses[idx_ref], poses[idx_q]], dim=1)
    pred = z_ref + predictor(inp)  # a residual: the reference carries what the pose cannot
    mse = ((pred - z_q.detach()) ** 2).mean()
    z = torch.cat([z_ref, z_q])
    std = torch.sqrt(z.var(dim=0) + 1e-4)
    var = torch.relu(1.0 - std).mean()
    zc = z - z.mean(dim=0)
    cov = (zc.T @ zc) / (z.shape[0] - 1)
    off = cov - torch.diag(torch.diag(cov))
    return mse + cfg.var_weight * var + cfg.cov_weight * (off**2).sum() / z.shape[1], mse


def _pairs(ids: NDArray[np.int64], n: int, rng: np.random.Generator
           ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    a = rng.integers(0, len(ids), n)
    same = [np.nonzero(ids == ids[i])[0] for i in a]
    b = np.array([rng.choice(s) for s in same])
    return a, b


def train_latent(scene: E3Scene, cfg: LatentConfig, *, out: Path | None = None,
                 progress: Callable[[int, int, float, float], None] | None = None,
                 data_progress: Callable[[int, int], None] | None = None) -> dict[str, Any]:
    """Train encoder and predictor; returns losses (and writes a checkpoint to ``out``)."""
    torch = torch_module()
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    imgs, poses, ids = render_dataset(scene, cfg, scenes=cfg.scenes, seed=cfg.seed,
                                      progress=data_progress)
    val_scenes = max(1, cfg.scenes // 8)
    val = ids >= cfg.scenes - val_scenes
    t_imgs = torch.from_numpy(imgs).permute(0, 3, 1, 2).float() / 255.0
    t_poses = torch.from_numpy(pose_features(poses)).float()
    encoder, predictor = build_networks(cfg)
    opt = torch.optim.AdamW(list(encoder.parameters()) + list(predictor.parameters()), lr=cfg.lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, cfg.steps)
    # Held-out scenes for validation; pairs are drawn within one scene.
    train_index = np.nonzero(~val)[0]
    val_index = np.nonzero(val)[0] if val.any() else np.arange(len(ids))
    va_a, va_b = _pairs(ids[val_index], 256, np.random.default_rng(1))
    va_a, va_b = val_index[va_a], val_index[va_b]
    history = []
    for step in range(cfg.steps):
        a, b = _pairs(ids[train_index], cfg.batch, rng)
        a, b = train_index[a], train_index[b]
        loss, mse = _loss(encoder, predictor, t_imgs, t_poses, a, b, cfg)
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        if step % 50 == 0 or step == cfg.steps - 1:
            with torch.no_grad():
                _, vmse = _loss(encoder, predictor, t_imgs, t_poses, va_a, va_b, cfg)
                z = encoder(t_imgs[val_index])
                spread = float(z.std(dim=0).mean())
                # Prediction error relative to the latents' own variance: 1 means no better
                # than predicting the mean latent, 0 is perfect; unlike the raw MSE it cannot
                # look good through collapse.
                rel = float(vmse) / max(float(z.var(dim=0).mean()), 1e-8)
            history.append({"step": step, "loss": float(loss.detach()),
                            "mse": float(mse.detach()), "val_mse": float(vmse),
                            "val_rel_error": rel, "latent_std": spread})
            if progress:
                progress(step + 1, cfg.steps, float(loss.detach()), rel)
    result = {"history": history, "config": dataclasses.asdict(cfg)}
    if out is not None:
        save_checkpoint(out, encoder, predictor, cfg, result)
    result["encoder"], result["predictor"] = encoder, predictor
    return result
