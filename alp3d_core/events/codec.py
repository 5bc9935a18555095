"""How events travel as plain data: a lossless, JSON-ready encoding of their fields, and a
fast positional constructor for the events the planner sends once per node.

Arrays travel as dtype, shape and raw bytes, the bytes as base64 text or, given a ``blob``,
appended to it with their place; non-finite floats by name. Nothing here knows the event
types: :mod:`alp3d_core.events.types` uses it.
"""

from __future__ import annotations

import base64
import dataclasses
from collections.abc import Callable
from dataclasses import MISSING
from typing import Any, TypeVar

import numpy as np

__all__ = ["decode_value", "encode_value", "event_to_dict", "positional_constructor"]


def encode_value(value: Any, blob: bytearray | None = None) -> Any:
    """``value`` as JSON-ready data; with ``blob``, its arrays' bytes are appended there and
    the data names their place (start, end) instead of holding them."""
    if isinstance(value, np.ndarray):
        if value.dtype.hasobject:
            raise ValueError(f"an array of dtype {value.dtype} cannot be encoded")
        arr = np.ascontiguousarray(value)
        if blob is not None:
            start = len(blob)
            blob += arr.tobytes()
            return {"__nd__": [arr.dtype.str, list(arr.shape), start, len(blob)]}
        data = base64.b64encode(arr.tobytes()).decode()
        return {"__nd__": [arr.dtype.str, list(arr.shape), data]}
    if isinstance(value, tuple):
        return [encode_value(v, blob) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return {"__float__": repr(value)}
    return value


def decode_value(value: Any, blob: bytes = b"") -> Any:
    """Inverse of :func:`encode_value`; ``blob``: the bytes its arrays were appended to."""
    if isinstance(value, dict) and "__nd__" in value:
        dtype, shape, *where = value["__nd__"]
        if len(where) not in (1, 2):
            raise ValueError(f"an array is [dtype, shape, base64] or [dtype, shape, start, "
                             f"end], not {value['__nd__']!r}")
        data = blob[where[0]:where[1]] if len(where) == 2 else base64.b64decode(where[0])
        return np.frombuffer(data, dtype=np.dtype(dtype)).reshape(shape).copy()
    if isinstance(value, dict) and "__float__" in value:
        return float(value["__float__"])
    if isinstance(value, list):
        return tuple(decode_value(v, blob) for v in value)
    return value


def event_to_dict(event: Any) -> dict[str, Any]:
    """``{"kind": ..., field: value, ...}`` with arrays encoded losslessly."""
    out: dict[str, Any] = {"kind": event.kind}
    for f in dataclasses.fields(event):  # type: ignore[arg-type]
        out[f.name] = encode_value(getattr(event, f.name))
    return out


E = TypeVar("E")


def positional_constructor(cls: type[E]) -> Callable[..., E]:
    """A constructor of the event class ``cls`` that takes its fields positionally, in
    declaration order, and builds the same frozen event as ``cls(**fields)``.

    It exists for the events the planner sends once per node: a frozen
    dataclass's keyword ``__init__`` sets each field through ``object.__setattr__`` and costs
    about 2.5x more, which a sink attached to the planner would otherwise pay millions of times.
    Like the dataclass machinery itself, the constructor is generated as source, so that it is
    one plain function call with a fixed signature.
    """
    fields = dataclasses.fields(cls)  # type: ignore[arg-type]
    namespace: dict[str, Any] = {"_new": object.__new__, "_cls": cls}
    params, body = [], []
    for f in fields:
        if f.default_factory is not MISSING:
            raise TypeError(f"{cls.__name__}.{f.name}: default factories are not supported")
        namespace[f"_set_{f.name}"] = getattr(cls, f.name).__set__  # the slot's own setter
        if f.default is not MISSING:
            namespace[f"_default_{f.name}"] = f.default
            params.append(f"{f.name}=_default_{f.name}")
        else:
            params.append(f.name)
        body.append(f"    _set_{f.name}(obj, {f.name})\n")
    source = (f"def make_{cls.__name__}({', '.join(params)}):\n    obj = _new(_cls)\n"
              + "".join(body) + "    return obj\n")
    exec(source, namespace)  # the source is built above from the field names alone
    made: Callable[..., E] = namespace[f"make_{cls.__name__}"]
    made.__doc__ = f"{cls.__name__}({', '.join(f.name for f in fields)}), positionally."
    return made
