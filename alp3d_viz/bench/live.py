"""The live debugger's cost in ``alp3d bench``: planning throughput with a headless
chromium connected, against the same session headless."""

from __future__ import annotations

import os
import socket
import threading
import time
from typing import Any

from alp3d_core import AgentConfig, MCTSConfig
from alp3d_viz.bench.chromium import CHROMIUM
from alp3d_viz.bench.chromium import page as chromium_page
from alp3d_viz.live.app import LiveApp
from alp3d_viz.session import PlannerSession

__all__ = ["viser_ratio"]


def viser_ratio(quick: bool) -> tuple[float | None, dict[str, Any]]:
    """Planning throughput of the live debugger (playing at full speed, drawing, one headless
    browser connected when chromium exists) over that of the same session headless."""
    seconds = 8.0 if quick else 20.0
    cfg = AgentConfig(mcts=MCTSConfig(budget_sims=64))

    def measure(session: Any, duration: float) -> tuple[int, float, float]:
        """(simulations, planning seconds, wall seconds) playing at full speed."""
        session.set_speed(0.0)
        session.wait_for(lambda s: s.last_point != "none", 30)
        st = session.status()
        s0, p0, t0 = st.total_simulations, st.planning_seconds, time.perf_counter()
        session.play()
        time.sleep(duration)
        session.pause()
        session.wait_for(lambda s: not s.playing, 10)
        st = session.status()
        return st.total_simulations - s0, st.planning_seconds - p0, time.perf_counter() - t0

    # Headless before and after the live run (half the time each), so that a drift in the
    # machine's speed over the measurement cancels out of the ratio.
    headless = PlannerSession(cfg)
    headless.restart()
    before = measure(headless, seconds / 2)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    app = LiveApp(cfg, port=port, start_playing=False, speed=0.0)
    info: dict[str, Any] = {"browser": False}
    stop = threading.Event()
    browser = threading.Thread(target=_browse, args=(app.url, stop, info), daemon=True)
    browser.start()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not info.get("loaded") and not info.get("error"):
        time.sleep(0.2)
    sims, planning, wall = measure(app.session, seconds)
    live, live_wall = sims / planning if planning > 0 else 0.0, sims / wall
    stop.set()
    browser.join(timeout=30)
    app.close()
    after = measure(headless, seconds / 2)
    headless.close()
    base = (before[0] + after[0]) / max(before[1] + after[1], 1e-9)
    base_wall = (before[0] + after[0]) / (before[2] + after[2])
    info.update(planning_sims_per_s_headless=base, planning_sims_per_s_live=live,
                wall_sims_per_s_headless=base_wall, wall_sims_per_s_live=live_wall,
                wall_ratio=live_wall / base_wall if base_wall else None)
    return live / base if base else None, info


def _browse(url: str, stop: threading.Event, info: dict[str, Any]) -> None:
    if not os.path.exists(CHROMIUM):
        info["error"] = "no chromium"
        return
    try:
        with chromium_page(viewport=None) as page:
            page.goto(url)
            page.get_by_text("Step one planning cycle").wait_for(timeout=60_000)
            info["browser"] = info["loaded"] = True
            stop.wait(120)
    except Exception as exc:
        info["error"] = f"{type(exc).__name__}: {exc}"
