"""Headless chromium through Playwright, as DESIGN.md prescribes (never `playwright install`)."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator

import pytest
from playwright.sync_api import sync_playwright

from alp3d_viz.bench.chromium import CHROMIUM, FLAGS, free_port, wait_until

__all__ = ["browser_context", "free_port", "wait_until"]


@contextlib.contextmanager
def browser_context() -> Iterator[object]:
    """A fresh persistent chromium context (its own user-data dir)."""
    if not os.path.exists(CHROMIUM):
        pytest.fail(f"{CHROMIUM} is missing: run scripts/system-deps.sh (Debian's chromium)")

    profile = tempfile.mkdtemp(prefix="alp3d-chromium-")
    try:
        with sync_playwright() as p:
            ctx = p.chromium.launch_persistent_context(
                profile, executable_path=CHROMIUM, headless=True, args=FLAGS,
                viewport={"width": 1400, "height": 850})
            try:
                yield ctx
            finally:
                ctx.close()
    finally:
        shutil.rmtree(profile, ignore_errors=True)
