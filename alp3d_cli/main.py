"""The ``alp3d`` command line: one entry point above both packages.

The core's subcommands always register; the debugger's (``live``, ``record``, ``replay``,
``inspect``, ``bench``) only when the ``alp3d_viz`` package imports. Bad arguments are
reported in one line before any work starts.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from alp3d_cli import core
from alp3d_core.errors import Alp3dError

__all__ = ["main", "parser"]


def _viz_commands() -> bool:
    """Register the debugger's subcommands? Only where the viz package is there."""
    try:
        import alp3d_viz  # noqa: F401, PLC0415 - an optional package, probed at run time
    except ImportError:
        return False
    return True


def parser() -> argparse.ArgumentParser:
    """The ``alp3d`` argument parser with every available subcommand."""
    p = argparse.ArgumentParser(prog="alp3d", description="3D-Anchored Lookahead Planning "
                                "for a MuJoCo Franka Panda, and its visual debugger.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    core.register(sub)
    if _viz_commands():
        from alp3d_cli import viz  # noqa: PLC0415 - registered only with the viz package

        viz.register(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``alp3d`` console script."""
    args = parser().parse_args(argv)
    try:
        return int(args.func(args))
    except Alp3dError as exc:
        print(f"alp3d {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"alp3d {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
