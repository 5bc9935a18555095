"""A learned latent world model (the paper's Phase 2, §5), with the anchor blend of Eq. 2.

* **Encoder** ``Enc``: a small CNN from a 32x32 wrist-camera RGB frame to a latent z (D=32).
* **Predictor**: an MLP from (reference latent, reference c2w, query c2w) to the change of
  latent from the reference to the query pose (a residual, so the reference frame matters and
  errors grow with the distance from it). ``render(c2w)`` returns a
  :class:`~alp3d_core.frames.Frame` whose ``latent`` is that prediction; ``render_batch``
  predicts a batch of candidate poses in one call.
* **Training** (self-supervised, joint-embedding): frames rendered by the MuJoCo world model
  at sampled wrist poses in E3 scenes. The predictor must match the encoder's latent of the
  query frame (MSE, the target detached, as in JEPA); against collapse, a VICReg variance
  term keeps every latent dimension's batch std near 1 and a covariance term decorrelates
  them. VICReg was chosen over an EMA target network because it needs no second network or
  schedule and its collapse guard is explicit and measurable (the std term).
* **Anchor blend** (Eq. 2): after each physical action ``z_ref <- a * Enc(I_real) +
  (1 - a) * z_ref`` with a = 0.7, and the reference pose becomes the real wrist pose.
* **Latent scorer**: cosine similarity of a node's latent and the goal's latent, mapped to
  [0, 1]. The goal latent is predicted at the node's camera orientation moved so that its TCP
  sits at the goal, so for memory steps it comes from the anchor memory's position alone.

The world model sees only real wrist frames through ``observe``; it never reads the
simulator's state. Torch is an optional dependency (the ``latent`` extra).
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from alp3d_core.errors import Alp3dError, ConfigError
from alp3d_core.frames import Frame
from alp3d_core.scene import E3Scene

__all__ = ["CHECKPOINT", "LatentConfig", "LatentScorer", "LatentWorldModel", "RealLatent",
           "blend", "cosine", "load_latent_world_model", "train_latent"]

CHECKPOINT = Path(__file__).with_name("latent_wm.pt")
F64 = NDArray[np.float64]


def _torch() -> Any:
    try:
        import torch
    except ImportError:
        raise Alp3dError("the latent world model needs torch: pip install 'alp3d[latent]' "
                         "(or pip install torch==2.13.0 for a CPU build)") from None
    torch.set_num_threads(max(1, min(2, torch.get_num_threads())))
    return torch


@dataclass(frozen=True, slots=True)
class LatentConfig:
    """Sizes and training settings of the latent world model."""

    image_size: int = 32  # wrist frames are rendered at this square size for the encoder
    latent_dim: int = 32
    channels: int = 16
    hidden: int = 256
    alpha: float = 0.7  # paper Eq. 2: weight of the real frame in the anchor blend
    steps: int = 1500
    batch: int = 128
    lr: float = 2e-3
    scenes: int = 40  # E3 scenes (target layouts) to render training frames in
    poses_per_scene: int = 40
    var_weight: float = 1.0  # VICReg variance term
    cov_weight: float = 0.04  # VICReg covariance term
    seed: int = 0

    def __post_init__(self) -> None:
        if not 0.0 < self.alpha <= 1.0:
            raise ConfigError("LatentConfig", "alpha", self.alpha, "a number in (0, 1]")
        for name in ("image_size", "latent_dim", "channels", "hidden", "steps", "batch",
                     "scenes", "poses_per_scene"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ConfigError("LatentConfig", name, v, "an integer >= 1")


def blend(z_real: NDArray[np.float32], z_ref: NDArray[np.float32],
          alpha: float) -> NDArray[np.float32]:
    """Paper Eq. 2: ``alpha * z_real + (1 - alpha) * z_ref``."""
    return (alpha * z_real + (1.0 - alpha) * z_ref).astype(np.float32)


def _pose_features(c2w: Any) -> Any:
    """(N, 4, 4) -> (N, 12): rotation and translation of the camera pose."""
    return c2w[:, :3, :4].reshape(c2w.shape[0], 12)


def _build(cfg: LatentConfig) -> tuple[Any, Any]:
    torch = _torch()
    nn = torch.nn
    c = cfg.channels
    encoder = nn.Sequential(
        nn.Conv2d(3, c, 4, stride=2, padding=1), nn.GELU(),
        nn.Conv2d(c, 2 * c, 4, stride=2, padding=1), nn.GELU(),
        nn.Conv2d(2 * c, 2 * c, 4, stride=2, padding=1), nn.GELU(),
        nn.Flatten(), nn.Linear(2 * c * (cfg.image_size // 8) ** 2, cfg.latent_dim))
    predictor = nn.Sequential(
        nn.Linear(cfg.latent_dim + 24, cfg.hidden), nn.GELU(),
        nn.Linear(cfg.hidden, cfg.hidden), nn.GELU(),
        nn.Linear(cfg.hidden, cfg.latent_dim))
    return encoder, predictor


def cosine(z: NDArray[np.float32], others: NDArray[np.float32]) -> NDArray[np.float32]:
    """Cosine similarity of (..., D) latents ``z`` and ``others`` (broadcast), in [-1, 1]."""
    num = np.sum(z * others, axis=-1)
    return num / (np.linalg.norm(z, axis=-1) * np.linalg.norm(others, axis=-1) + 1e-8)


@dataclass(frozen=True, slots=True)
class RealLatent:
    """A real wrist frame the model was anchored on, with its encoding (for lookups: the
    debugger shows the real frame whose latent is nearest a node's predicted one)."""

    observation: int  # 0 for the first real frame of the episode, then one per action
    c2w: F64  # (4, 4) where the wrist camera was
    z: NDArray[np.float32]  # (D,) Enc(I_real)
    rgb: NDArray[np.uint8]  # (H, W, 3) the real frame


class LatentWorldModel:
    """``render(c2w) -> Frame`` with a predicted latent, anchored by real wrist frames."""

    history_size = 512  # real frames kept for lookups: an E3 episode has about 55

    def __init__(self, scene: E3Scene, encoder: Any, predictor: Any, cfg: LatentConfig,
                 *, alpha: float | None = None) -> None:
        self.scene, self.encoder, self.predictor, self.cfg = scene, encoder, predictor, cfg
        self.alpha = cfg.alpha if alpha is None else alpha
        self.encoder.eval()
        self.predictor.eval()
        self._p_ct = scene.T_cam_tcp[:3, 3].copy()
        self.history: deque[RealLatent] = deque(maxlen=self.history_size)
        self.z_ref: NDArray[np.float32]
        self.c2w_ref: F64
        self.anchored: bool
        self.reset()

    def reset(self) -> None:
        """Forget the reference and the real frames kept (a new episode)."""
        self.z_ref = np.zeros(self.cfg.latent_dim, np.float32)
        self.c2w_ref = np.eye(4)
        self.anchored = False
        self.history.clear()

    # -- encoding ----------------------------------------------------------------------------
    def encode(self, rgb: NDArray[np.uint8]) -> NDArray[np.float32]:
        """Enc: (H, W, 3) uint8 -> (D,) latent (the frame is resized to the model's size)."""
        torch = _torch()
        x = _resize(rgb, self.cfg.image_size)
        with torch.no_grad():
            t = torch.from_numpy(x).permute(2, 0, 1)[None].float() / 255.0
            return self.encoder(t)[0].numpy().astype(np.float32)

    def predict(self, c2ws: F64) -> NDArray[np.float32]:
        """(N, 4, 4) query poses -> (N, D) predicted latents from the reference."""
        torch = _torch()
        n = c2ws.shape[0]
        with torch.no_grad():
            zr = torch.from_numpy(np.tile(self.z_ref, (n, 1)))
            pr = torch.from_numpy(np.tile(_pose_features(self.c2w_ref[None]), (n, 1))).float()
            pq = torch.from_numpy(_pose_features(c2ws)).float()
            return (zr + self.predictor(torch.cat([zr, pr, pq], dim=1))).numpy().astype(
                np.float32)

    # -- the world-model protocol --------------------------------------------------------------
    def render(self, c2w: F64) -> Frame:
        """A latent-only frame at c2w (4, 4)."""
        return self.render_batch(np.asarray(c2w, np.float64)[None])[0]

    def render_batch(self, c2ws: F64) -> list[Frame]:
        """Latent frames for (N, 4, 4) poses, predicted in one call."""
        z = self.predict(c2ws)
        tcps = np.einsum("nij,j->ni", c2ws[:, :3, :3], self._p_ct) + c2ws[:, :3, 3]
        return [Frame(c2w=c, tcp=t, latent=zi) for c, t, zi in zip(c2ws, tcps, z)]

    def observe(self, real_frames: Mapping[str, Frame],
                belief: Mapping[str, F64]) -> None:
        """Anchor on the real wrist frame: Eq. 2, and the reference pose becomes the real one."""
        del belief
        wrist = real_frames.get("wrist")
        if wrist is None or wrist.rgb is None:
            raise Alp3dError("the latent world model needs the real wrist RGB frame")
        self.anchor_on(wrist.rgb, wrist.c2w)

    def anchor_on(self, rgb: NDArray[np.uint8], c2w: F64) -> None:
        """Eq. 2 for one real wrist frame (H, W, 3) seen from c2w (4, 4); the first frame of
        an episode anchors directly. Also replays a recording's wrist frames."""
        z_real = self.encode(rgb)
        self.z_ref = z_real if not self.anchored else blend(z_real, self.z_ref, self.alpha)
        self.c2w_ref = np.array(c2w, dtype=np.float64)
        self.anchored = True
        n = self.history[-1].observation + 1 if self.history else 0
        self.history.append(RealLatent(n, self.c2w_ref, z_real, rgb.copy()))

    # -- reading the latent space --------------------------------------------------------------
    def goal_similarity(self, z: NDArray[np.float32], c2w: F64, tcp: F64,
                        goal_position: F64) -> NDArray[np.float64]:
        """``(1 + cos(z, z_goal)) / 2`` in [0, 1] for (N, D) latents at (N, 4, 4) poses whose
        TCPs are (N, 3): the goal latent of each is predicted at its own camera orientation
        moved so that its TCP sits at the goal (3,). This is what :class:`LatentScorer`
        scores."""
        at_goal = np.array(c2w, dtype=np.float64)
        at_goal[:, :3, 3] += np.asarray(goal_position) - tcp
        sim = np.clip((cosine(z, self.predict(at_goal)) + 1.0) / 2.0, 0.0, 1.0)
        return sim.astype(np.float64)

    def nearest_real(self, z: NDArray[np.float32]) -> tuple[RealLatent, float] | None:
        """The real frame of this episode whose latent is nearest ``z`` (D,) by cosine
        similarity, with that similarity; None before the first real frame."""
        if not self.history:
            return None
        sims = cosine(z[None], np.stack([h.z for h in self.history]))
        best = int(np.argmax(sims))
        return self.history[best], float(sims[best])

    wants_real_rgb = True


class LatentScorer:
    """``(1 + cos(z_node, z_goal)) / 2``: latent similarity to the goal, in [0, 1].

    The goal latent of a node is predicted at the node's own camera orientation moved so that
    its TCP sits at the goal: the two latents then differ by where the camera is, not by
    where it looks, so their similarity measures the distance to the goal in latent space.
    """

    needs_pixels = False

    def __init__(self, world_model: Any) -> None:
        if not isinstance(world_model, LatentWorldModel):
            raise ConfigError("AgentConfig", "scorer", "latent",
                              "used with world_model='latent'")
        self.world_model = world_model

    def score(self, frame: Frame, goal: Any) -> float:
        """Similarity of the frame's latent to the goal's."""
        return self.score_batch([frame], goal)[0]

    def score_batch(self, frames: list[Frame], goal: Any) -> list[float]:
        """Similarities of many frames at once."""
        if any(f.latent is None for f in frames):
            raise Alp3dError("LatentScorer needs frames with a latent (world_model='latent')")
        z = np.stack([f.latent for f in frames])  # type: ignore[misc]
        c2w = np.stack([f.c2w for f in frames])
        tcp = np.stack([f.tcp for f in frames])
        return self.world_model.goal_similarity(z, c2w, tcp, goal.position).tolist()


def _resize(rgb: NDArray[np.uint8], size: int) -> NDArray[np.uint8]:
    h, w = rgb.shape[:2]
    rows = (np.arange(size) * h // size).astype(int)
    cols = (np.arange(size) * w // size).astype(int)
    return np.ascontiguousarray(rgb[rows][:, cols])


# -- data and training -------------------------------------------------------------------------
def render_dataset(scene: E3Scene, cfg: LatentConfig, *, scenes: int, seed: int,
                   progress: Callable[[int, int], None] | None = None
                   ) -> tuple[NDArray[np.uint8], F64, NDArray[np.int64]]:
    """(images (N, S, S, 3), poses (N, 4, 4), scene ids (N,)) rendered by the MuJoCo world
    model at wrist poses of random arm configurations, in E3 scenes of random targets."""
    from alp3d_core.bridge import KinematicBridge
    from alp3d_core.targets import sample_targets
    from alp3d_core.world_models import MuJoCoWorldModel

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
    torch = _torch()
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
    torch = _torch()
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    imgs, poses, ids = render_dataset(scene, cfg, scenes=cfg.scenes, seed=cfg.seed,
                                      progress=data_progress)
    val_scenes = max(1, cfg.scenes // 8)
    val = ids >= cfg.scenes - val_scenes
    t_imgs = torch.from_numpy(imgs).permute(0, 3, 1, 2).float() / 255.0
    t_poses = torch.from_numpy(_pose_features(poses)).float()
    encoder, predictor = _build(cfg)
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


def save_checkpoint(path: Path, encoder: Any, predictor: Any, cfg: LatentConfig,
                    info: Mapping[str, Any]) -> None:
    """Weights, config and a digest in one file."""
    torch = _torch()
    buf = io.BytesIO()
    torch.save({"encoder": encoder.state_dict(), "predictor": predictor.state_dict()}, buf)
    weights = buf.getvalue()
    header = {"format": "alp3d-latent-1", "config": dataclasses.asdict(cfg),
              "sha256": hashlib.sha256(weights).hexdigest(),
              "history": list(info.get("history", []))[-5:]}
    blob = json.dumps(header).encode()
    path.write_bytes(len(blob).to_bytes(8, "little") + blob + weights)


def load_checkpoint(path: Path) -> tuple[Any, Any, LatentConfig, dict[str, Any]]:
    """(encoder, predictor, config, header); a clear error for a missing, corrupt or
    mismatched file."""
    torch = _torch()
    if not path.is_file():
        raise Alp3dError(f"latent checkpoint {path} is missing; run `alp3d train-wm --out "
                         f"{path}`")
    data = path.read_bytes()
    try:
        n = int.from_bytes(data[:8], "little")
        header = json.loads(data[8:8 + n])
        weights = data[8 + n:]
    except (ValueError, UnicodeDecodeError) as exc:
        raise Alp3dError(f"latent checkpoint {path} is corrupt (no readable header: {exc})") \
            from None
    if not isinstance(header, dict) or header.get("format") != "alp3d-latent-1":
        raise Alp3dError(f"latent checkpoint {path} is not an alp3d latent model "
                         "(format alp3d-latent-1 expected)")
    if hashlib.sha256(weights).hexdigest() != header.get("sha256"):
        raise Alp3dError(f"latent checkpoint {path} is corrupt (its weights do not match the "
                         "digest in its header)")
    try:
        cfg = LatentConfig(**header["config"])
    except (TypeError, ConfigError) as exc:
        raise Alp3dError(f"latent checkpoint {path} has a config this version cannot use: "
                         f"{exc}") from None
    encoder, predictor = _build(cfg)
    state = torch.load(io.BytesIO(weights), map_location="cpu", weights_only=True)
    try:
        encoder.load_state_dict(state["encoder"])
        predictor.load_state_dict(state["predictor"])
    except (RuntimeError, KeyError) as exc:
        raise Alp3dError(f"latent checkpoint {path} does not match its config: "
                         f"{str(exc).splitlines()[0]}") from None
    return encoder, predictor, cfg, header


def load_latent_world_model(scene: E3Scene, path: Path | None = None,
                            alpha: float | None = None) -> LatentWorldModel:
    """The shipped (or given) latent world model."""
    encoder, predictor, cfg, _ = load_checkpoint(path or CHECKPOINT)
    return LatentWorldModel(scene, encoder, predictor, cfg, alpha=alpha)


def calibration_traces(episodes: int, seed: int) -> list[list[tuple[F64, NDArray[np.uint8]]]]:
    """Real wrist frames (c2w, RGB) at every decision point of held-out E3 episodes, driven by
    the 3d-alp agent on the geometric oracle."""
    from alp3d_core.config import AgentConfig
    from alp3d_core.episode import STEPS, EpisodeRunner
    from alp3d_core.events import Event, RealFrame

    traces = []
    for ep in range(episodes):
        trace: list[tuple[F64, NDArray[np.uint8]]] = []

        class _Wrist:
            wants_frames = True

            def __init__(self, into: list[tuple[F64, NDArray[np.uint8]]]) -> None:
                self.into = into

            def handle(self, e: Event) -> None:
                if isinstance(e, RealFrame) and e.camera == "wrist" and e.rgb is not None:
                    self.into.append((e.c2w.copy(), e.rgb.copy()))

        runner = EpisodeRunner(AgentConfig(), 20_000 + seed, ep, sinks=[_Wrist(trace)])
        for st in STEPS:
            runner.run_step(*st)
        runner.finish()
        traces.append(trace)
    return traces


def drift_at_step5(wm: LatentWorldModel, traces: list[list[tuple[F64, NDArray[np.uint8]]]],
                   alpha: float | None) -> float:
    """Anchor drift at the end of step 5: the latent predicted for the last real wrist pose,
    from the reference kept along the trajectory (blended with ``alpha``, or the first frame
    alone when None), against the encoder's latent of the real frame there (relative L2)."""
    errors = []
    for trace in traces:
        z0 = wm.encode(trace[0][1])
        wm.z_ref, wm.c2w_ref = z0, trace[0][0]
        for c2w, rgb in trace[1:-1]:
            if alpha is not None:
                wm.z_ref, wm.c2w_ref = blend(wm.encode(rgb), wm.z_ref, alpha), c2w
        c2w_end, rgb_end = trace[-1]
        pred = wm.predict(c2w_end[None])[0]
        true = wm.encode(rgb_end)
        errors.append(float(np.linalg.norm(pred - true) / (np.linalg.norm(true) + 1e-8)))
    return float(np.mean(errors))
