"""Child processes end with their parent: rerun's viewer behind ``alp3d replay --web`` and the
workers of ``alp3d e3``, on SIGTERM, on Ctrl-C (SIGINT) and even on SIGKILL; and an
interrupted run leaves the old results file as it was."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.browser import free_port, wait_until
from tests.raw_viser import alp3d_process

ROOT = Path(__file__).resolve().parents[1]


def descendants(pid: int) -> set[int]:
    """Every live process below ``pid``."""
    parent_of: dict[int, int] = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z":
                parent_of[int(d.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {c for c, p in parent_of.items() if p in frontier} - found
        found |= frontier
    return found


def alive(pids: set[int]) -> set[int]:
    """Those of ``pids`` still running (zombies count as gone)."""
    out = set()
    for p in pids:
        try:
            state = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            out.add(p)
    return out


def port_free(port: int) -> bool:
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
        return True


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGKILL])
def test_rerun_viewer_ends_with_replay(sig: signal.Signals) -> None:
    web, grpc = free_port(), free_port()
    with alp3d_process("replay", "--web", str(ROOT / "recordings" / "sample_e3.rrd"),
                       "--port", str(web), "--grpc-port", str(grpc),
                       ready="alp3d replay:") as (proc, _line):
        assert wait_until(lambda: not port_free(web), timeout=60), "the viewer never served"
        kids = descendants(proc.pid)
        assert kids, "no viewer process"
        os.kill(proc.pid, sig)
        proc.wait(timeout=20)
        assert wait_until(lambda: not alive(kids), timeout=10), f"left running: {alive(kids)}"
        assert wait_until(lambda: port_free(web) and port_free(grpc), timeout=10)
    if sig != signal.SIGKILL:
        assert proc.returncode in (0, 143), proc.returncode


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_e3_workers_end_with_e3_and_old_results_survive(sig: signal.Signals,
                                                        tmp_path: Path) -> None:
    out = tmp_path / "results.json"
    out.write_text('{"old": true}')
    proc = subprocess.Popen(
        # Long episodes (tens of seconds each), so a worker left behind would still be
        # inside one when the checks below give up.
        [sys.executable, "-m", "alp3d_cli", "e3", "--variants", "3d-alp", "--sims", "50000",
         "--seeds", "0", "--episodes", "4", "--workers", "2", "--out", str(out), "--quiet"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
        env={**os.environ, "MUJOCO_GL": "egl"})
    try:
        assert wait_until(lambda: len(descendants(proc.pid)) >= 2, timeout=60), "no workers"
        time.sleep(1.0)  # inside episodes, not starting up
        kids = descendants(proc.pid)
        os.kill(proc.pid, sig)
        proc.wait(timeout=30)
        assert wait_until(lambda: not alive(kids), timeout=8), f"left running: {alive(kids)}"
        assert out.read_text() == '{"old": true}'
        assert not [p for p in tmp_path.iterdir() if p.name != out.name]
        if sig == signal.SIGTERM:
            assert proc.returncode == 143
            assert proc.stderr is not None
            err = proc.stderr.read()
            assert "Traceback" not in err and err.strip().endswith("alp3d e3: terminated"), err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
