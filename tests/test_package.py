"""Packaging rules: the core never loads viz libraries; the public API resolves."""

from __future__ import annotations

import importlib
import subprocess
import sys

import alp3d_core


def test_core_imports_no_viz_library() -> None:
    code = ("import sys, alp3d_core, alp3d_core.e3, alp3d_core.episode, alp3d_core.cli; "
            "bad = [m for m in ('viser', 'rerun', 'alp3d_viz', 'playwright', 'trimesh') "
            "if m in sys.modules]; print(','.join(bad))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "", f"alp3d_core loaded: {out.stdout.strip()}"


def test_public_api_names_resolve() -> None:
    for name in alp3d_core.__all__:
        assert getattr(alp3d_core, name) is not None
    for module in ("alp3d_core.world_models", "alp3d_core.events", "alp3d_core.scorers"):
        mod = importlib.import_module(module)
        for name in mod.__all__:
            assert hasattr(mod, name), f"{module}.{name}"
