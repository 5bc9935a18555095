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

__all__ = ["CHROMIUM", "FLAGS", "click_until_shown", "free_port", "page", "page_text", "wait_until"]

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


# Sets a flag once the page's text contains ``expected`` and the frame after that has been drawn
# (two animation frames: the first runs before the paint that shows the change). It watches
# mutations instead of polling the page's text from outside, which on a large page would
# keep the browser's main thread busy and slow what it measures.
_WATCH = """(expected) => {
  window.__alp3dShown = false;
  const drawn = () => requestAnimationFrame(() => requestAnimationFrame(() => {
    window.__alp3dShown = true; }));
  const watch = new MutationObserver(() => {
    if (document.body.textContent.includes(expected)) { watch.disconnect(); drawn(); } });
  watch.observe(document.body, {subtree: true, childList: true, characterData: true});
}"""


def click_until_shown(p: Page, label: str, expected: str, timeout_s: float = 120.0) -> float:
    """Milliseconds from a click on the element with text ``label`` until the page shows
    ``expected`` and has drawn the frame after it."""
    p.evaluate(_WATCH, expected)
    t = time.perf_counter()
    p.get_by_text(label).click()
    p.wait_for_function("window.__alp3dShown", polling="raf", timeout=timeout_s * 1e3)
    return (time.perf_counter() - t) * 1e3


def wait_until(predicate: Callable[[], bool], timeout: float = 60.0, every: float = 0.02) -> bool:
    """Poll ``predicate`` until it holds (True) or ``timeout`` seconds pass (False)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(every)
    return False
