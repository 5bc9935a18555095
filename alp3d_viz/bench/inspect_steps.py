"""How fast ``alp3d inspect`` answers, in ``alp3d bench``: on a recording, from a click on a
step or back button (or an entry typed into the scrub bar's box) in headless chromium
until the page's status line shows the new position and the frame after it is drawn, by the
page's own clock (as the live figures are timed:
:func:`~alp3d_viz.bench.chromium.click_until_shown`)."""

from __future__ import annotations

import statistics
import time
from pathlib import Path
from typing import Any

from playwright.sync_api import Page

from alp3d_viz.bench.chromium import (
    CHROMIUM,
    Shown,
    free_port,
    page_text,
    wait_shown,
    wait_until,
    watch_for,
)
from alp3d_viz.bench.chromium import page as chromium_page
from alp3d_viz.live.app import LiveApp
from alp3d_viz.record.rrd_io import read_events
from alp3d_viz.session import RecordedSession

__all__ = ["SAMPLE", "inspect_steps"]

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "sample_e3.rrd"
# What a person does on a recording: forwards by cycles, actions and steps, then back.
CLICKS = ([("forward", "Step one planning cycle")] * 3 + [("forward", "Step one physical action")]
          * 2 + [("forward", "Step one E3 step")] * 2 + [("back", "cycle")] * 2
          + [("back", "action")] * 2 + [("back", "step")] * 2)


def _shown(app: LiveApp) -> str:
    """The first line of the status as the page shows it (Markdown marks gone)."""
    return app.readouts.status_md.content.split("\n")[0].replace("**", "")


RETRIES: list[int] = []  # scrub entries the page did not deliver and that were sent again


def _timed(page: Page, app: LiveApp, act: Any) -> Shown:
    """How long from ``act()``'s input until the page shows the session's new position in its
    status line and has drawn the frame after it. An entry the server never receives (the
    page busy redrawing) is sent again after 10 s, counted in RETRIES; the time then includes
    the wait."""
    before = app.session.status()
    # The status line is written last in a redraw: once the page shows it, it shows the rest.
    since = watch_for(page, " of ", gone=f"· event {_position(app)} of ")
    act()
    if not wait_until(lambda: app.session.status() != before, every=0.005, timeout=10):
        RETRIES.append(1)
        act()
    assert wait_until(lambda: app.session.status() != before, every=0.005, timeout=60)
    shown = wait_shown(page, since, timeout_s=60)
    assert f"event {_position(app)} of " in page_text(page), _shown(app)
    return shown


_WATCH_LONG_TASKS = """() => { window.__alp3dLast = performance.now();
  new PerformanceObserver(l => { for (const e of l.getEntries())
    window.__alp3dLast = Math.max(window.__alp3dLast, e.startTime + e.duration); })
  .observe({entryTypes: ['longtask']}); }"""


def _settle(page: Page, quiet_s: float = 1.0, timeout_s: float = 60.0) -> bool:
    """Wait until the page's main thread has had no long task (a frame, a scene update)
    for ``quiet_s``; False if it never settled within ``timeout_s``."""
    page.evaluate(_WATCH_LONG_TASKS)
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        idle_ms = page.evaluate("() => performance.now() - window.__alp3dLast")
        if idle_ms >= quiet_s * 1e3:
            return True
        time.sleep(0.1)
    return False


def _position(app: LiveApp) -> int:
    session = app.session
    assert isinstance(session, RecordedSession)
    return session.position


def inspect_steps(path: Path = SAMPLE) -> dict[str, Any]:
    """``inspect_step_ms`` (median and max over forward and back clicks) and
    ``inspect_scrub_ms`` (median and max over moves of the scrub bar to random points)."""
    if not Path(CHROMIUM).exists():
        return {"inspect_error": "no chromium"}
    session = RecordedSession(read_events(path))
    # As `alp3d inspect` opens it: paused after the first planning cycle.
    app = LiveApp(session.config, port=free_port(), session=session, start_playing=False,
                  first_cycle=True)
    steps: list[Shown] = []
    scrubs: list[Shown] = []
    try:
        with chromium_page() as page:
            t0 = time.perf_counter()
            page.goto(app.url)
            page.get_by_text("Step one planning cycle").wait_for(timeout=60_000)
            opened = _settle(page)  # a person starts clicking once the scene is up
            open_s = time.perf_counter() - t0 - 1.0  # without the quiet second it waits for
            for kind, label in CLICKS:
                button = (page.get_by_role("button", name=label, exact=True) if kind == "back"
                          else page.get_by_text(label))
                steps.append(_timed(page, app, button.click))
                time.sleep(0.3)
            sid = page.locator("label", has_text="Position (events").get_attribute("for")
            box = page.locator(f"div.mantine-Flex-root:has(label[for='{sid}']) input").last
            n = session.length
            for frac in (0.9, 0.1, 0.5, 0.97, 0.3, 0.0, 0.7):
                target = int(frac * n)
                if target == session.position:
                    continue

                def move(t: int = target) -> None:
                    box.fill(str(t))
                    box.press("Enter")
                scrubs.append(_timed(page, app, move))
                assert session.position == target, (session.position, target)
                time.sleep(0.3)
    finally:
        app.close()
    step_ms, scrub_ms = [x.ms for x in steps], [x.ms for x in scrubs]
    return {"inspect_step_ms_each": [round(x) for x in step_ms],
            "inspect_scrub_ms_each": [round(x) for x in scrub_ms],
            "inspect_step_ms": statistics.median(step_ms), "inspect_step_ms_max": max(step_ms),
            "inspect_scrub_ms": statistics.median(scrub_ms),
            "inspect_scrub_ms_max": max(scrub_ms),
            "inspect_step_outside_ms": statistics.median(x.outside_ms for x in steps),
            "inspect_scrub_outside_ms": statistics.median(x.outside_ms for x in scrubs),
            "inspect_retries": len(RETRIES),
            "inspect_events": session.length, "inspect_file": path.name,
            "inspect_open_s": open_s, "inspect_open_settled": opened}
