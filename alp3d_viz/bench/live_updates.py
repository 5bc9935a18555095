"""How fast the live debugger answers a click, in ``alp3d bench``: from a click on "Step one
planning cycle" in headless chromium (the pointer press as the page receives it) until the page
shows the new cycle in its status line and has drawn the frame after it, by the page's own
clock, on trees of about 100, 1,000 and 10,000 nodes, with the bytes each redraw sent; and
the floor, a bare viser server replacing a point cloud of the same size on a click, timed the
same way (:func:`~alp3d_viz.bench.chromium.click_until_shown`).

The status line is sent after the tree in the same redraw, and the browser applies messages
in order, so the frame drawn after the new status shows the new tree too.
"""

from __future__ import annotations

import dataclasses
import os
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import viser
from playwright.sync_api import Page

from alp3d_core import AgentConfig, MCTSConfig
from alp3d_viz.bench.chromium import CHROMIUM, click_until_shown, free_port, page_text, wait_until
from alp3d_viz.bench.chromium import page as chromium_page
from alp3d_viz.live.app import LiveApp

__all__ = ["live_updates"]

# (depth, build simulations): B=8 with the directed sampler grows deep along the promising
# line, and the next cycle keeps most of it. At D=8 a build cycle of S/2 simulations makes a
# tree of about S nodes; D=8 saturates near 6,500 nodes (every line it exploits is expanded to
# the horizon), so the largest tree uses D=12, where 6,500 simulations grow about 10,900.
# The timed cycle (64 simulations) runs on that tree.
SIZES = {"100": (8, 50), "1k": (8, 500), "10k": (12, 6500)}
TIMED_SIMS = 64


def _wait(predicate: Callable[[], bool], timeout: float = 120.0, every: float = 0.01) -> bool:
    return wait_until(predicate, timeout, every)


def _live_size(page: Page, app: LiveApp, depth: int, build_sims: int,
               reps: int) -> dict[str, Any]:
    base = dataclasses.replace(app.session.config, mcts=MCTSConfig(
        depth=depth, branching=8, budget_sims=build_sims))
    times, outside, sent, full, nodes = [], [], [], [], []
    for _ in range(reps):
        app.session.restart()
        app.session.configure(base)
        assert _wait(lambda: app.session.status().cycles == 0 and not app.session.status().running)
        app.session.step("cycle")
        assert _wait(lambda: app.session.status().cycles == 1 and not app.session.status().running)
        app.session.configure(dataclasses.replace(base, mcts=dataclasses.replace(
            base.mcts, budget_sims=TIMED_SIMS)))
        assert _wait(lambda: "cycle 1 done" in page_text(page), every=0.05)
        time.sleep(0.5)  # let the page settle
        shown = click_until_shown(page, "Step one planning cycle", "cycle 2 done")
        times.append(shown.ms)
        outside.append(shown.outside_ms)
        stats = app.tree.last
        sent.append(stats.bytes_sent)
        full.append(stats.bytes_full)
        nodes.append(stats.nodes)
    return {"median_ms": statistics.median(times), "max_ms": max(times),
            "outside_median_ms": statistics.median(outside),
            "nodes": statistics.median(nodes), "bytes": statistics.median(sent),
            "bytes_full": statistics.median(full)}


def _floor(page: Page, n: int, reps: int) -> tuple[float, float]:
    """A bare viser server: a click replaces an n-point cloud and updates a text."""
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    rng = np.random.default_rng(0)
    text = server.gui.add_markdown("round 0")
    button = server.gui.add_button("Replace the cloud")
    count = [0]

    @button.on_click
    def _(_e: Any) -> None:
        count[0] += 1
        server.scene.add_point_cloud("/cloud", rng.uniform(-0.5, 0.5, (n, 3)),
                                     rng.integers(0, 255, (n, 3), dtype=np.uint8),
                                     point_size=0.009)
        text.content = f"round {count[0]}"

    try:
        page.goto(f"http://127.0.0.1:{server.get_port()}")
        page.get_by_text("Replace the cloud").wait_for(timeout=60_000)
        shown = []
        for k in range(1, reps + 1):
            time.sleep(0.5)
            shown.append(click_until_shown(page, "Replace the cloud", f"round {k}"))
        return (statistics.median(s.ms for s in shown),
                statistics.median(s.outside_ms for s in shown))
    finally:
        server.stop()


def live_updates(quick: bool) -> dict[str, Any]:
    """``live_update_ms_*`` (median and max), ``live_redraw_bytes_10k`` with the full-tree
    figure, and ``live_floor_ms_10k`` with the ratio."""
    if not os.path.exists(CHROMIUM):
        return {"live_update_error": "no chromium"}
    reps = 3 if quick else 5
    out: dict[str, Any] = {}
    app = LiveApp(AgentConfig(), port=free_port(), start_playing=False)
    try:
        with chromium_page() as page:
            page.goto(app.url)
            page.get_by_text("Step one planning cycle").wait_for(timeout=60_000)
            for size, (depth, build) in SIZES.items():
                r = _live_size(page, app, depth, build, reps)
                out[f"live_update_ms_{size}"] = r["median_ms"]
                out[f"live_update_ms_{size}_max"] = r["max_ms"]
                out[f"live_update_outside_ms_{size}"] = r["outside_median_ms"]
                out[f"live_nodes_{size}"] = r["nodes"]
                out[f"live_redraw_bytes_{size}"] = r["bytes"]
                out[f"live_redraw_bytes_full_{size}"] = r["bytes_full"]
    finally:
        app.close()
    with chromium_page() as page:
        out["live_floor_ms_10k"], out["live_floor_outside_ms_10k"] = _floor(
            page, int(out["live_nodes_10k"]), reps)
    out["live_floor_ratio_10k"] = out["live_update_ms_10k"] / out["live_floor_ms_10k"]
    out["live_redraw_share_10k"] = out["live_redraw_bytes_10k"] / out["live_redraw_bytes_full_10k"]
    return out
