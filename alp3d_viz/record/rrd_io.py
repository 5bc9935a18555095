"""Reading recordings back: the raw event stream inside a ``.rrd``, with clear errors."""

from __future__ import annotations

import warnings
import zlib
from pathlib import Path

import rerun as rr
from rerun.chunk import RrdReader

from alp3d_core.errors import Alp3dError
from alp3d_core.events import Event
from alp3d_viz.record.codec import decode_event
from alp3d_viz.record.rerun_sink import EVENTS_ENTITY

__all__ = ["RecordingError", "read_events"]


class RecordingError(Alp3dError):
    """A file is not a readable alp3d recording."""


def _version_hint() -> str:
    return (f"this rerun-sdk ({rr.__version__}) reads .rrd files of its own and the previous "
            "minor version; `rerun rrd migrate` converts older ones")


def read_events(path: str | Path) -> list[Event]:
    """Every event stored in a recording, in the order it was emitted.

    Raises:
        RecordingError: the file is missing, not an .rrd, from an unreadable rerun version,
            or holds no alp3d events.
    """

    p = Path(path)
    if p.is_dir():
        raise RecordingError(f"{p} is a folder; give a .rrd file (alp3d record --out)")
    if not p.is_file():
        raise RecordingError(f"{p}: no such file")
    try:
        # stream(), not store(): it also reads files without a footer (an interrupted run);
        # rerun warns about those, which is no news to the user here.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            chunks = RrdReader(p).stream().filter(content=f"/{EVENTS_ENTITY}").to_chunks()
    except Exception as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RecordingError(f"{p} is not a readable rerun recording ({first}); "
                             f"{_version_hint()}") from None
    rows: list[tuple[int, str]] = []
    for chunk in chunks:
        rb = chunk.to_record_batch()
        names = rb.schema.names
        if "event" not in names or "json" not in names:
            continue
        index = rb.column("event").to_pylist()
        values = rb.column("json").to_pylist()
        for i, v in zip(index, values):
            if v:
                rows.append((int(i), v[0] if isinstance(v, list) else v))
    if not rows:
        raise RecordingError(f"{p} holds no alp3d events (was it made by `alp3d record`?)")
    rows.sort()
    try:
        return [decode_event(v) for _, v in rows]
    except ValueError as exc:
        if "unknown event kind" in str(exc):
            kind = str(exc).split(";")[0].removeprefix("unknown event kind ")
            raise RecordingError(
                f"{p} holds events of a kind this alp3d does not know ({kind}): it was made by "
                "another alp3d version; record it again with `alp3d record`") from None
        raise RecordingError(f"{p}: an event could not be decoded ({exc})") from None
    except (KeyError, TypeError, zlib.error) as exc:
        raise RecordingError(f"{p}: an event could not be decoded ({exc})") from None
