"""``udp://`` — frames arriving as UDP datagrams (a Wi-Fi sensor node or a radio-to-network bridge).

Grammar::

    udp://HOST:PORT?allow=1,2,5-9&peers=192.168.1.20,192.168.1.0/24

``HOST`` is the local address to listen on. Left out (``udp://:7770``) it is 127.0.0.1, so nothing
listens beyond this machine unless an address is written; ``udp://0.0.0.0:7770`` listens on every
interface and logs a warning, because this source injects keyboard and mouse input and becomes
reachable from the network. IPv6 addresses go in brackets (``udp://[::1]:7770``). ``PORT`` 0 lets
the system pick a free port; `status()` reports the port actually bound.

Options:

- ``allow``: sensor ids (``1,2,5-9``, 0..254) whose frames are accepted. Each datagram is split on
  the 0x00 frame delimiter and every frame decoded; a frame from another sensor id is dropped and
  counted (``rejected_frames``, ``rejected_by_id``). Frames that do not decode are passed on
  unchanged, for the framer downstream to count (or to join with the rest of a frame split across
  datagrams by a stream bridge).
- ``peers``: sender addresses or networks (``192.168.1.20``, ``10.0.0.0/24``) whose datagrams are
  accepted; datagrams from anyone else are dropped and counted (``rejected_datagrams``).

Each accepted datagram is one `Chunk`, stamped with `time.monotonic()` in seconds when received.
"""

from __future__ import annotations

import errno
import ipaddress
import logging
import select
import socket
import time
from collections import Counter
from typing import Any

from bodypad.errors import SourceURLError, TransportError
from bodypad.protocol.framing import decode_encoded_frame
from bodypad.transports.base import Chunk, Transport
from bodypad.transports.url import Option, SourceURL, sensor_id_set

log = logging.getLogger(__name__)

DEFAULT_HOST = "127.0.0.1"

#: Datagrams taken in one `read` once the first has arrived (keeps one call short under a flood).
MAX_DATAGRAMS_PER_READ = 1024

_RECV_SIZE = 65535

IPNetwork = ipaddress.IPv4Network | ipaddress.IPv6Network
IPAddress = ipaddress.IPv4Address | ipaddress.IPv6Address


def peer_set(text: str) -> tuple[IPNetwork, ...]:
    """``192.168.1.20,10.0.0.0/24`` -> networks (a bare address is a one-address network)."""
    nets: list[IPNetwork] = []
    for part in filter(None, (p.strip() for p in text.split(","))):
        try:
            nets.append(ipaddress.ip_network(part, strict=False))
        except ValueError:
            raise ValueError(f"{part!r} is not an IP address or network") from None
    if not nets:
        raise ValueError("empty list")
    return tuple(nets)


def _normalise_ip(address: str) -> IPAddress | None:
    """A sender address as an ip_address; IPv4-mapped IPv6 becomes IPv4; None when unparsable."""
    try:
        ip = ipaddress.ip_address(address.split("%", 1)[0])
    except ValueError:
        return None
    if isinstance(ip, ipaddress.IPv6Address) and ip.ipv4_mapped is not None:
        return ip.ipv4_mapped
    return ip


def is_loopback(address: str) -> bool:
    """True when `address` (a numeric IP) is only reachable from this machine."""
    ip = _normalise_ip(address)
    return ip is not None and ip.is_loopback


class UdpTransport(Transport):
    """A bound UDP socket; every accepted datagram is one chunk of frames."""

    scheme = "udp"
    GRAMMAR = "udp://HOST:PORT?allow=1,2,5-9&peers=IP,IP (e.g. udp://:7770 listens on 127.0.0.1:7770)"
    OPTIONS = {
        "allow": Option(sensor_id_set, None, "sensor ids to accept, e.g. 1,2,5-9"),
        "peers": Option(peer_set, None, "sender addresses or networks to accept, e.g. 192.168.1.20"),
    }

    def __init__(self, url: SourceURL) -> None:
        super().__init__(url)
        self.host, self.port = self._split_target(url.target)
        self.allow: frozenset[int] | None = self.options["allow"]
        self.peers: tuple[IPNetwork, ...] | None = self.options["peers"]
        self._sock: socket.socket | None = None
        self._closed = False  # close() was called: read() returns [] from then on
        self.bound: tuple[str, int] | None = None
        self.datagrams = 0
        self.rejected_datagrams = 0
        self.rejected_frames = 0
        self.rejected_by_id: Counter[int] = Counter()
        self.last_peer: str | None = None

    def _split_target(self, target: str) -> tuple[str, int]:
        """``host:port`` / ``:port`` / ``[v6]:port`` -> (host, port); `SourceURLError` otherwise."""
        raw = self.url.raw
        target = target.removesuffix("/")
        if target.startswith("["):
            host, sep, rest = target[1:].partition("]")
            if not sep or not rest.startswith(":"):
                raise SourceURLError(
                    f"{raw}: write an IPv6 address as [ADDRESS]:PORT; grammar: {self.GRAMMAR}"
                )
            port_text = rest[1:]
        else:
            host, sep, port_text = target.rpartition(":")
            if not sep:
                raise SourceURLError(f"{raw}: no UDP port given; grammar: {self.GRAMMAR}")
            if "/" in target or ":" in host:
                raise SourceURLError(f"{raw}: expected HOST:PORT, found {target!r}; grammar: {self.GRAMMAR}")
        if not port_text.isdigit() or not 0 <= int(port_text) <= 65535:
            raise SourceURLError(
                f"{raw}: port {port_text!r} is not a number in 0..65535 (0 picks a free port); "
                f"grammar: {self.GRAMMAR}"
            )
        return host or DEFAULT_HOST, int(port_text)

    # -- life cycle -------------------------------------------------------------------------

    def open(self) -> None:
        """Bind the socket; `TransportError` with the fix when the address cannot be bound."""
        if self._sock is not None:
            return
        self._closed = False
        try:
            infos = socket.getaddrinfo(self.host, self.port, type=socket.SOCK_DGRAM, flags=socket.AI_PASSIVE)
        except socket.gaierror as exc:
            raise TransportError(
                f"cannot listen for UDP on {self.host!r}: {exc.strerror}; write an address of this machine "
                "(127.0.0.1, or 0.0.0.0 for every interface)"
            ) from exc
        # Prefer IPv4 when a name resolves to both (``localhost``): senders mostly write 127.0.0.1.
        family, _, _, _, sockaddr = min(infos, key=lambda info: info[0] != socket.AF_INET)
        sock = socket.socket(family, socket.SOCK_DGRAM)
        try:
            if hasattr(socket, "SO_EXCLUSIVEADDRUSE"):  # Windows: nobody else may bind this port
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_EXCLUSIVEADDRUSE, 1)
            sock.bind(sockaddr)
            sock.setblocking(False)
        except OSError as exc:
            sock.close()
            raise self._bind_failure(exc) from exc
        self._sock = sock
        name = sock.getsockname()
        self.bound = (name[0], name[1])
        if not is_loopback(self.bound[0]):
            log.warning(
                "udp source listening on %s:%d is reachable from the network and injects input into this "
                "machine; limit senders with ?peers= and sensors with ?allow=, or listen on 127.0.0.1",
                self.bound[0], self.bound[1],
            )

    def _bind_failure(self, exc: OSError) -> TransportError:
        where = f"{self.host}:{self.port}"
        if exc.errno == errno.EADDRINUSE or getattr(exc, "winerror", None) == 10048:
            return TransportError(
                f"UDP port {where} is already in use (another bodypad or program listens there): stop it or "
                f"pick another port, e.g. udp://{self.host}:{self.port + 1 if self.port < 65535 else 7770}"
            )
        if exc.errno == errno.EADDRNOTAVAIL:
            return TransportError(
                f"cannot listen on {self.host}: it is not an address of this machine; use 127.0.0.1, "
                "0.0.0.0 (every interface) or one of this machine's addresses"
            )
        if exc.errno in (errno.EACCES, errno.EPERM):
            return TransportError(f"no permission to listen on UDP {where}: use a port of 1024 or above")
        return TransportError(f"cannot listen for UDP on {where}: {exc.strerror or exc}")

    def close(self) -> None:
        """Close the socket. Safe to call twice or after a failed open."""
        self._closed = True
        sock, self._sock = self._sock, None
        if sock is not None:
            sock.close()

    # -- reading ----------------------------------------------------------------------------

    def read(self, timeout_s: float) -> list[Chunk]:
        """Wait up to `timeout_s` seconds for datagrams; return one chunk per accepted datagram."""
        sock = self._sock
        if sock is None:
            if self._closed:
                return []
            raise RuntimeError("UdpTransport.read() called before open()")
        ready, _, _ = select.select([sock], [], [], max(0.0, timeout_s))
        if not ready:
            return []
        chunks: list[Chunk] = []
        for _ in range(MAX_DATAGRAMS_PER_READ):
            try:
                data, sender = sock.recvfrom(_RECV_SIZE)
            except (BlockingIOError, InterruptedError):
                break
            except ConnectionResetError:
                continue  # Windows reports an earlier ICMP port-unreachable here; not our data
            t_s = time.monotonic()
            chunk = self._accept(data, sender[0], t_s)
            if chunk is not None:
                chunks.append(self._count(chunk))
        return chunks

    def _accept(self, data: bytes, sender: str, t_s: float) -> Chunk | None:
        if self.peers is not None:
            ip = _normalise_ip(sender)
            if ip is None or not any(ip in net for net in self.peers):
                self.rejected_datagrams += 1
                return None
        self.datagrams += 1
        self.last_peer = sender
        if self.allow is not None:
            data = self._filter_sensors(data, self.allow)
        return Chunk(t_s, data) if data else None

    def _filter_sensors(self, data: bytes, allow: frozenset[int]) -> bytes:
        """Drop the frames of sensor ids outside `allow`; everything else passes unchanged."""
        pieces = data.split(b"\x00")
        last = len(pieces) - 1
        out = bytearray()
        for i, piece in enumerate(pieces):
            if piece:
                packet = decode_encoded_frame(piece)
                if not isinstance(packet, str) and packet.sensor_id not in allow:
                    self.rejected_frames += 1
                    self.rejected_by_id[packet.sensor_id] += 1
                    continue
            out += piece
            if i < last:
                out += b"\x00"
        return bytes(out)

    def status(self) -> dict[str, Any]:
        """Base counters plus bound address, datagrams and what the peers/allow filters dropped."""
        host, port = self.bound if self.bound is not None else (self.host, self.port)
        return {
            **super().status(),
            "connected": self._sock is not None,
            "address": f"[{host}]:{port}" if ":" in host else f"{host}:{port}",
            "host": host,
            "port": port,
            "datagrams": self.datagrams,
            "rejected_datagrams": self.rejected_datagrams,
            "rejected_frames": self.rejected_frames,
            "rejected_by_id": dict(sorted(self.rejected_by_id.items())),
            "last_peer": self.last_peer,
        }

    def describe(self) -> str:
        status = self.status()
        return f"udp {status['address']}"
