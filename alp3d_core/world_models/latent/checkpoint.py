"""The latent world model's checkpoint: weights, config and a digest in one file, and the
trained model shipped in the package."""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from alp3d_core.errors import Alp3dError, ConfigError
from alp3d_core.files import atomic_write_bytes
from alp3d_core.robot.scene import E3Scene
from alp3d_core.world_models.latent.model import (
    LatentConfig,
    LatentWorldModel,
    build_networks,
    torch_module,
)

__all__ = ["CHECKPOINT", "load_checkpoint", "load_latent_world_model", "save_checkpoint"]

CHECKPOINT = Path(__file__).with_name("latent_wm.pt")


def save_checkpoint(path: Path, encoder: Any, predictor: Any, cfg: LatentConfig,
                    info: Mapping[str, Any]) -> None:
    """Weights, config and a digest in one file."""
    torch = torch_module()
    buf = io.BytesIO()
    torch.save({"encoder": encoder.state_dict(), "predictor": predictor.state_dict()}, buf)
    weights = buf.getvalue()
    header = {"format": "alp3d-latent-1", "config": dataclasses.asdict(cfg),
              "sha256": hashlib.sha256(weights).hexdigest(),
              "history": list(info.get("history", []))[-5:]}
    blob = json.dumps(header).encode()
    atomic_write_bytes(path, len(blob).to_bytes(8, "little") + blob + weights)


def load_checkpoint(path: Path) -> tuple[Any, Any, LatentConfig, dict[str, Any]]:
    """(encoder, predictor, config, header); a clear error for a missing, corrupt or
    mismatched file."""
    torch = torch_module()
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
    encoder, predictor = build_networks(cfg)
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
