"""How a recording stores raw events: one text value per event, JSON (``j:``) or, for large
events (frames), JSON compressed with zlib and base64-encoded (``z:``)."""

from __future__ import annotations

import base64
import json
import zlib

from alp3d_core.events import Event, event_from_dict, event_to_dict

__all__ = ["decode_event", "encode_event"]


def encode_event(event: Event) -> str:
    """An event as stored in a recording: JSON (``j:``), or for large events (frames) JSON
    zlib-compressed and base64-encoded (``z:``, about 5x smaller)."""
    raw = json.dumps(event_to_dict(event), separators=(",", ":"))
    if len(raw) < 4096:
        return "j:" + raw
    return "z:" + base64.b64encode(zlib.compress(raw.encode(), 6)).decode()


def decode_event(text: str) -> Event:
    """Inverse of :func:`encode_event`."""
    if text.startswith("j:"):
        return event_from_dict(json.loads(text[2:]))
    if text.startswith("z:"):
        return event_from_dict(json.loads(zlib.decompress(base64.b64decode(text[2:]))))
    raise ValueError("unknown event encoding")
