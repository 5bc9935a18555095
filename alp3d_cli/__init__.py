"""The ``alp3d`` command line, above both packages: it imports ``alp3d_core`` and, when it is
installed, ``alp3d_viz``; neither imports it."""

from alp3d_cli.main import main

__all__ = ["main"]
