"""Who may drive a live debugger reachable beyond this machine.

With a token, the server keeps one secret in the websocket's path: the printed address makes
the page connect to ``ws://HOST:PORT/TOKEN``. A client that connected with it drives the
session; any other client gets a view-only page: it sees everything, and every message it sends
that would change something (GUI updates, button clicks, scene clicks, uploads, share requests)
is dropped before viser handles it, with a notification saying so. Camera moves stay with the
client that makes them, so a viewer can still look around.

viser has no hook for this; the gate wraps two parts of its websocket server (the connect
callbacks and the incoming-message dispatch), which the pinned viser version keeps stable and
``tests/test_bad_input.py`` checks through a real websocket.
"""

from __future__ import annotations

import hmac
import secrets
import socket
from collections.abc import Callable, Coroutine
from typing import Any
from urllib.parse import unquote

import viser

__all__ = ["LOCAL_HOSTS", "AccessGate", "needs_token", "new_token"]

LOCAL_HOSTS = ("127.0.0.1", "localhost", "::1")  # addresses only this machine reaches


def new_token() -> str:
    """A random token for one server run (128 bits, URL-safe)."""
    return secrets.token_urlsafe(16)


def _public_host(host: str) -> str:
    """The address to print for a server bound to ``host`` (a name others can reach for
    the any-address binds)."""
    return socket.gethostname() if host in ("0.0.0.0", "::", "") else host


class AccessGate:
    """Lets only clients with the token change the session (all clients when ``token`` is
    None)."""

    def __init__(self, server: viser.ViserServer, token: str | None) -> None:
        self.token = token
        self._allowed: set[int] = set()
        ws = server._websock_server
        self._connections: dict[int, Any] = ws._live_connections
        if token is None:
            return
        dispatch: Callable[..., Coroutine[Any, Any, None]] = ws._handle_incoming_message
        ws.on_client_connect(self._on_connect)  # runs before the client's first message
        ws.on_client_disconnect(lambda conn: self._allowed.discard(conn.client_id))
        server.on_client_connect(self._tell_viewer)

        async def gated(client_id: int, message: Any) -> None:
            if client_id in self._allowed:
                await dispatch(client_id, message)

        ws._handle_incoming_message = gated  # type: ignore[method-assign]

    def url(self, host: str, port: int) -> str:
        """The address to open: with the token in the websocket's path when there is one."""
        h = _public_host(host)
        h = f"[{h}]" if ":" in h else h
        if self.token is None:
            return f"http://{h}:{port}"
        return f"http://{h}:{port}/?websocket=ws://{h}:{port}/{self.token}"

    def may_drive(self, client_id: int) -> bool:
        """Whether this client's messages reach the session."""
        return self.token is None or client_id in self._allowed

    def _on_connect(self, conn: Any) -> None:
        assert self.token is not None
        ws = self._connections.get(conn.client_id)
        path = unquote(ws.request.path if ws is not None and ws.request is not None else "")
        given = path.partition("?")[0].strip("/")
        if hmac.compare_digest(given.encode(), self.token.encode()):
            self._allowed.add(conn.client_id)

    def _tell_viewer(self, client: viser.ClientHandle) -> None:
        if not self.may_drive(client.client_id):
            client.add_notification(
                "View only", "This page was opened without the server's token: you can watch "
                "and move the camera, but changes are ignored. Open the address that "
                "alp3d live printed to drive the planner.", auto_close_seconds=None,
                with_close_button=True)


def needs_token(host: str, expose: bool, no_token: bool) -> bool:
    """Whether a server on ``host`` asks for a token: exposed servers do, unless the user
    says the network is trusted."""
    return (expose or host not in LOCAL_HOSTS) and not no_token
