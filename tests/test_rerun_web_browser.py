"""rerun's web viewer serves the sample recording and it loads in headless chromium."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from alp3d_viz.record.recorder import web_viewer_url
from tests.browser import browser_context, free_port

pytestmark = pytest.mark.browser
SAMPLE = Path(__file__).resolve().parent.parent / "recordings" / "sample_e3.rrd"
ARTIFACTS = Path(__file__).resolve().parent.parent / "artifacts"


def test_web_viewer_loads_the_sample(tmp_path: Path) -> None:
    web, grpc = free_port(), free_port()
    cmd = [str(Path(sys.executable).parent / "rerun"), str(SAMPLE), "--web-viewer", "--bind",
           "127.0.0.1", "--web-viewer-port", str(web), "--port", str(grpc)]
    env = {"XDG_CONFIG_HOME": str(tmp_path / "cfg"), "XDG_DATA_HOME": str(tmp_path / "data"),
           "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}
    # Its own process group: bin/rerun is a wrapper that starts the real viewer as a child.
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
                            start_new_session=True)
    try:
        with browser_context() as ctx:
            page = ctx.new_page()  # type: ignore[attr-defined]
            errors: list[str] = []
            streamed: list[int] = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("response", lambda r: streamed.append(r.status)
                    if f":{grpc}/" in r.url else None)
            for _ in range(60):
                try:
                    page.goto(web_viewer_url(web, grpc), timeout=5_000)
                    break
                except Exception:
                    time.sleep(0.5)
            page.locator("canvas").first.wait_for(timeout=60_000)
            time.sleep(15)  # the wasm viewer decodes the recording
            ARTIFACTS.mkdir(exist_ok=True)
            page.screenshot(path=str(ARTIFACTS / "rerun_web.png"), timeout=90_000)
            assert "rerun" in page.title().lower()
            # The viewer fetched the recording from rerun's server (the UI itself is a canvas).
            assert streamed and all(200 <= s < 300 for s in streamed), streamed
            assert not errors, errors
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=10)
