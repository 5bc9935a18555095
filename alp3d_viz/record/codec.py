"""How a recording stores raw events (recording format 4).

Each event is one row of the ``events`` entity: a ``json`` text with its fields and a
``blob`` of bytes. The text holds scalars, lists and names; every array is its dtype and
shape in the text (``__nd__``) and its raw bytes in the blob, where the text says. The pixels
of camera frames (real and imagined) go into the blob as encoded images (``__img__``):

* RGB as JPEG at quality :data:`JPEG_QUALITY` (lossless: PNG); a real frame's RGB that the
  recording also shows as a camera image is not stored twice: the event names that image's
  entity (``ref``) and the reader takes its JPEG at the event's index;
* depth in steps of 1 mm (so within 0.5 mm), up to 65.535 m, beyond MuJoCo's far plane
  here, as uint16 differences along each row, zlib-compressed (``zdelta-mm``; lossless: the
  float32 values, zlib-compressed);
* segmentation as its int16 labels, zlib-compressed, always lossless.

zlib, unlike PNG's encoder, lets other threads run while it works, and at level 3 it takes a
quarter of the time of the 16-bit PNGs of format 2 for about 25% more bytes.

Formats 1 (events as ``j:`` JSON, or ``z:`` zlib-compressed base64 JSON), 2 (depth and
segmentation as 16-bit PNGs) and 3 (arrays other than pixels as base64 inside the text) are
still read.
"""

from __future__ import annotations

import dataclasses
import io
import json
import zlib
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray
from PIL import Image

from alp3d_core.events import Event, event_from_dict
from alp3d_core.events.codec import encode_value

__all__ = ["FORMAT", "JPEG_QUALITY", "MissingImage", "decode_event", "encode_event", "jpeg"]


class MissingImage(ValueError):
    """A frame's RGB lives in a camera image the file does not hold (it was cut short)."""

FORMAT = 4
JPEG_QUALITY = 90
_PIXELS = ("rgb", "depth", "segmentation")
_DEPTH_STEP_M = 1e-3
_ZLIB_LEVEL = 3


def _png(a: NDArray[Any]) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(a).save(buf, format="PNG", compress_level=6)
    return buf.getvalue()


def _encode_pixels(name: str, a: NDArray[Any], lossless: bool) -> tuple[str, bytes]:
    if name == "rgb":
        if lossless:
            return "png", _png(np.ascontiguousarray(a, np.uint8))
        return "jpeg", jpeg(a)
    if name == "depth":
        if lossless:
            return "zlib", zlib.compress(np.ascontiguousarray(a).tobytes(), 6)
        steps = np.clip(np.rint(np.nan_to_num(a, nan=0.0) / _DEPTH_STEP_M), 0, 65535)
        rows = np.diff(steps.astype(np.uint16), axis=-1, prepend=np.uint16(0))  # wraps: exact
        return "zdelta-mm", zlib.compress(rows.tobytes(), _ZLIB_LEVEL)
    return "zlib", zlib.compress(np.ascontiguousarray(a).tobytes(), _ZLIB_LEVEL)


def _decode_pixels(codec: str, dtype: str, shape: list[int], data: bytes) -> NDArray[Any]:
    if codec == "zlib":
        return np.frombuffer(zlib.decompress(data), dtype=np.dtype(dtype)).reshape(shape).copy()
    if codec == "zdelta-mm":
        rows = np.frombuffer(zlib.decompress(data), dtype=np.uint16).reshape(shape)
        steps = np.cumsum(rows, axis=-1, dtype=np.uint16)  # the same wrap-around, undone
        return (steps.astype(np.float32) * np.float32(_DEPTH_STEP_M)).astype(np.dtype(dtype))
    img = np.array(Image.open(io.BytesIO(data)))
    if codec == "png-depth":
        img = img.astype(np.float32) * np.float32(_DEPTH_STEP_M)
    elif codec == "png-seg":
        img = img.astype(np.int32) - 32768
    if list(img.shape) != list(shape):
        raise ValueError(f"a frame decoded to shape {img.shape}, expected {tuple(shape)}")
    return img.astype(np.dtype(dtype), copy=False)


def jpeg(rgb: NDArray[np.uint8]) -> bytes:
    """RGB as the recording's JPEG."""
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb, np.uint8)).save(buf, format="JPEG",
                                                              quality=JPEG_QUALITY)
    return buf.getvalue()


_FIELDS: dict[type, tuple[str, ...]] = {}  # an event type's field names, in order


def _fields(event: Event) -> tuple[str, ...]:
    names = _FIELDS.get(type(event))
    if names is None:
        names = _FIELDS[type(event)] = tuple(
            f.name for f in dataclasses.fields(event))  # type: ignore[arg-type]
    return names


def encode_event(event: Event, *, lossless: bool = False,
                 rgb_ref: str | None = None) -> tuple[str, bytes]:
    """An event as stored in a recording: (JSON text, blob of raw arrays and encoded frames).
    ``rgb_ref``: the entity whose JPEG at this event's index holds the frame's RGB (not
    stored again)."""
    out: dict[str, Any] = {"kind": event.kind}
    blob = bytearray()
    for name in _fields(event):
        value = getattr(event, name)
        if name == "rgb" and rgb_ref is not None and isinstance(value, np.ndarray):
            out[name] = {"__img__": ["ref", value.dtype.str, list(value.shape), rgb_ref]}
        elif name in _PIXELS and isinstance(value, np.ndarray):
            codec, data = _encode_pixels(name, value, lossless)
            out[name] = {"__img__": [codec, value.dtype.str, list(value.shape), len(blob),
                                     len(blob) + len(data)]}
            blob += data
        else:
            out[name] = encode_value(value, blob)
    return json.dumps(out, separators=(",", ":")), bytes(blob)


def decode_event(text: str, blob: bytes = b"",
                 image: Callable[[str], bytes | None] | None = None) -> Event:
    """Inverse of :func:`encode_event`; also reads the rows of formats 1 to 3.
    ``image(entity)``: the encoded image that entity holds at this event's index (for
    ``ref`` frames)."""
    if text.startswith("j:"):
        return event_from_dict(json.loads(text[2:]))
    if text.startswith("z:"):
        import base64  # noqa: PLC0415 - format 1 only

        return event_from_dict(json.loads(zlib.decompress(base64.b64decode(text[2:]))))
    if not text.startswith("{"):
        raise ValueError("unknown event encoding")
    d = json.loads(text)
    for k, v in d.items():
        if isinstance(v, dict) and "__img__" in v:
            codec, dtype, shape, *where = v["__img__"]
            if codec == "ref":
                data = image(where[0]) if image is not None else None
                if data is None:
                    raise MissingImage(f"the {k} of a {d.get('kind')} event lives in "
                                     f"{where[0]}, which has no image at that event")
                d[k] = _decode_pixels("jpeg", dtype, shape, data)
            else:
                d[k] = _decode_pixels(codec, dtype, shape, blob[where[0]:where[1]])
    return event_from_dict(d, blob)
