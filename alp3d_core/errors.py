"""The project's one error root.

Every error alp3d raises on purpose derives from :class:`Alp3dError`, so a caller (or the
command line) can tell a user's mistake from a bug with a single ``except``.
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = ["Alp3dError", "AssetError", "ConfigError", "ConformanceError"]


class Alp3dError(Exception):
    """Base of every error raised deliberately by alp3d."""


class ConfigError(Alp3dError, ValueError):
    """A configuration field holds a value that is not allowed."""

    def __init__(self, owner: str, field: str, value: object, allowed: str) -> None:
        self.owner = owner
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{owner}.{field} = {value!r} is not allowed: {allowed}")


class AssetError(Alp3dError, RuntimeError):
    """The robot model could not be found or loaded."""


class ConformanceError(Alp3dError, TypeError):
    """A user-supplied part (world model, scorer, sampler) breaks its contract."""


def choices(values: Iterable[str]) -> str:
    """``one of 'a', 'b', 'c'`` for error messages."""
    return "one of " + ", ".join(repr(v) for v in values)
