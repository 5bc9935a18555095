"""Recording episodes to a rerun ``.rrd`` file, and finding rerun's viewer to replay one."""

from __future__ import annotations

import importlib.util
import os
import shutil
import sys
from pathlib import Path

import rerun as rr
from tqdm import tqdm

from alp3d_core.config import AgentConfig, SceneConfig
from alp3d_core.e3 import STEPS, EpisodeResult, EpisodeRunner
from alp3d_core.errors import Alp3dError
from alp3d_core.files import partial_path
from alp3d_viz.record.rerun_sink import RerunSink

__all__ = ["record_episodes", "recording_stream", "rerun_binary", "web_viewer_url"]


def recording_stream(recording_id: str, application_id: str = "alp3d") -> rr.RecordingStream:
    """A stream for a recording that is a function of the run alone: no wall-clock times,
    and chunks cut where the sink flushes, whatever the machine's speed.

    Its batcher sends what was logged only when the sink flushes (at each step's end) or past
    64 MiB, never on its clock: with rerun's default 200 ms tick, a slower machine cut the
    same run into more chunks, each with its own schema, and wrote a file up to a quarter
    larger."""
    rec = rr.RecordingStream(application_id, recording_id=recording_id,
                             batcher_config=rr.ChunkBatcherConfig(
                                 flush_tick=3600.0, flush_num_bytes=64 << 20,
                                 flush_num_rows=1 << 30))
    rec.set_log_time_enabled(False)
    return rec


def record_episodes(config: AgentConfig, *, seed: int, episodes: list[int], out: Path,
                    frames: bool = True, imagined_every: int = 1, lossless: bool = False,
                    progress: bool = True,
                    scene_config: SceneConfig | None = None) -> list[EpisodeResult]:
    """Run and record episodes into one .rrd; returns their results. Interrupted runs keep
    every complete step (the sink flushes at each step end); a run that completes no step
    leaves an existing ``out`` as it was."""
    rec = recording_stream(f"{config.variant}-seed{seed}-{'-'.join(map(str, episodes))}")
    # The recording grows beside the target and replaces it once it holds a complete step:
    # an old recording is not lost to a run that fails at once.
    partial = partial_path(out)
    rec.save(str(partial))
    sink = RerunSink(rec, frames=frames, imagined_every=imagined_every, lossless=lossless)
    results = []
    moved = False
    bar = tqdm(total=len(episodes) * len(STEPS), unit="step", disable=not progress,
               dynamic_ncols=True)
    try:
        for ep in episodes:
            bar.set_description(f"{config.variant} seed {seed} episode {ep}")
            runner = EpisodeRunner(config, seed, ep, sinks=[sink], scene_config=scene_config)
            gen = runner.iter_episode(fine=False)
            while True:
                try:
                    point = next(gen)
                except StopIteration as stop:
                    results.append(stop.value)
                    break
                if point == "step":
                    bar.update(1)
                    if not moved:
                        # The file now holds a complete step: it takes the target's name, and
                        # rerun goes on writing into it (the same file, renamed). From here a
                        # kill at any moment leaves `out` holding every step flushed so far.
                        os.replace(partial, out)
                        moved = True
    finally:
        bar.close()
        sink.close()
        if not moved:
            partial.unlink(missing_ok=True)
    return results


def rerun_binary() -> str:
    """The path of rerun's viewer program, or a clear error when it is not installed. The
    program itself, not the Python wrapper that pip puts on the PATH: the wrapper starts it as
    a child of its own, which outlives a SIGTERM to the wrapper."""
    spec = importlib.util.find_spec("rerun_cli")
    native = Path(spec.origin).parent / "rerun" if spec and spec.origin else None
    here = Path(sys.executable).parent / "rerun"
    found = (str(native) if native is not None and native.is_file() else
             str(here) if here.exists() else shutil.which("rerun"))
    if not found:
        raise Alp3dError("the `rerun` viewer is not installed; pip install 'rerun-sdk==0.41.*'")
    return found


def web_viewer_url(web_port: int, grpc_port: int) -> str:
    """The address at which rerun's web viewer shows the file it serves."""
    return (f"http://127.0.0.1:{web_port}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc_port}"
            "%2Fproxy")
