"""A learned latent world model (the paper's Phase 2, §5), with the anchor blend of Eq. 2.

* **Encoder** ``Enc``: a small CNN from a 32x32 wrist-camera RGB frame to a latent z (D=32).
* **Predictor**: an MLP from (reference latent, reference c2w, query c2w) to the change of
  latent from the reference to the query pose (a residual, so the reference frame matters and
  errors grow with the distance from it). ``render(c2w)`` returns a
  :class:`~alp3d_core.frames.Frame` whose ``latent`` is that prediction; ``render_batch``
  predicts a batch of candidate poses in one call.
* **Training** (:mod:`alp3d_core.training.latent`; self-supervised, joint-embedding): frames
  rendered by the MuJoCo world model at sampled wrist poses in E3 scenes. The predictor must
  match the encoder's latent of the query frame (MSE, the target detached, as in JEPA); against
  collapse, a VICReg variance term keeps every latent dimension's batch std near 1 and a
  covariance term decorrelates them. VICReg was chosen over an EMA target network because it
  needs no second network or schedule and its collapse guard is explicit and measurable (the std
  term).
* **Anchor blend** (Eq. 2): after each physical action ``z_ref <- a * Enc(I_real) + (1 - a) *
  z_ref`` with a = 0.7, and the reference pose becomes the real wrist pose.
* **Latent scorer** (:mod:`alp3d_core.scorers.latent`): cosine similarity of a node's latent and
  the goal's latent, mapped to [0, 1]. The goal latent is predicted at the node's camera
  orientation moved so that its TCP sits at the goal, so for memory steps it comes from the
  anchor memory's position alone.

The world model sees only real wrist frames through ``observe``; it never reads the
simulator's state. Torch is an optional dependency (the ``latent`` extra).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from alp3d_core.errors import Alp3dError, ConfigError
from alp3d_core.frames import Frame
from alp3d_core.robot.scene import E3Scene

__all__ = ["LatentConfig", "LatentWorldModel", "RealLatent", "blend", "build_networks",
           "cosine", "pose_features", "torch_module"]

F64 = NDArray[np.float64]


def torch_module() -> Any:
    try:
        import torch  # noqa: PLC0415 - optional extra, loaded only when a latent model is used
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


def pose_features(c2w: Any) -> Any:
    """(N, 4, 4) -> (N, 12): rotation and translation of the camera pose."""
    return c2w[:, :3, :4].reshape(c2w.shape[0], 12)


def build_networks(cfg: LatentConfig) -> tuple[Any, Any]:
    torch = torch_module()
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
        torch = torch_module()
        x = _resize(rgb, self.cfg.image_size)
        with torch.no_grad():
            t = torch.from_numpy(x).permute(2, 0, 1)[None].float() / 255.0
            return self.encoder(t)[0].numpy().astype(np.float32)

    def predict(self, c2ws: F64) -> NDArray[np.float32]:
        """(N, 4, 4) query poses -> (N, D) predicted latents from the reference."""
        torch = torch_module()
        n = c2ws.shape[0]
        with torch.no_grad():
            zr = torch.from_numpy(np.tile(self.z_ref, (n, 1)))
            pr = torch.from_numpy(np.tile(pose_features(self.c2w_ref[None]), (n, 1))).float()
            pq = torch.from_numpy(pose_features(c2ws)).float()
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


def _resize(rgb: NDArray[np.uint8], size: int) -> NDArray[np.uint8]:
    h, w = rgb.shape[:2]
    rows = (np.arange(size) * h // size).astype(int)
    cols = (np.arange(size) * w // size).astype(int)
    return np.ascontiguousarray(rgb[rows][:, cols])
