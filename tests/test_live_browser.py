"""The live debugger in headless chromium: the page loads, buttons reach the planner, the
inspector fills in, several tabs can watch, a busy port is refused clearly."""

from __future__ import annotations

import contextlib
import socket
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from alp3d_core import AgentConfig, Alp3dError, MCTSConfig
from alp3d_viz.live.app import LiveApp
from alp3d_viz.live.world_view import floor_grid
from alp3d_viz.record.rrd_io import read_events
from alp3d_viz.session import RecordedSession
from tests.browser import browser_context, free_port, wait_until

pytestmark = pytest.mark.browser
ARTIFACTS = Path(__file__).resolve().parent.parent / "artifacts"


@pytest.fixture(scope="module")
def app() -> LiveApp:
    a = LiveApp(AgentConfig(mcts=MCTSConfig(budget_sims=32)), port=free_port(),
                start_playing=False)
    yield a
    a.close()



def test_step_button_advances_planner_and_draws_tree(app: LiveApp) -> None:
    with browser_context() as ctx:
        page = ctx.new_page()  # type: ignore[attr-defined]
        page.goto(app.url)
        page.get_by_text("Step one planning cycle").wait_for(timeout=60_000)
        page.locator("canvas").first.wait_for(timeout=60_000)
        assert wait_until(lambda: len(app.server.get_clients()) >= 1)
        before = app.session.status().cycles
        page.get_by_text("Step one planning cycle").click()
        assert wait_until(lambda: app.session.status().cycles > before), "the click did nothing"
        assert wait_until(lambda: app.tree._snap is not None and app.tree._drawn.size > 1)
        _, snap = app.session.snapshot()
        assert snap is not None and snap.size > 1
        time.sleep(1.5)  # let the browser draw the new tree before the screenshot
        ARTIFACTS.mkdir(exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / "live.png"))

        # Selecting a node (the path a click on the tree takes) fills the inspector.
        node = int(snap.children(snap.root)[0])
        app.select_node(node)
        assert f"**node {node}**" in app.inspect_tab.text.content
        assert "visits" in app.inspect_tab.text.content and "c2w" in app.inspect_tab.text.content
        page.get_by_text("Inspect", exact=True).click()
        page.get_by_text(f"node {node}").first.wait_for(timeout=20_000)
        page.screenshot(path=str(ARTIFACTS / "live_inspect.png"))


def test_several_tabs_and_closing_one(app: LiveApp) -> None:
    with browser_context() as ctx:
        pages = [ctx.new_page() for _ in range(2)]  # type: ignore[attr-defined]
        for p in pages:
            p.goto(app.url)
            p.get_by_text("Step one physical action").wait_for(timeout=60_000)
        assert wait_until(lambda: len(app.server.get_clients()) >= 2)
        app.session.play()
        pages[0].close()  # a tab goes away mid-planning
        before = app.session.status().total_simulations
        assert wait_until(lambda: app.session.status().total_simulations > before + 50)
        app.session.pause()
        pages[1].get_by_text("Step one physical action").click()
        assert wait_until(lambda: app.session.status().last_point == "action")


def test_busy_port_is_refused_by_name() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(Alp3dError, match=f"port {port} on 127.0.0.1 is in use"):
            LiveApp(AgentConfig(), port=port, start_playing=False)


@contextlib.contextmanager
def _inspecting_the_sample() -> Iterator[tuple[RecordedSession, LiveApp, Any]]:
    """The sample recording as `alp3d inspect` opens it, with a page showing it."""
    sample = Path(__file__).resolve().parent.parent / "recordings" / "sample_e3.rrd"
    session = RecordedSession(read_events(sample))
    a = LiveApp(session.config, port=free_port(), session=session, start_playing=False,
                first_cycle=True)
    try:
        with browser_context() as ctx:
            page = ctx.new_page()  # type: ignore[attr-defined]
            page.goto(a.url)
            page.get_by_text("Step one planning cycle").wait_for(timeout=60_000)
            yield session, a, page
    finally:
        a.close()


def test_inspect_scrub_bar_jumps_and_the_status_says_where() -> None:
    with _inspecting_the_sample() as (session, a, page):
        first = session.position
        assert first > 0 and session.status().cycles == 1  # opened after one cycle
        sid = page.locator("label", has_text="Position (events").get_attribute("for")
        box = page.locator(f"div.mantine-Flex-root:has(label[for='{sid}']) input").last
        for target in (session.length // 2, 7, session.length):
            box.fill(str(target))
            box.press("Enter")
            assert wait_until(lambda t=target: session.position == t), session.position
            page.get_by_text(f"event {target} of {session.length}").first.wait_for(
                timeout=30_000)
        # Back one cycle from the end lands where the last cycle ended; once more, one
        # cycle earlier: the counters go down, and say where.
        back = page.get_by_role("button", name="cycle", exact=True)
        back.click()
        assert wait_until(lambda: session.position < session.length)
        cycles = session.status().cycles
        # As a person would: see where the first click landed before clicking again (a
        # click while the page redraws the panel can land on the button being replaced).
        page.get_by_text(f"event {session.position} of {session.length}").first.wait_for(
            timeout=30_000)
        back.click()
        assert wait_until(lambda: session.status().cycles == cycles - 1)
        page.get_by_text(f"cycle {cycles - 1} done").first.wait_for(timeout=30_000)
        assert wait_until(lambda: int(a.run_tab.scrub.value) == session.position)  # type: ignore[union-attr]


# Counts the shaders the page's WebGL context compiles from now on.
_COUNT_SHADERS = """() => {
  const canvas = [...document.querySelectorAll('canvas')].find(c => c.width > 0);
  const gl = canvas.getContext('webgl2');
  const compile = gl.compileShader.bind(gl);
  window.__alp3dShaders = 0;
  gl.compileShader = (s) => { window.__alp3dShaders += 1; return compile(s); };
}"""


def test_stepping_a_recording_compiles_no_shader_again() -> None:
    # Each step replaces the small tree's point clouds; when the last cloud of a kind went,
    # the browser dropped its shader program and compiled it again for the next frame.
    with _inspecting_the_sample() as (session, _, page):

        def step(label: str) -> None:
            before = session.position
            page.get_by_text(label).click()
            assert wait_until(lambda: session.position != before)
            page.get_by_text(f"event {session.position} of ").first.wait_for(
                timeout=30_000)
            time.sleep(1.0)  # the frames after it are drawn

        # Every kind of scene object appears once (the first cycle, action and step).
        for label in ("Step one planning cycle", "Step one physical action",
                      "Step one E3 step"):
            step(label)
        page.evaluate(_COUNT_SHADERS)
        for label in ("Step one planning cycle", "Step one physical action") * 3:
            step(label)
        assert page.evaluate("window.__alp3dShaders") == 0


def test_the_floor_grid_is_lines_every_cell_with_sections_and_border() -> None:
    cells, sections = floor_grid(centre=(0.4, 0.0), half=1.0, cell=0.1, every=5)
    both = np.concatenate([cells, sections])
    assert both.shape == (2 * 21, 2, 3) and sections.shape == (2 * 5, 2, 3)
    assert np.allclose(both[..., 2], 0.0005)  # on the floor, just above it
    along_y = both[both[:, 0, 0] == both[:, 1, 0]]  # lines of constant x
    assert np.allclose(np.sort(along_y[:, 0, 0]), 0.4 + np.linspace(-1.0, 1.0, 21), atol=1e-6)
    assert np.allclose(np.sort(sections[sections[:, 0, 0] == sections[:, 1, 0]][:, 0, 0]),
                       [-0.6, -0.1, 0.4, 0.9, 1.4], atol=1e-6)
    assert np.allclose(both[..., 1].min(), -1.0) and np.allclose(both[..., 1].max(), 1.0)
