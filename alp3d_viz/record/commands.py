"""``alp3d record``, ``alp3d replay`` and ``alp3d inspect``."""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from alp3d_core.cli import add_agent_arguments, agent_config_from_args, writable_path
from alp3d_core.errors import Alp3dError

__all__ = ["record_episodes", "register"]


def record_episodes(config: Any, *, seed: int, episodes: list[int], out: Path,
                    frames: bool = True, imagined_every: int = 1,
                    progress: bool = True) -> list[Any]:
    """Run and record episodes into one .rrd; returns their results. Interrupted runs keep
    every complete step (the sink flushes at each step end)."""
    import rerun as rr
    from tqdm import tqdm

    from alp3d_core.episode import EpisodeRunner
    from alp3d_viz.record.rerun_sink import RerunSink

    rec = rr.RecordingStream("alp3d", recording_id=f"{config.variant}-seed{seed}-"
                             f"{'-'.join(map(str, episodes))}")
    rec.set_log_time_enabled(False)  # the file is then a function of the run alone
    rec.save(str(out))
    sink = RerunSink(rec, frames=frames, imagined_every=imagined_every)
    results = []
    bar = tqdm(total=len(episodes) * 5, unit="step", disable=not progress, dynamic_ncols=True)
    try:
        for ep in episodes:
            bar.set_description(f"{config.variant} seed {seed} episode {ep}")
            runner = EpisodeRunner(config, seed, ep, sinks=[sink])
            gen = runner.iter_episode(fine=False)
            while True:
                try:
                    point = next(gen)
                except StopIteration as stop:
                    results.append(stop.value)
                    break
                if point == "step":
                    bar.update(1)
    finally:
        bar.close()
        sink.close()
    return results


def _cmd_record(a: argparse.Namespace) -> int:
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
                                  progress=not a.quiet)
    except KeyboardInterrupt:
        print(f"interrupted: {out} keeps every complete step", file=sys.stderr)
        return 130
    for r in results:
        cells = " ".join(f"{s.step}:{'ok' if s.success else 'FAIL'}"
                         f"({s.final_distance_m * 100:.1f}cm)" for s in r.steps)
        print(f"episode {r.episode}: {cells}")
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB, {time.perf_counter() - t0:.1f} s)")
    return 0


def _rerun_binary() -> str:
    here = Path(sys.executable).parent / "rerun"
    found = str(here) if here.exists() else shutil.which("rerun")
    if not found:
        raise Alp3dError("the `rerun` viewer is not installed; pip install 'rerun-sdk==0.41.*'")
    return found


def web_viewer_url(web_port: int, grpc_port: int) -> str:
    """The address at which rerun's web viewer shows the file it serves."""
    return (f"http://127.0.0.1:{web_port}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc_port}"
            "%2Fproxy")


def _cmd_replay(a: argparse.Namespace) -> int:
    from alp3d_viz.record.rrd_io import read_events

    events = read_events(a.file)  # a clear error for anything rerun cannot read
    web = a.web or not os.environ.get("DISPLAY")
    cmd = [_rerun_binary(), str(a.file)]
    if web:
        cmd += ["--web-viewer", "--bind", "127.0.0.1", "--web-viewer-port", str(a.port),
                "--port", str(a.grpc_port)]
        print(f"alp3d replay: {len(events)} events; open {web_viewer_url(a.port, a.grpc_port)} "
              "(Ctrl-C to stop)", flush=True)
    try:
        return subprocess.call(cmd)
    except KeyboardInterrupt:
        return 0


def _cmd_inspect(a: argparse.Namespace) -> int:
    from alp3d_viz.live.app import LiveApp, serve
    from alp3d_viz.record.recorded import RecordedSession
    from alp3d_viz.record.rrd_io import read_events

    events = read_events(a.file)
    session = RecordedSession(events)
    app = LiveApp(session.config, host="127.0.0.1", port=a.port, session=session,
                  start_playing=False)
    print(f"alp3d inspect: {len(events)} events from {a.file}; open {app.url} (Ctrl-C to stop)",
          flush=True)
    serve(app)
    return 0


def register(sub: Any) -> None:
    """Add record, replay and inspect."""
    r = sub.add_parser("record", help="record E3 episodes to a rerun .rrd file")
    r.add_argument("--variant", default="3d-alp")
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--episode", type=int, default=0, help="first episode index")
    r.add_argument("--episodes", type=int, default=1, help="how many episodes")
    r.add_argument("--out", help="recordings/NAME.rrd")
    r.add_argument("--no-frames", action="store_true", help="leave real camera frames out")
    r.add_argument("--imagined-every", type=int, default=1,
                   help="show every k-th imagined frame (MuJoCo world model); 0 keeps "
                        "imagined pixels out of the file altogether")
    r.add_argument("--quiet", action="store_true")
    add_agent_arguments(r)
    r.set_defaults(func=_cmd_record)
    p = sub.add_parser("replay", help="open a recording in rerun's viewer")
    p.add_argument("file")
    p.add_argument("--web", action="store_true", help="serve rerun's web viewer on 127.0.0.1")
    p.add_argument("--port", type=int, default=9090, help="web viewer port")
    p.add_argument("--grpc-port", type=int, default=9876, help="port rerun serves the data on")
    p.set_defaults(func=_cmd_replay)
    i = sub.add_parser("inspect", help="load a recording into the viser debugger")
    i.add_argument("file")
    i.add_argument("--port", type=int, default=8080)
    i.set_defaults(func=_cmd_inspect)
