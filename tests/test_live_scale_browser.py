"""The live debugger at scale, driven in headless chromium as a person would: a large tree
loads and a step updates the page, Stop interrupts a long cycle, nothing stale survives a
restart or an Apply, Apply of a planner setting keeps the episode, the first view frames the
tree, and no meaning rides on emoji."""

from __future__ import annotations

import dataclasses
import re
import time

import numpy as np
import pytest
import viser

from alp3d_core import AgentConfig, MCTSConfig
from alp3d_core.e3 import EpisodeRunner
from alp3d_viz.live.app import LiveApp
from alp3d_viz.live.tree_marks import POINT_M, SIZE_BANDS, dotted, size_scale
from alp3d_viz.live.tree_view import (
    CHUNK,
    PATCH_MAX,
    TreeOptions,
    TreeView,
    principal_variation,
)
from tests.browser import browser_context, free_port, wait_until

pytestmark = pytest.mark.browser
# UCB1's c (F4 off) spreads the search: one cycle of 3,000 simulations grows ~15,000 nodes.
BIG = AgentConfig(mcts=MCTSConfig(depth=6, branching=12, budget_sims=3000, f4_small_c=False))
EMOJI = re.compile("[\U0001F000-\U0001FAFF\u2600-\u27BF\u2B00-\u2BFF\uFE0F]")



def _text(page) -> str:
    return str(page.evaluate("document.body.textContent"))


@pytest.fixture()
def big_app() -> LiveApp:
    a = LiveApp(BIG, port=free_port(), start_playing=False, first_cycle=True)
    yield a
    a.close()


def test_large_tree_loads_and_a_step_updates_the_page(big_app: LiveApp) -> None:
    app = big_app
    with browser_context() as ctx:
        page = ctx.new_page()  # type: ignore[attr-defined]
        page.goto(app.url)
        assert wait_until(lambda: "cycle 1 done" in _text(page), 120)
        assert wait_until(lambda: app.tree.last.nodes >= 10_000)
        assert app.tree.last.chunks_total >= 10_000 // CHUNK
        app.session.configure(dataclasses.replace(BIG, mcts=dataclasses.replace(
            BIG.mcts, budget_sims=64)))
        page.get_by_text("Step one planning cycle").click()
        assert wait_until(lambda: "cycle 2 done" in _text(page), 60)
        assert app.tree.last.nodes > 100  # the kept subtree and this cycle's nodes


def test_stop_interrupts_a_long_cycle_and_leaves_a_consistent_tree() -> None:
    # A wall-clock budget of ten minutes: the cycle is still running whatever the load.
    app = LiveApp(AgentConfig(mcts=MCTSConfig(budget_seconds=600.0)), port=free_port(),
                  start_playing=False)
    try:
        with browser_context() as ctx:
            page = ctx.new_page()  # type: ignore[attr-defined]
            page.goto(app.url)
            page.get_by_text("Step one planning cycle").click()
            assert wait_until(lambda: app.session.status().cycle_simulations > 500)
            assert wait_until(lambda: "planning cycle 1" in _text(page))
            page.get_by_text("Stop (interrupt a running cycle)").click()
            assert wait_until(lambda: not app.session.status().running, 10)
            time.sleep(0.3)  # the simulation under way when Stop arrived finishes
            st = app.session.status()
            assert st.planning and st.cycles == 0 and st.cycle_simulations > 500
            time.sleep(0.5)
            assert app.session.status().cycle_simulations == st.cycle_simulations  # stopped
            assert wait_until(lambda: "stopped in cycle 1" in _text(page))
            _, snap = app.session.snapshot()
            assert snap is not None
            assert snap.visits[snap.root] == st.cycle_simulations  # every backup complete
    finally:
        app.close()


def test_nothing_stale_after_restart_and_apply(big_app: LiveApp) -> None:
    app = big_app
    with browser_context() as ctx:
        page = ctx.new_page()  # type: ignore[attr-defined]
        page.goto(app.url)
        assert wait_until(lambda: "cycle 1 done" in _text(page), 120)
        assert wait_until(lambda: app._snap is not None)
        snap = app._snap
        node = int(snap.children(int(snap.children(snap.root)[0]))[0])
        app.select_node(node)
        assert app.selected == node and f"**node {node}**" in app.inspect_tab.text.content

        page.get_by_text("Restart episode").click()
        assert wait_until(lambda: app.selected is None)
        assert f"node {node}" in app.inspect_tab.text.content
        assert "**node" not in app.inspect_tab.text.content

        # Apply with only D changed: the episode goes on, and says so.
        app.session.step("cycle")
        assert wait_until(lambda: app.session.status().cycles == 1)
        assert wait_until(lambda: app._snap is not None and app._snap.cycle == 1)
        snap = app._snap
        node = int(snap.children(snap.root)[0])
        app.select_node(node)
        seed, episode = app.session.seed, app.session.episode
        app.planner_tab.depth.value = 3
        page.get_by_text("Planner", exact=True).first.click()
        page.get_by_text("Apply (next planning cycle)").click()
        assert wait_until(lambda: "the episode goes on" in app.planner_tab.message.content)
        assert (app.session.seed, app.session.episode) == (seed, episode)
        assert app.session.status().cycles == 1  # not restarted
        assert app.selected == node  # still in the tree: still selected

        # Apply with another variant restarts, says why, and drops the old tree's node.
        app.planner_tab.variant.value = "mcts-d1"
        page.get_by_text("Apply (next planning cycle)").click()
        assert wait_until(lambda: "restarted" in app.planner_tab.message.content)
        assert "variant" in app.planner_tab.message.content
        assert wait_until(lambda: app.selected is None)


def test_first_view_is_paused_with_the_tree_in_view() -> None:
    app = LiveApp(AgentConfig(), port=free_port(), start_playing=False, first_cycle=True)
    try:
        with browser_context() as ctx:
            page = ctx.new_page()  # type: ignore[attr-defined]
            page.goto(app.url)
            assert wait_until(lambda: "cycle 1 done" in _text(page), 120)
            assert "Press Play" in _text(page)
            assert not app.session.status().running
            assert wait_until(lambda: len(app.server.get_clients()) >= 1)
            client = next(iter(app.server.get_clients().values()))
            assert wait_until(lambda: client.camera.aspect > 0)
            snap = app._snap
            assert snap is not None
            ndc = _project(client.camera, snap.tcp[snap.alive])
            assert (np.abs(ndc) < 0.95).all(), ndc
            # Every tab's text is plain: no emoji code points.
            texts = []
            for tab in ("Run", "Planner", "Inspect", "Why", "E3", "Failures"):
                page.get_by_text(tab, exact=True).first.click()
                time.sleep(0.3)
                texts.append(_text(page))
            found = EMOJI.findall(" ".join(texts))
            assert not found, found
    finally:
        app.close()


def _project(camera: viser.CameraHandle, points: np.ndarray) -> np.ndarray:
    """Points (N, 3) in normalised device coordinates (x, y) of a viser client's camera."""
    pos, look = np.asarray(camera.position), np.asarray(camera.look_at)
    up = np.asarray(camera.up_direction)
    fwd = (look - pos) / np.linalg.norm(look - pos)
    right = np.cross(fwd, up)
    right /= np.linalg.norm(right)
    true_up = np.cross(right, fwd)
    rel = points - pos
    z = rel @ fwd
    assert (z > 0).all(), "a node is behind the camera"
    t = np.tan(camera.fov / 2)
    return np.stack([(rel @ right) / (z * t * camera.aspect), (rel @ true_up) / (z * t)], 1)


def test_tree_view_sends_only_what_changed() -> None:
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        runner = EpisodeRunner(BIG, 0, 0)
        gen = runner.iter_episode(fine=False)
        while next(gen) != "cycle":
            pass
        snap = runner.tree_snapshot()
        view = TreeView(server, on_pick=lambda node: None)
        first = view.draw(snap, TreeOptions(), None)
        assert first.chunks_sent == first.chunks_total > 10
        again = view.draw(snap, TreeOptions(), None)
        assert again.chunks_sent == 0 and again.bytes_sent < first.bytes_sent / 10
        # One node's Q changes (not one drawn large, not on the principal variation): one
        # point is patched over its chunk, in the node's new colour.
        pv = set(principal_variation(snap))
        visited = np.nonzero(snap.alive & (snap.visits > 0))[0]
        order = visited[np.argsort(snap.q_value[visited])]
        node = next(int(n) for n in order[len(order) // 4:] if n not in pv)
        q = snap.q_value.copy()
        q[node] = np.nanmin(q[visited])
        one = view.draw(dataclasses.replace(snap, q_value=q), TreeOptions(), None)
        assert one.chunks_sent == 0 and one.bytes_sent == 9, one  # float16 xyz + rgb
        # Many nodes of one chunk change: the chunk sends its colours instead of patches. (A
        # chunk off the principal variation, which would be redrawn too.)
        pv_chunks = {n // CHUNK for n in pv}
        chunk = next(c for c in (visited[visited // CHUNK == k] for k in
                                 np.unique(visited // CHUNK)[::-1] if k not in pv_chunks)
                     if c.size > PATCH_MAX)
        q[chunk] = np.nanmin(q[visited])
        many = view.draw(dataclasses.replace(snap, q_value=q), TreeOptions(), None)
        assert many.chunks_sent == 1, many
        assert many.bytes_sent <= 3 * CHUNK + 9 * (chunk.size + 1), many
        # Edges are dots: besides the chosen action's one line, no line segments at all.
        lines: list[int] = []
        add_lines = server.scene.add_line_segments
        server.scene.add_line_segments = lambda name, pts, *a, **k: (  # type: ignore[method-assign]
            lines.append(len(pts)), add_lines(name, pts, *a, **k))[1]
        view.reset()
        view.draw(snap, TreeOptions(), chosen=int(snap.children(snap.root)[0]), selected=node)
        assert lines == [1], lines
        # Thinned out by a filter, a large tree keeps its small points.
        sizes: list[float] = []
        add_cloud = server.scene.add_point_cloud
        server.scene.add_point_cloud = lambda name, *a, **k: (  # type: ignore[method-assign]
            sizes.append(k["point_size"]) if name.startswith("/tree/nodes/") else None,
            add_cloud(name, *a, **k))[1]
        shallow = view.draw(snap, TreeOptions(max_depth=1), None)
        assert shallow.nodes == 1 + len(snap.children(snap.root))
        large = size_scale(None, int(snap.alive.sum()))
        assert large < 1.0 and sizes and set(sizes) == {POINT_M * large}, sizes
        runner.finish()
    finally:
        server.stop()


def test_edges_are_rows_of_dots_between_their_nodes() -> None:
    a = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    b = np.array([[0.1, 0.0, 0.0], [1.0, 1.0, 1.001]])
    dots = dotted(a, b, 0.02)
    first, second = dots[:-1], dots[-1:]
    assert len(first) == 5 and len(second) == 1  # at most the spacing apart; at least one
    np.testing.assert_allclose(np.diff(first[:, 0]), 0.1 / 6)
    assert 0 < first[:, 0].min() and first[:, 0].max() < 0.1  # not on the nodes themselves
    np.testing.assert_allclose(second, [[1.0, 1.0, 1.0005]])
    assert dotted(a[:0], b[:0], 0.02).shape == (0, 3)


def test_points_shrink_as_the_tree_grows_and_hold_near_a_bound() -> None:
    scales = [scale for _, scale in SIZE_BANDS]
    assert scales == sorted(scales, reverse=True)
    (small_n, small), (_, mid), (_, large) = SIZE_BANDS
    assert size_scale(None, 100) == small and size_scale(None, 10_000) == large
    # Near a bound the size held stays (a size that wobbles does not resend every point) ...
    assert size_scale(small, small_n + 100) == small
    assert size_scale(mid, small_n - 100) == mid
    # ... and changes once the tree is well past it.
    assert size_scale(small, small_n * 2) == mid
    assert size_scale(large, small_n // 2) == small
