"""Headless chromium for the benchmarks (and the browser tests): Debian's chromium through
Playwright, with the flags this machine needs (DESIGN.md; never `playwright install`)."""

from __future__ import annotations

import os
import socket
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from playwright.sync_api import Page, ViewportSize, sync_playwright

__all__ = ["CHROMIUM", "FLAGS", "click_until_shown", "free_port", "page", "page_text", "wait_shown",
           "wait_until", "watch_for"]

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


# Sets a flag once the page's text contains ``expected`` (and no longer ``gone``, when given)
# and the frame after that has been drawn (two animation frames: the first runs before the
# paint that shows the change). It watches mutations instead of polling the page's text from
# outside, which on a large page would keep the browser's main thread busy and slow what it
# measures.
_WATCH = """([expected, gone]) => {
  window.__alp3dShown = false;
  const drawn = () => requestAnimationFrame(() => requestAnimationFrame(() => {
    window.__alp3dShown = true; }));
  const watch = new MutationObserver(() => {
    const text = document.body.textContent;
    if (text.includes(expected) && (gone === null || !text.includes(gone))) {
      watch.disconnect(); drawn(); } });
  watch.observe(document.body, {subtree: true, childList: true, characterData: true});
}"""


def watch_for(p: Page, expected: str, gone: str | None = None) -> None:
    """Start watching the page for ``expected`` to show (and ``gone`` to go); see
    :func:`wait_shown`."""
    p.evaluate(_WATCH, [expected, gone])


def wait_shown(p: Page, timeout_s: float = 120.0) -> None:
    """Wait until what :func:`watch_for` watches for shows and the frame after it is drawn."""
    p.wait_for_function("window.__alp3dShown", polling="raf", timeout=timeout_s * 1e3)


def click_until_shown(p: Page, label: str, expected: str, timeout_s: float = 120.0) -> float:
    """Milliseconds from a click on the element with text ``label`` until the page shows
    ``expected`` and has drawn the frame after it."""
    watch_for(p, expected)
    t = time.perf_counter()
    p.get_by_text(label).click()
    wait_shown(p, timeout_s)
    return (time.perf_counter() - t) * 1e3


def wait_until(predicate: Callable[[], bool], timeout: float = 60.0, every: float = 0.02) -> bool:
    """Poll ``predicate`` until it holds (True) or ``timeout`` seconds pass (False)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(every)
    return False
