"""The benchmarks' page timer, in headless chromium: it times from the click as the page
receives it to the frame drawn after the text changed, and refuses to time a change no input
caused."""

from __future__ import annotations

import time
from typing import Any

import pytest
import viser

from alp3d_viz.bench.chromium import click_until_shown, wait_shown, watch_for
from tests.browser import browser_context, free_port, wait_until

pytestmark = pytest.mark.browser

DELAY_S = 0.3  # the server's answer to a click takes at least this long


def test_the_timer_runs_from_the_click_to_the_frame_after_the_change() -> None:
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    text = server.gui.add_markdown("round 0")
    button = server.gui.add_button("Next round")
    rounds = [0]

    @button.on_click
    def _(_e: Any) -> None:
        time.sleep(DELAY_S)
        rounds[0] += 1
        text.content = f"round {rounds[0]}"

    try:
        with browser_context() as ctx:
            page = ctx.new_page()  # type: ignore[attr-defined]
            page.goto(f"http://127.0.0.1:{server.get_port()}")
            page.get_by_text("Next round").wait_for(timeout=60_000)
            shown = click_until_shown(page, "Next round", "round 1")
            assert rounds[0] == 1
            # The server's delay lies inside; the text came before the frame drawn after it,
            # and Playwright's own calls around the click only add to what it sees.
            assert DELAY_S * 1e3 <= shown.text_ms < shown.ms <= shown.outside_ms

            # A change no click, edit or Enter key caused has nothing to be timed from.
            since = watch_for(page, "round 2")
            text.content = "round 2"
            with pytest.raises(RuntimeError, match="no click, edit or Enter key"):
                wait_shown(page, since, timeout_s=30)
            assert wait_until(lambda: "round 2" in page.evaluate("document.body.textContent"))
    finally:
        server.stop()
