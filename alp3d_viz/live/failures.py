"""The failures of an E3 results file, for the debugger's failure browser."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from alp3d_core.config import AgentConfig, config_from_dict
from alp3d_core.errors import Alp3dError

__all__ = ["failure_label", "load_failures"]


def load_failures(path: str | Path) -> tuple[list[dict[str, Any]], dict[str, AgentConfig]]:
    """Failures and per-variant configs of an E3 results file (E3.md's shape)."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text())
    except FileNotFoundError:
        raise Alp3dError(f"--results {p}: no such file") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise Alp3dError(f"--results {p} is not an E3 results file (JSON): {exc}") from None
    if not isinstance(doc, dict) or doc.get("protocol") != "E3" or "failures" not in doc:
        raise Alp3dError(f"--results {p} is not an E3 results file: it needs "
                         "\"protocol\": \"E3\" and a \"failures\" list (alp3d e3 --out)")
    configs = {v: config_from_dict(AgentConfig, c)
               for v, c in doc.get("config", {}).get("variants", {}).items()}
    return list(doc["failures"]), configs


def failure_label(i: int, f: dict[str, Any]) -> str:
    """One line naming a failed step: variant, seed, episode, step and distance."""
    d = f.get("final_distance_m")
    dist = f", {d * 100:.1f} cm" if isinstance(d, (int, float)) else ""
    return f"#{i} {f['variant']} seed {f['seed']} ep {f['episode']} step {f['step']}{dist}"
