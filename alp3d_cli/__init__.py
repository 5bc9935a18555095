"""The ``alp3d`` command line, above both packages: it imports ``alp3d_core`` and, when it is
installed, ``alp3d_viz``; neither imports it."""

import os as _os
import sys as _sys

# Checked before anything imports MuJoCo, whose own refusal is a traceback.
_GL = _os.environ.get("MUJOCO_GL")
if _GL is not None and _GL.lower() not in ("egl", "osmesa", "glfw", "cgl", "wgl"):
    print(f"alp3d: error: MUJOCO_GL={_GL!r} is not a rendering backend MuJoCo knows; use "
          "egl (offscreen on the CPU), osmesa or glfw", file=_sys.stderr)
    _sys.exit(2)

from alp3d_cli.main import main  # noqa: E402

__all__ = ["main"]
