"""Child processes that end with their parent.

A worker or a viewer started by an ``alp3d`` command must not outlive it, however it ends:
Ctrl-C, SIGTERM or even SIGKILL. On Linux the kernel sends the child a signal when its parent
dies (``PR_SET_PDEATHSIG``); elsewhere the commands' own clean-up is all there is.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import subprocess
import sys
from collections.abc import Sequence
from types import FrameType

__all__ = ["Terminated", "die_with_parent", "end_process", "ignore_interrupts",
           "spawn_bound", "terminate_on_sigterm"]

_PR_SET_PDEATHSIG = 1
# Run in the child between fork and the program: ask for SIGTERM when the parent dies, leave at
# once if it already has, then become the program. Only the standard library, so it starts fast.
_TRAMPOLINE = ("import ctypes, ctypes.util, os, signal, sys; "
               "libc = ctypes.CDLL(ctypes.util.find_library('c') or 'libc.so.6'); "
               "libc.prctl(1, int(signal.SIGTERM), 0, 0, 0); "
               "os.getppid() == int(sys.argv[1]) or sys.exit(143); "
               "os.execv(sys.argv[2], sys.argv[2:])")


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is, so that every clean-up a Ctrl-C runs (closing
    files, ending children) runs for it too."""


def _raise_terminated(_signum: int, _frame: FrameType | None) -> None:
    raise Terminated


def terminate_on_sigterm() -> None:
    """Turn SIGTERM into :class:`Terminated` in the main thread."""
    signal.signal(signal.SIGTERM, _raise_terminated)


def die_with_parent(sig: int = signal.SIGTERM) -> None:
    """Ask the kernel to send this process ``sig`` when its parent exits (Linux; a no-op
    elsewhere). Call it in the child: a pool initializer, or ``preexec_fn`` of a subprocess."""
    if not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0)
    if os.getppid() == 1:  # the parent died before the request: nobody will send it
        os.kill(os.getpid(), sig)


def ignore_interrupts() -> None:
    """Leave Ctrl-C to the parent: a terminal sends SIGINT to the whole process group, and a
    worker that raised KeyboardInterrupt would print its own traceback while the parent shuts
    the pool down in order."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def spawn_bound(cmd: Sequence[str]) -> subprocess.Popen[bytes]:
    """Start ``cmd`` (``cmd[0]`` an executable path) as a child the kernel ends when this
    process dies, even by SIGKILL (Linux; elsewhere a plain child)."""
    if not sys.platform.startswith("linux"):
        return subprocess.Popen(list(cmd))
    return subprocess.Popen([sys.executable, "-c", _TRAMPOLINE, str(os.getpid()), *cmd])


def end_process(proc: subprocess.Popen[bytes], grace_s: float = 5.0) -> None:
    """Ask ``proc`` to end (SIGTERM), and kill it if it has not within ``grace_s``."""
    if proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
