"""E3-O in the live debugger, in headless chromium: the plates are drawn, the blocked
candidates are marked in the tree and the Why tab says what the plate did."""

from __future__ import annotations

import io
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from alp3d_core import AgentConfig, MCTSConfig
from alp3d_core.e3.obstacles import sample_obstacles, task_scene
from alp3d_core.e3.targets import sample_targets
from alp3d_core.robot import build_scene
from alp3d_viz.live.app import LiveApp
from tests.browser import browser_context, free_port, wait_until

pytestmark = pytest.mark.browser
ARTIFACTS = Path(__file__).resolve().parent.parent / "artifacts"
SCENE = task_scene("e3-o")


def _first_step_blocked() -> int:
    """An episode of seed 0 whose first step has a plate of its own."""
    scene = build_scene(SCENE)
    for ep in range(30):
        plates = sample_obstacles(scene, sample_targets(scene, 0, ep)).obstacles
        if any(o.step == 1 for o in plates):
            return ep
    raise AssertionError("no episode of seed 0 has a plate on step 1")


def _amber_pixels(png: bytes) -> int:
    """Pixels of the plates' amber (lit or shaded), in a screenshot."""
    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(((r > 120) & (g > 60) & (b < 90) & (r - g > 40) & (g - b > 40)).sum())


def test_live_view_draws_the_plates_and_marks_blocked_candidates() -> None:
    episode = _first_step_blocked()
    app = LiveApp(AgentConfig(mcts=MCTSConfig(budget_sims=32)), port=free_port(),
                  episode=episode, start_playing=False, first_cycle=True, scene_config=SCENE)
    try:
        with browser_context() as ctx:
            page = ctx.new_page()  # type: ignore[attr-defined]
            page.goto(app.url)
            page.locator("canvas").first.wait_for(timeout=60_000)
            assert wait_until(lambda: "cycle 1 done" in page.inner_text("body"), 120)
            assert wait_until(lambda: "/obstacles" in app.world._drawn)
            snap = app._snap
            assert snap is not None and snap.blocked.any(), "no candidate of step 1 blocked"
            assert wait_until(lambda: "/tree/blocked" in app.tree._layer_digest)
            time.sleep(2.0)  # let the browser draw before the screenshot
            ARTIFACTS.mkdir(exist_ok=True)
            shown = page.screenshot(path=str(ARTIFACTS / "live_e3o.png"))
            page.get_by_text("Why", exact=True).first.click()
            page.get_by_text("BLOCKED").first.wait_for(timeout=20_000)
            assert "is blocked by an obstacle" in page.inner_text("body")
            page.get_by_text("E3", exact=True).first.click()
            assert wait_until(lambda: "contacts" in page.inner_text("body"))
            page.get_by_text("Run", exact=True).first.click()
            # The same view without the plates' mesh: their amber is gone.
            app.server.scene.add_frame("/obstacles", show_axes=False)
            time.sleep(2.0)
            hidden = page.screenshot()
            with_plates, without = _amber_pixels(shown), _amber_pixels(hidden)
            assert with_plates > 2 * without + 300, (with_plates, without)
    finally:
        app.close()
