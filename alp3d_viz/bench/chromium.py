"""Headless chromium for the benchmarks (and the browser tests): Debian's chromium through
Playwright, with the flags this machine needs (DESIGN.md; never `playwright install`)."""

from __future__ import annotations

import os
import socket
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

from playwright.sync_api import Page, ViewportSize, sync_playwright

__all__ = ["CHROMIUM", "FLAGS", "Shown", "click_until_shown", "free_port", "page", "page_text",
           "wait_shown", "wait_until", "watch_for"]

CHROMIUM = os.environ.get("ALP3D_CHROMIUM", "/usr/bin/chromium")
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--enable-unsafe-swiftshader"]


def free_port() -> int:
    """A TCP port free on 127.0.0.1 right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextmanager
def page(viewport: tuple[int, int] | None = (1400, 850)) -> Iterator[Page]:
    """A page of a fresh headless chromium (its own profile), closed afterwards;
    ``viewport`` None: chromium's default size."""
    with tempfile.TemporaryDirectory() as profile, sync_playwright() as p:
        size: ViewportSize | None = (None if viewport is None else
                                     {"width": viewport[0], "height": viewport[1]})
        ctx = p.chromium.launch_persistent_context(profile, executable_path=CHROMIUM,
                                                   headless=True, args=FLAGS, viewport=size)
        try:
            yield ctx.new_page()
        finally:
            ctx.close()


def page_text(p: Page) -> str:
    """Everything the page says, without a layout pass (unlike ``innerText``)."""
    return str(p.evaluate("document.body.textContent"))


# In the page: remembers when the first input event arrives (a pointer press, an edit of a
# field or the Enter key: a click, or an entry typed), then, once the page's text contains
# ``expected`` (and no longer ``gone``, when given), when the frame after that change has been
# drawn (two animation frames: the first runs before the paint that shows the change). Both
# times are the page's own clock, the input's from the event's time stamp (when it was made,
# not when a busy page got round to it). Watching mutations from inside, instead of polling
# the text from outside, keeps the measuring off the page's main thread.
_WATCH = """([expected, gone]) => {
  const w = window.__alp3dWatch = {input: null, text: null, shown: null};
  const input = (e) => {
    if (w.input === null && (e.type !== 'keydown' || e.key === 'Enter')) {
      w.input = e.timeStamp; } };
  const opts = {capture: true};
  document.addEventListener('pointerdown', input, opts);
  document.addEventListener('keydown', input, opts);
  document.addEventListener('input', input, opts);
  const drawn = () => requestAnimationFrame(() => requestAnimationFrame(() => {
    w.shown = performance.now();
    document.removeEventListener('pointerdown', input, opts);
    document.removeEventListener('keydown', input, opts);
    document.removeEventListener('input', input, opts); }));
  const watch = new MutationObserver(() => {
    const text = document.body.textContent;
    if (text.includes(expected) && (gone === null || !text.includes(gone))) {
      w.text = performance.now(); watch.disconnect(); drawn(); } });
  watch.observe(document.body, {subtree: true, childList: true, characterData: true});
}"""


@dataclass(frozen=True)
class Shown:
    """How long a change took to show, in milliseconds."""

    ms: float  # the page's clock: the input event until the frame after the change is drawn
    text_ms: float  # the same clock: the input event until the text changed
    outside_ms: float  # this process's clock around Playwright's calls, which adds its own
    # work on both ends (finding the element, waiting for it to hold still, polling for the
    # flag, the round trips)


def watch_for(p: Page, expected: str, gone: str | None = None) -> float:
    """Start watching the page for an input and then ``expected`` to show (and ``gone`` to
    go); see :func:`wait_shown`. Returns this process's clock (perf_counter seconds)."""
    p.evaluate(_WATCH, [expected, gone])
    return time.perf_counter()


def wait_shown(p: Page, since: float, timeout_s: float = 120.0) -> Shown:
    """Wait until what :func:`watch_for` (which returned ``since``) watches for shows and the
    frame after it is drawn."""
    p.wait_for_function("window.__alp3dWatch.shown !== null", polling="raf",
                        timeout=timeout_s * 1e3)
    outside = (time.perf_counter() - since) * 1e3
    watch = p.evaluate("window.__alp3dWatch")
    if watch["input"] is None:
        raise RuntimeError("the change showed, but no click, edit or Enter key reached the "
                           "page before it: nothing to time it from")
    start = float(watch["input"])
    return Shown(float(watch["shown"]) - start, float(watch["text"]) - start, outside)


def click_until_shown(p: Page, label: str, expected: str, timeout_s: float = 120.0) -> Shown:
    """How long from a click on the element with text ``label`` until the page shows
    ``expected`` and has drawn the frame after it."""
    since = watch_for(p, expected)
    p.get_by_text(label).click()
    return wait_shown(p, since, timeout_s)


def wait_until(predicate: Callable[[], bool], timeout: float = 60.0, every: float = 0.02) -> bool:
    """Poll ``predicate`` until it holds (True) or ``timeout`` seconds pass (False)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(every)
    return False
