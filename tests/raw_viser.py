"""A bare websocket client that speaks viser's wire format, the way a script (or an attacker)
would, with none of the page's clamps: it learns the GUI from the server's messages and sends
GUI updates and clicks of its own."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import msgspec
import viser
import websockets.sync.client
import zstandard


class RawViserClient:
    """Connects to ``ws_url`` and keeps each GUI element's label and latest properties."""

    def __init__(self, ws_url: str) -> None:
        self._ws = websockets.sync.client.connect(
            ws_url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None)  # type: ignore[list-item]
        self.uuid_of: dict[str, str] = {}  # label -> uuid
        self.props: dict[str, dict[str, Any]] = {}  # uuid -> latest properties
        self.notifications: list[str] = []
        self._lock = threading.RLock()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        # viser counts a client as connected (and runs its connect callbacks) from its first
        # camera message.
        self.send("ViewerCameraMessage", wxyz=(1.0, 0.0, 0.0, 0.0), position=(1.0, 1.0, 1.0),
                  fov=1.0, near=0.01, far=100.0, image_height=480, image_width=640,
                  look_at=(0.0, 0.0, 0.0), up_direction=(0.0, 0.0, 1.0))

    def send(self, kind: str, **fields: Any) -> None:
        """Send one message of type ``kind``."""
        self._ws.send(msgspec.msgpack.encode({"type": kind, **fields}))

    def set(self, label: str, value: Any) -> None:
        """What typing into a field does, without the page's clamps."""
        self.send("GuiUpdateMessage", uuid=self.uuid(label), updates={"value": value})

    def click(self, label: str) -> None:
        """A button press."""
        self.send("GuiUpdateMessage", uuid=self.uuid(label), updates={"value": True})

    def uuid(self, label: str) -> str:
        """The id of the element labelled ``label`` (waits for the GUI to arrive)."""
        self.wait(lambda: label in self.uuid_of, f"a GUI element labelled {label!r}")
        return self.uuid_of[label]

    def texts(self) -> list[str]:
        """Every markdown element's current content."""
        with self._lock:
            return [p[k] for p in self.props.values() for k in ("_markdown", "content")
                    if isinstance(p.get(k), str)]

    def wait(self, ok: Callable[[], bool], what: str, timeout: float = 30.0) -> None:
        """Wait until ``ok()``; fail naming ``what``."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self._lock:
                if ok():
                    return
            time.sleep(0.05)
        raise AssertionError(f"timed out waiting for {what}")

    def close(self) -> None:
        """Disconnect."""
        self._ws.close()

    def _read(self) -> None:
        zstd = zstandard.ZstdDecompressor()
        try:
            for raw in self._ws:
                assert isinstance(raw, bytes)
                size, packed = (int.from_bytes(raw[k:k + 8], "little") for k in (0, 8))
                body = msgspec.msgpack.decode(
                    zstd.decompress(raw[16:16 + packed], max_output_size=size))
                with self._lock:
                    for m in body["messages"]:
                        self._take(m)
        except websockets.exceptions.ConnectionClosed:
            return

    def _take(self, m: dict[str, Any]) -> None:
        kind = m.get("type", "")
        if kind == "GuiUpdateMessage":
            self.props.setdefault(m["uuid"], {}).update(m["updates"])
        elif kind.startswith("Gui") and "uuid" in m and isinstance(m.get("props"), dict):
            props = dict(m["props"])
            if "value" in m:
                props["value"] = m["value"]
            self.props[m["uuid"]] = props
            if isinstance(props.get("label"), str):
                self.uuid_of[props["label"]] = m["uuid"]
        elif kind == "NotificationShowMessage":
            self.notifications.append(f"{m.get('props', {}).get('title', '')}: "
                                      f"{m.get('props', {}).get('body', '')}")


@contextlib.contextmanager
def alp3d_process(*args: str, ready: str, timeout: float = 120.0
                  ) -> Iterator[tuple[subprocess.Popen[str], str]]:
    """Run ``alp3d ARGS`` until the block ends; yields the process and the first line of its
    output that contains ``ready``. The process is ended (and waited for) however the block
    ends."""
    proc = subprocess.Popen([sys.executable, "-m", "alp3d_cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True,
                            env={**os.environ, "MUJOCO_GL": "egl"})
    assert proc.stdout is not None
    lines: list[str] = []
    end = time.monotonic() + timeout
    try:
        while time.monotonic() < end:
            line = proc.stdout.readline()
            if not line:
                raise AssertionError(f"alp3d {' '.join(args)} ended before {ready!r}:\n"
                                     + "".join(lines))
            lines.append(line)
            if ready in line:
                # Keep reading, so the process never blocks on a full pipe.
                threading.Thread(target=lines.extend, args=(proc.stdout,), daemon=True).start()
                yield proc, line.strip()
                return
        raise AssertionError(f"no {ready!r} within {timeout} s:\n" + "".join(lines))
    finally:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
