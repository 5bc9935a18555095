"""Writing files so that a failure never leaves a half-written or truncated one: the bytes go
to a temporary file beside the target, which replaces the target only once complete."""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from alp3d_core.errors import Alp3dError

__all__ = ["atomic_write_bytes", "atomic_write_text", "partial_path"]


def partial_path(path: Path) -> Path:
    """Where a file being written lives until it is complete (``.NAME.partial``)."""
    return path.with_name(f".{path.name}.partial")


def _umask() -> int:
    """This process's umask, without changing it (Linux reports it in /proc)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    old = os.umask(0o022)  # elsewhere: read it by setting it, and put it back at once
    os.umask(old)
    return old


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` all or nothing: on any failure (disk full, a file size
    limit, Ctrl-C) the old file is left as it was, and an :class:`Alp3dError` says why."""
    path = Path(path)
    if path.exists() and not path.is_file():
        raise Alp3dError(f"{path} is not a regular file; give a file path")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    try:
        # mkstemp makes the file private (0600); the result gets the old file's mode, or what
        # a plain open() would have given it.
        os.fchmod(fd, stat.S_IMODE(path.stat().st_mode) if path.exists() else
                  0o666 & ~_umask())
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        raise Alp3dError(f"could not write {path}: {exc.strerror or exc}; the old file, if "
                         "any, is unchanged") from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def atomic_write_text(path: str | Path, text: str) -> None:
    """:func:`atomic_write_bytes` for UTF-8 text."""
    atomic_write_bytes(path, text.encode())
