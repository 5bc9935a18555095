"""The failures of an E3 results file, for the debugger's failure browser."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from alp3d_core.config import AgentConfig, SceneConfig, config_from_dict
from alp3d_core.errors import Alp3dError

__all__ = ["failure_label", "load_failures", "results_scene"]


def load_failures(path: str | Path) -> tuple[list[dict[str, Any]], dict[str, AgentConfig]]:
    """Failures and per-variant configs of an E3 results file (E3.md's shape); anything
    else is refused in one line that says what the file lacks."""
    p = Path(path)
    what = (f"--results {p} is not an E3 results file (alp3d e3 --out): it needs "
            "\"protocol\": \"E3\", a \"failures\" list of {variant, seed, episode, step} and "
            "\"config\": {\"variants\": {name: settings}}")
    if p.is_dir():
        raise Alp3dError(f"--results {p} is a folder; give an E3 results file")
    try:
        doc = json.loads(p.read_text())
    except FileNotFoundError:
        raise Alp3dError(f"--results {p}: no such file") from None
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise Alp3dError(f"{what}; reading it failed: {exc}") from None
    if not isinstance(doc, dict) or doc.get("protocol") != "E3":
        raise Alp3dError(what)
    failures, config = doc.get("failures"), doc.get("config", {})
    variants = config.get("variants", {}) if isinstance(config, dict) else None
    if not isinstance(failures, list) or not isinstance(variants, dict) or not all(
            isinstance(f, dict) and {"variant", "seed", "episode", "step"} <= set(f)
            for f in failures):
        raise Alp3dError(what)
    configs = {}
    for v, c in variants.items():
        if not isinstance(c, dict):
            raise Alp3dError(f"{what}; the settings of {v!r} are not an object")
        configs[v] = config_from_dict(AgentConfig, c)
    return list(failures), configs


def results_scene(path: str | Path) -> SceneConfig:
    """The scene an E3 results file ran on (E3-O's has obstacle slots), so that its failures
    replay on the same task; E3's scene for files that do not say."""
    load_failures(path)  # the same one-line refusal for anything that is not a results file
    scene = json.loads(Path(path).read_text()).get("config", {}).get("scene")
    if not isinstance(scene, dict):
        return SceneConfig()
    return config_from_dict(SceneConfig, scene)


def failure_label(i: int, f: dict[str, Any]) -> str:
    """One line naming a failed step: variant, seed, episode, step and distance."""
    d = f.get("final_distance_m")
    dist = f", {d * 100:.1f} cm" if isinstance(d, (int, float)) else ""
    return f"#{i} {f['variant']} seed {f['seed']} ep {f['episode']} step {f['step']}{dist}"
