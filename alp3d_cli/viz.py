"""The debugger's subcommands: ``live``, ``record``, ``replay``, ``inspect`` and ``bench``.

They need the viz extra; the parser registers them only when ``alp3d_viz`` imports, and each
loads its heavy libraries (viser, rerun, a browser driver) when it runs, so ``alp3d --help``
and the core's commands stay fast.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from alp3d_cli.args import (
    add_agent_arguments,
    agent_config_from_args,
    count,
    index,
    minutes,
    port,
    scene_config_from_args,
    speed,
    writable_path,
)
from alp3d_core.errors import Alp3dError
from alp3d_core.files import atomic_write_text
from alp3d_core.processes import Terminated, end_process, spawn_bound

__all__ = ["register"]


def _cmd_live(a: argparse.Namespace) -> int:
    from alp3d_viz.live.access import LOCAL_HOSTS, needs_token, new_token  # noqa: PLC0415 - viz extra, on use
    from alp3d_viz.live.app import LiveApp, serve  # noqa: PLC0415 - viz extra, on use
    from alp3d_viz.live.failures import results_scene  # noqa: PLC0415 - viz extra, on use

    if a.host not in LOCAL_HOSTS and not a.expose:
        raise Alp3dError(f"--host {a.host} would expose the debugger beyond this machine; "
                         "add --expose to mean it")
    if a.no_token and not a.expose:
        raise Alp3dError("--no-token only makes sense with --expose (a local server has none)")
    cfg = agent_config_from_args(a, variant=a.variant)
    scene = scene_config_from_args(a, results_scene(a.results) if a.results else None)
    token = new_token() if needs_token(a.host, a.expose, a.no_token) else None
    app = LiveApp(cfg, host=a.host, port=a.port, seed=a.seed, episode=a.episode,
                  results=a.results, speed=a.speed, start_playing=a.play,
                  first_cycle=not a.paused and not a.play, detailed_robot=a.detailed_robot,
                  token=token, scene_config=scene)
    print(f"alp3d live: open {app.url}  (Ctrl-C to stop)", flush=True)
    if token is not None:
        print("alp3d live: only that address (it holds a one-off token) can change the "
              "session; a page opened without it is view-only", flush=True)
    serve(app)
    return 0


def _cmd_record(a: argparse.Namespace) -> int:
    from alp3d_viz.record.recorder import record_episodes  # noqa: PLC0415 - viz extra, on use

    if a.out is None:
        raise Alp3dError("--out is required, e.g. --out recordings/NAME.rrd")
    out = writable_path(a.out, "--out")
    assert out is not None
    if out.suffix != ".rrd":
        raise Alp3dError(f"--out {out} must end in .rrd")
    episodes = list(range(a.episode, a.episode + a.episodes))
    cfg = agent_config_from_args(a, variant=a.variant)
    t0 = time.perf_counter()
    try:
        results = record_episodes(cfg, seed=a.seed, episodes=episodes, out=out,
                                  frames=not a.no_frames, imagined_every=a.imagined_every,
                                  lossless=a.lossless_frames, progress=not a.quiet,
                                  scene_config=scene_config_from_args(a))
    except KeyboardInterrupt:
        print(f"interrupted: {out} keeps every complete step", file=sys.stderr)
        return 130
    for r in results:
        cells = " ".join(f"{s.step}:{'ok' if s.success else 'FAIL'}"
                         f"({s.final_distance_m * 100:.1f}cm)" for s in r.steps)
        print(f"episode {r.episode}: {cells}")
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB, {time.perf_counter() - t0:.1f} s)")
    return 0




def _cmd_replay(a: argparse.Namespace) -> int:
    from alp3d_viz.record.recorder import rerun_binary, web_viewer_url  # noqa: PLC0415 - viz extra, on use
    from alp3d_viz.record.rrd_io import read_recording  # noqa: PLC0415 - viz extra, on use

    recording = read_recording(a.file)  # a clear error for anything rerun cannot read
    events = recording.events
    shown = Path(a.file)
    if recording.note is not None:  # rerun's viewer refuses a cut file: give it what is whole
        print(f"alp3d replay: {recording.note}", file=sys.stderr, flush=True)
        whole = tempfile.NamedTemporaryFile(prefix="alp3d-replay-", suffix=".rrd", delete=False)
        with whole:
            whole.write(Path(a.file).read_bytes()[:recording.readable_bytes])
        shown = Path(whole.name)
    web = a.web or not os.environ.get("DISPLAY")
    cmd = [rerun_binary(), str(shown)]
    if web:
        cmd += ["--web-viewer", "--bind", "127.0.0.1", "--web-viewer-port", str(a.port),
                "--port", str(a.grpc_port)]
        print(f"alp3d replay: {len(events)} events; open {web_viewer_url(a.port, a.grpc_port)} "
              "(Ctrl-C to stop)", flush=True)
    viewer = spawn_bound(cmd)
    try:
        return viewer.wait()
    except Terminated:
        raise
    except KeyboardInterrupt:  # Ctrl-C is how a viewer is closed
        return 0
    finally:
        end_process(viewer)
        if shown != Path(a.file):
            shown.unlink(missing_ok=True)


def _cmd_inspect(a: argparse.Namespace) -> int:
    from alp3d_viz.live.app import LiveApp, serve  # noqa: PLC0415 - viz extra, on use
    from alp3d_viz.record.rrd_io import read_recording  # noqa: PLC0415 - viz extra, on use
    from alp3d_viz.session import RecordedSession  # noqa: PLC0415 - viz extra, on use

    recording = read_recording(a.file)
    if recording.note is not None:
        print(f"alp3d inspect: {recording.note}", file=sys.stderr, flush=True)
    events = recording.events
    session = RecordedSession(events)
    # As `alp3d live` does: open on the tree of the first planning cycle (--paused: before).
    app = LiveApp(session.config, host="127.0.0.1", port=a.port, session=session,
                  start_playing=False, first_cycle=not a.paused)
    print(f"alp3d inspect: {len(events)} events from {a.file}; open {app.url} (Ctrl-C to stop)",
          flush=True)
    serve(app)
    return 0


def _cmd_bench(a: argparse.Namespace) -> int:
    from alp3d_viz.bench import run_bench, table, write_readme  # noqa: PLC0415 - viz extra, on use

    out = writable_path(a.json, "--json")
    readme = Path(a.readme) if a.readme else None
    if readme is not None and not readme.is_file():
        raise Alp3dError(f"--readme {readme}: no such file (the table goes into an existing "
                         "README's performance section)")
    writable_path(a.readme, "--readme")
    t = time.perf_counter()
    r = run_bench(quick=a.quick, rss_minutes=a.rss_minutes,
                  progress=lambda s: print(f"… {s}", flush=True))
    r["bench_s"] = time.perf_counter() - t
    text = table(r)
    print(text)
    if out is not None:
        atomic_write_text(out, json.dumps(r, indent=1))
        print(f"wrote {out}")
    if readme is not None:
        write_readme(readme, text + f"\n\nCommand: `alp3d bench{' --quick' if a.quick else ''}`"
                      f" ({r['bench_s']:.0f} s).")
        print(f"updated {readme}")
    return 0


def register(sub: Any) -> None:
    """Add the debugger's subcommands to the ``alp3d`` parser."""
    p = sub.add_parser("live", help="watch the planner in the browser (viser)")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default: local only)")
    p.add_argument("--expose", action="store_true",
                   help="allow a --host beyond this machine; the printed address holds a "
                        "random token, and pages opened without it are view-only")
    p.add_argument("--no-token", action="store_true",
                   help="with --expose: let anyone who reaches the port drive the session "
                        "(trusted networks only)")
    p.add_argument("--port", type=port, default=8080)
    p.add_argument("--variant", default="3d-alp")
    p.add_argument("--seed", type=index, default=0)
    p.add_argument("--episode", type=index, default=0)
    p.add_argument("--results", help="an E3 results file: browse and replay its failures")
    p.add_argument("--speed", type=speed, default=1.0,
                   help="physical actions per second while playing (0: as fast as possible)")
    start = p.add_mutually_exclusive_group()
    start.add_argument("--paused", action="store_true",
                       help="start paused before the first planning cycle (default: after it)")
    start.add_argument("--play", action="store_true", help="start playing at once")
    p.add_argument("--detailed-robot", action="store_true",
                   help="draw the arm's visual meshes (136k triangles: fluid only with a GPU)")
    add_agent_arguments(p)
    p.set_defaults(func=_cmd_live)
    r = sub.add_parser("record", help="record E3 episodes to a rerun .rrd file")
    r.add_argument("--variant", default="3d-alp")
    r.add_argument("--seed", type=index, default=0)
    r.add_argument("--episode", type=index, default=0, help="first episode index")
    r.add_argument("--episodes", type=count, default=1, help="how many episodes")
    r.add_argument("--out", help="recordings/NAME.rrd")
    r.add_argument("--no-frames", action="store_true", help="leave real camera frames out")
    r.add_argument("--imagined-every", type=index, default=1,
                   help="show every k-th imagined frame (MuJoCo world model); 0 keeps "
                        "imagined pixels out of the file altogether")
    r.add_argument("--lossless-frames", action="store_true",
                   help="store the frames' pixels exactly (PNG, zlib) instead of JPEG RGB and "
                        "depth in 1 mm steps; a larger file")
    r.add_argument("--quiet", action="store_true")
    add_agent_arguments(r)
    r.set_defaults(func=_cmd_record)
    p = sub.add_parser("replay", help="open a recording in rerun's viewer")
    p.add_argument("file")
    p.add_argument("--web", action="store_true", help="serve rerun's web viewer on 127.0.0.1")
    p.add_argument("--port", type=port, default=9090, help="web viewer port")
    p.add_argument("--grpc-port", type=port, default=9876, help="port rerun serves the data on")
    p.set_defaults(func=_cmd_replay)
    i = sub.add_parser("inspect", help="load a recording into the viser debugger")
    i.add_argument("file")
    i.add_argument("--port", type=port, default=8080)
    i.add_argument("--paused", action="store_true",
                   help="open at the recording's start (default: after its first planning "
                        "cycle)")
    i.set_defaults(func=_cmd_inspect)
    p = sub.add_parser("bench", help="measure speed and scale")
    p.add_argument("--json", help="write the figures to this JSON file")
    p.add_argument("--quick", action="store_true", help="a short run (about a minute)")
    p.add_argument("--readme", help="write the table into this README's performance section")
    p.add_argument("--rss-minutes", type=minutes, default=None,
                   help="watch the live server's memory at the largest settings this long "
                        "(default 10, 1 with --quick; 0 leaves it out)")
    p.set_defaults(func=_cmd_bench)
