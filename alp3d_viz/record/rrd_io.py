"""Reading recordings back: the raw event stream inside a ``.rrd``, with clear errors, and
whatever is complete of a file that was cut short.

An ``.rrd`` file is a 12-byte stream header and then messages, each a 16-byte header (kind,
payload length; little-endian u64) and its payload, ending with an end message and a footer.
A recording cut anywhere (a crash, ``kill -9``, a full disk, a partial copy) is read up to its
last complete message; if a message in between does not decode, up to the last prefix that
does. Its events are then kept up to the last complete E3 step, and one line says how much
was recovered and where the file stopped.
"""

from __future__ import annotations

import dataclasses
import struct
import tempfile
import warnings
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import rerun as rr
from rerun.chunk import RrdReader

from alp3d_core.errors import Alp3dError
from alp3d_core.events import EpisodeEnded, Event, StepEnded
from alp3d_viz.record.codec import FORMAT, MissingImage, decode_event
from alp3d_viz.record.rerun_sink import CAMERA_IMAGES, EVENTS_ENTITY

__all__ = ["Recording", "RecordingError", "read_events", "read_recording"]

_STREAM_HEADER = 12
_MESSAGE_HEADER = struct.Struct("<QQ")  # kind, payload length
_END = 0


class RecordingError(Alp3dError):
    """A file is not a readable alp3d recording."""


def _version_hint() -> str:
    return (f"this rerun-sdk ({rr.__version__}) reads .rrd files of its own and the previous "
            "minor version; `rerun rrd migrate` converts older ones")


@dataclasses.dataclass(frozen=True)
class Recording:
    """What a file held: its events, and a line saying what was lost if it was cut short."""

    events: list[Event]
    note: str | None  # None: the file was complete
    readable_bytes: int  # how much of the file is complete messages (all of it when whole)


def _message_ends(data: bytes) -> tuple[list[int], bool]:
    """Byte offsets at which each complete message ends, and whether the end message was
    reached."""
    ends, off = [], _STREAM_HEADER
    while off + _MESSAGE_HEADER.size <= len(data):
        kind, length = _MESSAGE_HEADER.unpack_from(data, off)
        end = off + _MESSAGE_HEADER.size + length
        if end > len(data):
            break
        ends.append(end)
        off = end
        if kind == _END:
            return ends, True
    return ends, False


def _chunks_of(path: Path) -> list[Any]:
    with warnings.catch_warnings():
        # stream(), not store(): it also reads files without a footer; rerun warns about
        # those, which is no news here.
        warnings.simplefilter("ignore")
        return list(RrdReader(path).stream().filter(
            content=[f"/{EVENTS_ENTITY}", *(f"/{e}" for e in CAMERA_IMAGES)]).to_chunks())


def _camera_images(chunks: list[Any]) -> dict[tuple[str, int], bytes]:
    """(entity, event index) -> the encoded camera image logged there."""
    out: dict[tuple[str, int], bytes] = {}
    for chunk in chunks:
        entity = str(chunk.entity_path).lstrip("/")
        if entity not in CAMERA_IMAGES:
            continue
        rb = chunk.to_record_batch()
        if "event" not in rb.schema.names or "EncodedImage:blob" not in rb.schema.names:
            continue
        for i, blob in zip(rb.column("event").to_pylist(),
                           rb.column("EncodedImage:blob").to_pylist()):
            if blob:
                out[(entity, int(i))] = bytes(blob[0])
    return out


def _readable_prefix(p: Path, data: bytes, ends: list[int]) -> tuple[list[Any], int]:
    """The chunks of the longest prefix of complete messages that rerun reads, and its
    length in bytes."""
    with tempfile.TemporaryDirectory(prefix="alp3d-rrd-") as tmp:
        cut = Path(tmp) / p.name

        def chunks(k: int) -> list[Any] | None:
            cut.write_bytes(data[:ends[k - 1]] if k else data[:_STREAM_HEADER])
            try:
                return _chunks_of(cut)
            except Exception:
                return None

        best = chunks(len(ends))
        if best is not None:
            return best, ends[-1] if ends else _STREAM_HEADER
        lo, hi = 0, len(ends)  # chunks(lo) reads (or lo == 0), chunks(hi) does not
        found: list[Any] = []
        while hi - lo > 1:
            mid = (lo + hi) // 2
            got = chunks(mid)
            if got is None:
                hi = mid
            else:
                lo, found = mid, got
        return found, ends[lo - 1] if lo else _STREAM_HEADER


def read_recording(path: str | Path) -> Recording:
    """Every event stored in a recording, in the order it was emitted; of a file cut short,
    those of its complete E3 steps, with a line saying so.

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
        data = p.read_bytes()
    except OSError as exc:
        raise RecordingError(f"{p} could not be read ({exc.strerror or exc})") from None
    if not data.startswith(b"RRF2") or len(data) < _STREAM_HEADER:
        raise RecordingError(f"{p} is not a readable rerun recording (it does not start like "
                             f"an .rrd file); {_version_hint()}")
    ends, complete = _message_ends(data)
    try:
        if complete:
            chunks, used = _chunks_of(p), len(data)
        else:
            chunks, used = _readable_prefix(p, data, ends)
    except Exception as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RecordingError(f"{p} is not a readable rerun recording ({first}); "
                             f"{_version_hint()}") from None
    if complete:
        return Recording(_decode(p, chunks), None, len(data))
    kept = _complete_steps(_decode(p, chunks, cut=True) if chunks else [])
    if not kept:
        raise RecordingError(f"{p} was cut short at byte {used:,} of {len(data):,} before its "
                             "first E3 step was complete: nothing to show")
    steps = sum(isinstance(e, StepEnded) for e in kept)
    return Recording(kept, f"{p} was cut short: recovered {steps} complete E3 "
                           f"step{'s' * (steps != 1)} ({len(kept):,} events); it stops at "
                           f"byte {used:,} of {len(data):,}, the rest is lost", used)


def _complete_steps(events: list[Event]) -> list[Event]:
    """``events`` up to the last StepEnded (or EpisodeEnded after it)."""
    last = max((i for i, e in enumerate(events) if isinstance(e, StepEnded)), default=-1)
    if last + 1 < len(events) and isinstance(events[last + 1], EpisodeEnded):
        last += 1
    return events[:last + 1]


def read_events(path: str | Path) -> list[Event]:
    """The events of :func:`read_recording` (of a file cut short: its complete steps)."""
    return read_recording(path).events


def _image_at(images: dict[tuple[str, int], bytes], index: int
              ) -> Callable[[str], bytes | None]:
    """The camera image an entity holds at event ``index``."""
    return lambda entity: images.get((entity, index))


def _decode(p: Path, chunks: list[Any], *, cut: bool = False) -> list[Event]:
    """The events in ``chunks`` by their index; of a file cut short (``cut``), only those
    before the first missing index."""
    rows: list[tuple[int, str, bytes]] = []
    images = _camera_images(chunks)
    for chunk in chunks:
        if str(chunk.entity_path).lstrip("/") != EVENTS_ENTITY:
            continue
        rb = chunk.to_record_batch()
        names = rb.schema.names
        if "format" in names:
            version = rb.column("format").to_pylist()[0]
            version = version[0] if isinstance(version, list) else version
            if not isinstance(version, int) or not 1 <= version <= FORMAT:
                raise RecordingError(
                    f"{p} is an alp3d recording of format {version!r}; this alp3d reads "
                    f"formats 1 to {FORMAT}: read it with a newer alp3d")
        if "event" not in names or "json" not in names:
            continue
        index = rb.column("event").to_pylist()
        values = rb.column("json").to_pylist()
        if "blob" in names:
            col = rb.column("blob")  # list<uint8>: one child array, sliced by offsets
            flat = col.values.to_numpy(zero_copy_only=False).tobytes()
            offsets = col.offsets.to_numpy()
            blobs = [flat[offsets[k]:offsets[k + 1]] for k in range(len(values))]
        else:  # format 1: no blobs
            blobs = [b""] * len(values)
        for i, v, b in zip(index, values, blobs):
            if v:
                rows.append((int(i), v[0] if isinstance(v, list) else v, b))
    if not rows and cut:
        return []
    if not rows:
        raise RecordingError(f"{p} holds no alp3d events (was it made by `alp3d record`?)")
    rows.sort(key=lambda r: r[0])
    if cut:
        gap = next((k for k, (i, _, _) in enumerate(rows) if i != rows[0][0] + k), len(rows))
        rows = rows[:gap]
    try:
        out = []
        for i, v, b in rows:
            try:
                out.append(decode_event(v, b, _image_at(images, i)))
            except MissingImage:
                if not cut:
                    raise
                break  # a cut file: the frame's image did not make it; nor did what follows
        return out
    except MissingImage as exc:
        raise RecordingError(f"{p}: an event could not be decoded ({exc})") from None
    except ValueError as exc:
        if "unknown event kind" in str(exc):
            kind = str(exc).split(";")[0].removeprefix("unknown event kind ")
            raise RecordingError(
                f"{p} holds events of a kind this alp3d does not know ({kind}): it was made by "
                "another alp3d version; record it again with `alp3d record`") from None
        raise RecordingError(f"{p}: an event could not be decoded ({exc})") from None
    except (KeyError, TypeError, zlib.error, OSError) as exc:
        raise RecordingError(f"{p}: an event could not be decoded ({exc})") from None
