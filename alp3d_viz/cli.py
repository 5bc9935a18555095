"""Subcommands of ``alp3d`` that need the viz extra: ``live`` (and the recording commands)."""

from __future__ import annotations

import argparse
from typing import Any

from alp3d_core.cli import add_agent_arguments, agent_config_from_args

__all__ = ["register"]


def _cmd_live(a: argparse.Namespace) -> int:
    from alp3d_viz.live.app import LiveApp, serve

    if a.host not in ("127.0.0.1", "localhost", "::1") and not a.expose:
        from alp3d_core.errors import Alp3dError

        raise Alp3dError(f"--host {a.host} would expose the debugger beyond this machine; "
                         "add --expose to mean it")
    cfg = agent_config_from_args(a, variant=a.variant)
    app = LiveApp(cfg, host=a.host, port=a.port, seed=a.seed, episode=a.episode,
                  results=a.results, speed=a.speed, start_playing=not a.paused)
    print(f"alp3d live: open {app.url}  (Ctrl-C to stop)", flush=True)
    serve(app)
    return 0


def register(sub: Any) -> None:
    """Add the viz subcommands to the ``alp3d`` parser."""
    from alp3d_viz.record.commands import register as register_recording

    register_recording(sub)
    p = sub.add_parser("live", help="watch the planner in the browser (viser)")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default: local only)")
    p.add_argument("--expose", action="store_true", help="allow a --host beyond this machine")
    p.add_argument("--port", type=int, default=8080)
    p.add_argument("--variant", default="3d-alp")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--episode", type=int, default=0)
    p.add_argument("--results", help="an E3 results file: browse and replay its failures")
    p.add_argument("--speed", type=float, default=2.0, help="physical actions per second")
    p.add_argument("--paused", action="store_true", help="start paused")
    add_agent_arguments(p)
    p.set_defaults(func=_cmd_live)
