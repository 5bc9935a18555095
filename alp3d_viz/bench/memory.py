"""The live server's memory at the largest settings a client may choose, over minutes.

``alp3d live`` runs as its own process, playing at full speed with the largest planner
settings the validation allows (D = 12, B = 64, 1,000,000 simulations a cycle) and the default
tree-size cap; its resident memory is sampled from ``/proc`` every few seconds. No browser is
connected: the figure is the server's.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

from alp3d_core.config import MAX_BRANCHING, MAX_BUDGET_SIMS, MAX_DEPTH, MCTSConfig
from alp3d_core.processes import end_process
from alp3d_viz.bench.chromium import free_port

__all__ = ["live_rss"]


def _rss_mb(pid: int) -> float | None:
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    m = re.search(r"^VmRSS:\s+(\d+) kB", text, re.MULTILINE)
    return int(m.group(1)) / 1024 if m else None


def live_rss(minutes: float, every_s: float = 5.0) -> dict[str, Any]:
    """RSS of ``alp3d live`` at the largest settings over ``minutes`` (figures in MB)."""
    args = ["live", "--port", str(free_port()), "--play", "--speed", "0",
            "--depth", str(MAX_DEPTH), "--branching", str(MAX_BRANCHING),
            "--sims", str(MAX_BUDGET_SIMS)]
    proc = subprocess.Popen([sys.executable, "-m", "alp3d_cli", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")})
    assert proc.stdout is not None
    statuses: list[str] = []
    threading.Thread(target=statuses.extend, args=(proc.stdout,), daemon=True).start()
    samples: list[tuple[float, float]] = []
    t0 = time.perf_counter()
    try:
        while (t := time.perf_counter() - t0) < minutes * 60:
            now = _rss_mb(proc.pid)
            if now is None or proc.poll() is not None:
                raise RuntimeError("alp3d live ended during the memory run:\n"
                                   + "".join(statuses[-20:]))
            samples.append((t, now))
            time.sleep(every_s)
    finally:
        end_process(proc)  # type: ignore[arg-type]
    rss = [s for _, s in samples]
    late = [s for t, s in samples if t >= minutes * 30]  # the second half
    return {"live_rss_minutes": minutes, "live_rss_settings": " ".join(args[3:]),
            "live_rss_node_cap": MCTSConfig().max_nodes,
            "live_rss_mb_start": rss[0], "live_rss_mb_max": max(rss), "live_rss_mb_end": rss[-1],
            "live_rss_mb_growth_second_half": (late[-1] - late[0]) if len(late) > 1 else None,
            "live_rss_samples": samples}
