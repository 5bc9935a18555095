"""The ``alp3d`` command line: one entry point above both packages.

The core's subcommands always register; the debugger's (``live``, ``record``, ``replay``,
``inspect``, ``bench``) only when the ``alp3d_viz`` package imports. Bad arguments are
reported in one line before any work starts.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Sequence
from typing import NoReturn

from alp3d_cli import core
from alp3d_core.errors import Alp3dError
from alp3d_core.processes import Terminated, terminate_on_sigterm

__all__ = ["main", "parser"]


def _viz_commands() -> bool:
    """Register the debugger's subcommands? Only where the viz package is there."""
    try:
        import alp3d_viz  # noqa: F401, PLC0415 - an optional package, probed at run time
    except ImportError:
        return False
    return True


class _Parser(argparse.ArgumentParser):
    """argparse, with a bad argument reported in one line (no usage block): the line names
    the argument, the value and what is accepted; ``-h`` shows the usage."""

    def error(self, message: str) -> NoReturn:
        message = re.sub(r"^argument (\S+?)(/\S+)?: (must|is)", r"\1 \3", message)
        self.exit(2, f"{self.prog}: error: {message}\n")


def parser() -> argparse.ArgumentParser:
    """The ``alp3d`` argument parser with every available subcommand."""
    p = _Parser(prog="alp3d", description="3D-Anchored Lookahead Planning "
                "for a MuJoCo Franka Panda, and its visual debugger.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    core.register(sub)
    if _viz_commands():
        from alp3d_cli import viz  # noqa: PLC0415 - registered only with the viz package

        viz.register(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``alp3d`` console script."""
    try:
        args = parser().parse_args(argv)
    except SystemExit as exc:  # -h, or a bad argument already reported in one line
        return exc.code if isinstance(exc.code, int) else 2
    terminate_on_sigterm()  # SIGTERM runs the same clean-up as Ctrl-C
    try:
        return int(args.func(args))
    except Alp3dError as exc:
        print(f"alp3d {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except Terminated:
        print(f"alp3d {args.command}: terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print(f"alp3d {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
