"""The viewer's web server: the page, its script, and a Server-Sent Events stream of frames.

`ViewerServer` binds 127.0.0.1 unless told otherwise (DESIGN.md, "Nothing listens beyond this
machine by default") and serves from a background thread (one more thread per connected browser):

    /             the page (static/index.html), /viewer.js, /viewer.css: all served from the package
    /stream       text/event-stream: ``hello`` once (topology, session), then ``frame`` events, and a
                  ``ping`` every `heartbeat_s` while no frame comes (the page's reconnect watchdog)
    /frame.json   the latest frame, the same JSON as a ``frame`` event (204 before the first one);
                  ``?id=N`` one of the recent frames by id (404 when it is no longer kept)
    /status.json  the server's own counters (`ViewerServer.status`)

Publishing never waits for a browser: `publish` stores the frame in a one-slot mailbox and wakes the
stream threads. Each stream thread sends the newest frame when its browser has taken the previous
one; frames published meanwhile are skipped (counted per client), never queued. Stream sockets get a
small send buffer so the kernel does not hold seconds of old frames either, and a browser that
takes nothing for `write_timeout_s` is disconnected.

On a loopback address the server also refuses requests whose Host header names another machine,
so a web page elsewhere cannot read the stream through DNS rebinding.
"""

from __future__ import annotations

import errno
import ipaddress
import itertools
import json
import logging
import secrets
import socket
import threading
import time
from collections import deque
from collections.abc import Mapping
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any
from urllib.parse import parse_qs

from bodypad.viewer.errors import ViewerAddressError, ViewerError, ViewerPortInUseError
from bodypad.viewer.frames import encode_frame, topology

log = logging.getLogger(__name__)

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
STATIC_FILES = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/index.html": ("index.html", "text/html; charset=utf-8"),
    "/viewer.js": ("viewer.js", "text/javascript; charset=utf-8"),
    "/viewer.css": ("viewer.css", "text/css; charset=utf-8"),
}
#: Frames kept for `ViewerServer.frame(id)` (tests and diagnostics look a published frame up by id).
RECENT_FRAMES = 600


class _Published:
    """One published frame: its id, raw content and (once a client needed it) its encoded bytes."""

    __slots__ = ("frame_id", "frame", "_data", "_lock")

    def __init__(self, frame_id: int, frame: Mapping[str, Any]) -> None:
        self.frame_id = frame_id
        self.frame = frame
        self._data: bytes | None = None
        self._lock = threading.Lock()

    def data(self, session: str) -> bytes:
        """JSON bytes, encoded by the first stream thread that needs them and shared by the others."""
        with self._lock:
            if self._data is None:
                self._data = encode_frame(self.frame, self.frame_id, session)
            return self._data


class _Client:
    """Counters of one connected stream (JSON-able through `as_dict`)."""

    def __init__(self, client_id: int, peer: str, sock: socket.socket) -> None:
        self.client_id = client_id
        self.peer = peer
        self.sock = sock
        self.connected_s = time.monotonic()
        self.sent = 0
        self.skipped = 0
        self.last_sent_id = 0

    def as_dict(self, latest_id: int) -> dict[str, Any]:
        """`behind`: frames published since the one this client last received (it will get only the newest)."""
        return {"id": self.client_id, "peer": self.peer, "sent": self.sent, "skipped": self.skipped,
                "behind": max(0, latest_id - self.last_sent_id), "last_sent_id": self.last_sent_id,
                "connected_s": round(time.monotonic() - self.connected_s, 3)}


class _HTTPServer(ThreadingHTTPServer):
    daemon_threads = True
    allow_reuse_address = True  # a restarted viewer gets its port back at once (TIME_WAIT sockets)
    viewer: ViewerServer


class _HTTPServer6(_HTTPServer):
    address_family = socket.AF_INET6


class ViewerServer:
    """HTTP + SSE server for the live page. `start()` binds and serves; `close()` stops (idempotent).

    `host` is the address to bind (127.0.0.1 by default; anything else exposes the stream to the
    network: only when the user asks). `port` 0 picks a free port; `port`/`url` give the real one
    after `start()`, and a restart keeps that port. `heartbeat_s` is the longest silence on a stream
    (s); `write_timeout_s` how long a browser may take nothing before it is dropped (s);
    `send_buffer_bytes` the stream sockets' kernel send buffer (bytes). Use as a context manager to
    start and close.
    """

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, *, heartbeat_s: float = 2.0,
                 write_timeout_s: float = 10.0, send_buffer_bytes: int = 32 * 1024) -> None:
        if not 0 <= int(port) <= 65535:
            raise ViewerAddressError(f"viewer port {port} is out of range: give --port 1-65535, or 0 to pick one")
        self.host = host
        self.requested_port = int(port)
        self.heartbeat_s = heartbeat_s
        self.write_timeout_s = write_timeout_s
        self.send_buffer_bytes = send_buffer_bytes
        #: Changes on every start, so a page knows frame ids started again.
        self.session = ""
        self._httpd: _HTTPServer | None = None
        self._thread: threading.Thread | None = None
        self._cond = threading.Condition()
        self._latest: _Published | None = None
        self._recent: deque[_Published] = deque(maxlen=RECENT_FRAMES)
        self._ids = itertools.count(1)
        self._clients: dict[int, _Client] = {}
        self._client_ids = itertools.count(1)
        self._closing = False
        self.published = 0
        self.connections = 0

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> ViewerServer:
        """Bind and serve in a background thread. Raises `ViewerPortInUseError` / `ViewerAddressError`."""
        if self._httpd is not None:
            return self
        try:
            server_class = _HTTPServer6 if ":" in self.host else _HTTPServer
            httpd = server_class((self.host, self.requested_port), _Handler)
        except OSError as exc:
            raise self._bind_error(exc) from None
        httpd.viewer = self
        self._httpd = httpd
        self.requested_port = self.port  # a restart (close, then start) gets the same port back
        self._closing = False
        self.session = secrets.token_hex(4)
        self._ids = itertools.count(1)
        self._latest = None
        self._recent.clear()
        self._thread = threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.1},
                                        name=f"bodypad-viewer:{self.port}", daemon=True)
        self._thread.start()
        if not _is_loopback(self.host):
            log.warning("viewer listening on %s: other machines on the network can watch the stream", self.url)
        return self

    def _bind_error(self, exc: OSError) -> ViewerError:
        where = f"{self.host}:{self.requested_port}"
        if exc.errno == errno.EADDRINUSE:
            return ViewerPortInUseError(f"viewer port {where} is already in use (another bodypad viewer?): "
                                        "pass --port with a free port, or --port 0 to pick one")
        if exc.errno in (errno.EACCES, errno.EPERM):
            return ViewerAddressError(f"not allowed to listen on {where}: ports below 1024 need privileges; "
                                      "pass --port 1024 or higher")
        return ViewerAddressError(f"cannot listen on {where}: {exc.strerror or exc}; "
                                  f"use an address of this machine such as {DEFAULT_HOST}")

    def close(self) -> None:
        """Stop serving, end every stream (browsers reconnect when a server comes back), free the port."""
        httpd, self._httpd = self._httpd, None
        if httpd is None:
            return
        with self._cond:
            self._closing = True
            clients = list(self._clients.values())
            self._cond.notify_all()
        for client in clients:  # unblocks a stream thread stuck writing to a browser that reads nothing
            try:
                client.sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        httpd.shutdown()
        httpd.server_close()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None

    def __enter__(self) -> ViewerServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def running(self) -> bool:
        return self._httpd is not None

    @property
    def port(self) -> int:
        """The bound port (the requested one before `start()`)."""
        return self._httpd.server_address[1] if self._httpd is not None else self.requested_port

    @property
    def address(self) -> tuple[str, int]:
        """(host, port) actually bound."""
        if self._httpd is None:
            return self.host, self.requested_port
        host, port = self._httpd.server_address[:2]
        return str(host), int(port)

    @property
    def url(self) -> str:
        host = self.address[0]
        if ":" in host:
            host = f"[{host}]"
        return f"http://{host}:{self.port}/"

    # ------------------------------------------------------------------ frames
    def publish(self, frame: Mapping[str, Any]) -> int:
        """Make `frame` (a `bodypad.viewer.frames.snapshot`) the latest; returns its id. Never blocks on I/O.

        The caller hands the frame over: it must not be mutated afterwards.
        """
        with self._cond:
            entry = _Published(next(self._ids), frame)
            self._latest = entry
            self._recent.append(entry)
            self.published += 1
            self._cond.notify_all()
        return entry.frame_id

    def frame(self, frame_id: int) -> Mapping[str, Any] | None:
        """A recently published frame's raw content by id (the last `RECENT_FRAMES`), else None."""
        with self._cond:
            for entry in reversed(self._recent):
                if entry.frame_id == frame_id:
                    return entry.frame
        return None

    def frame_json(self, frame_id: int) -> bytes | None:
        """A recently published frame (the last `RECENT_FRAMES`) as its ``frame`` event JSON, else None."""
        with self._cond:
            entry = next((e for e in reversed(self._recent) if e.frame_id == frame_id), None)
        return None if entry is None else entry.data(self.session)

    def latest_json(self) -> bytes | None:
        """The latest frame as the JSON a ``frame`` event carries, or None before the first."""
        latest = self._latest
        return None if latest is None else latest.data(self.session)

    def status(self) -> dict[str, Any]:
        """Counters: url, session, frames published, connections so far, and per connected client."""
        with self._cond:
            latest_id = self._latest.frame_id if self._latest is not None else 0
            clients = [c.as_dict(latest_id) for c in self._clients.values()]
        return {"url": self.url, "session": self.session, "running": self.running, "published": self.published,
                "connections": self.connections, "clients": clients}

    # ------------------------------------------------------------------ one stream (runs on its own thread)
    def _stream(self, handler: _Handler) -> None:
        sock = handler.connection
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, self.send_buffer_bytes)
        except OSError:
            pass
        sock.settimeout(self.write_timeout_s)
        handler.send_response(HTTPStatus.OK)
        handler.send_header("Content-Type", "text/event-stream; charset=utf-8")
        handler.send_header("Cache-Control", "no-store")
        handler.send_header("X-Accel-Buffering", "no")
        handler.end_headers()
        with self._cond:
            if self._closing:
                return
            client = _Client(next(self._client_ids), f"{handler.client_address[0]}:{handler.client_address[1]}",
                             sock)
            self._clients[client.client_id] = client
            self.connections += 1
        write = handler.wfile.write
        try:
            hello = {"session": self.session, **topology()}
            write(b"retry: 1000\nevent: hello\ndata: " + json.dumps(hello, separators=(",", ":")).encode() + b"\n\n")
            while True:
                with self._cond:
                    latest = self._latest
                    if not self._closing and (latest is None or latest.frame_id <= client.last_sent_id):
                        self._cond.wait(self.heartbeat_s)
                        latest = self._latest
                    if self._closing:
                        return
                if latest is None or latest.frame_id <= client.last_sent_id:
                    write(b"event: ping\ndata: {}\n\n")
                    continue
                if client.last_sent_id:
                    client.skipped += latest.frame_id - client.last_sent_id - 1
                write(b"event: frame\ndata: " + latest.data(self.session) + b"\n\n")
                client.sent += 1
                client.last_sent_id = latest.frame_id
        except (OSError, ValueError) as exc:  # the browser went away, or took nothing for write_timeout_s
            log.debug("viewer stream %s ended: %s", client.peer, exc)
        finally:
            with self._cond:
                self._clients.pop(client.client_id, None)


class _Handler(BaseHTTPRequestHandler):
    server: _HTTPServer
    server_version = "bodypad-viewer"
    protocol_version = "HTTP/1.0"

    def log_message(self, format: str, *args: Any) -> None:
        log.debug("viewer %s: " + format, self.address_string(), *args)

    def do_GET(self) -> None:
        viewer = self.server.viewer
        if not self._host_allowed(viewer):
            self._send(HTTPStatus.FORBIDDEN, b"this viewer answers only to its own address\n", "text/plain")
            return
        path = self.path.split("?", 1)[0]
        if path == "/stream":
            viewer._stream(self)
        elif path == "/frame.json":
            query = parse_qs(self.path.split("?", 1)[1]) if "?" in self.path else {}
            wanted = query.get("id", [""])[0]
            if wanted:
                data = viewer.frame_json(int(wanted)) if wanted.isdigit() else None
                if data is None:
                    self._send(HTTPStatus.NOT_FOUND, b"no such recent frame id\n", "text/plain")
                    return
            else:
                data = viewer.latest_json()
            if data is None:
                self._send(HTTPStatus.NO_CONTENT, b"", "application/json")
            else:
                self._send(HTTPStatus.OK, data, "application/json")
        elif path == "/status.json":
            self._send(HTTPStatus.OK, json.dumps(viewer.status()).encode(), "application/json")
        elif path in STATIC_FILES:
            name, content_type = STATIC_FILES[path]
            self._send(HTTPStatus.OK, _static(name), content_type)
        else:
            self._send(HTTPStatus.NOT_FOUND, b"not found: the viewer serves / and /stream\n", "text/plain")

    def _host_allowed(self, viewer: ViewerServer) -> bool:
        if not _is_loopback(viewer.host):
            return True
        host = (self.headers.get("Host") or "").strip().lower()
        if host.startswith("["):
            name = host[1:].split("]", 1)[0]
        else:
            name = host.rsplit(":", 1)[0] if host.count(":") == 1 else host
        return name in ("localhost", "") or _is_loopback(name)

    def _send(self, status: HTTPStatus, body: bytes, content_type: str) -> None:
        try:
            self.send_response(status)
            self.send_header("Content-Type", content_type)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            if body:
                self.wfile.write(body)
        except OSError:
            pass


def _static(name: str) -> bytes:
    return resources.files("bodypad.viewer").joinpath("static", name).read_bytes()


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False
