"""udp:// on the loopback interface: a real sender socket, the transport's real bound socket."""

from __future__ import annotations

import logging
import socket
import sys
import time

import pytest

from bodypad.errors import SourceURLError, TransportError
from bodypad.protocol import Framer, Hello, ImuModel, Packet, Sample, Status, encode_packet
from bodypad.transports import open_source
from bodypad.transports.udp import UdpTransport
from bodypad.transports.url import SourceURL


def transport(url: str) -> UdpTransport:
    return UdpTransport(SourceURL.parse(url))


def sample(sensor_id: int, seq: int) -> Sample:
    return Sample(sensor_id, seq, seq * 5000, (seq % 300 - 150, -sensor_id, 0), (32767, -32768, seq % 7))


def hello(sensor_id: int) -> Hello:
    return Hello(sensor_id, ImuModel.SIMULATED, 16, 2000, 0, 200, (1, 0, 0), sensor_id)


@pytest.fixture
def sender():
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    yield sock
    sock.close()


def receive(t: UdpTransport, want_chunks: int, limit_s: float = 2.0) -> list:
    chunks: list = []
    deadline_s = time.monotonic() + limit_s
    while len(chunks) < want_chunks and time.monotonic() < deadline_s:
        chunks.extend(t.read(0.05))
    return chunks


def test_default_bind_is_loopback_on_a_free_port():
    with transport("udp://:0") as t:
        status = t.status()
        sock_name = t._sock.getsockname()
    assert status["host"] == "127.0.0.1" and status["connected"] is True
    assert status["port"] == sock_name[1] != 0
    assert status["address"] == f"127.0.0.1:{sock_name[1]}"
    assert sock_name[0] == "127.0.0.1"


def test_every_frame_arrives(sender):
    packets: list[Packet] = [hello(sid) for sid in range(10)]
    datagrams = [b"".join(map(encode_packet, packets))]
    for seq in range(100):
        group = [sample(sid, seq) for sid in range(10)]
        packets += group
        datagrams.append(b"".join(map(encode_packet, group)))
    packets.append(Status(4, 3700, 80, -60, 0, 123456, 2150))
    datagrams.append(encode_packet(packets[-1]))

    t = open_source("udp://:0")
    assert isinstance(t, UdpTransport)
    with t:
        port = t.status()["port"]
        t0_s = time.monotonic()
        for data in datagrams:
            sender.sendto(data, ("127.0.0.1", port))
        chunks = receive(t, len(datagrams))
        status = t.status()
    assert [c.data for c in chunks] == datagrams  # one chunk per datagram, bytes untouched
    assert all(t0_s <= c.t_s <= time.monotonic() for c in chunks)
    framer = Framer()
    received = [p for c in chunks for p in framer.feed(c.data)]
    assert received == packets
    assert framer.stats.frames_bad == 0
    assert status["datagrams"] == status["chunks"] == len(datagrams)
    assert status["bytes"] == sum(map(len, datagrams))
    assert status["last_peer"] == "127.0.0.1"


def test_allow_drops_other_sensor_ids_and_passes_garbage_through(sender):
    garbage = b"\x05\x01\x02\x03\x04\x05\x06\x00"  # a COBS block that is not a frame
    with transport("udp://127.0.0.1:0?allow=1,3-4") as t:
        port = t.status()["port"]
        sent: list[Packet] = []
        for seq in range(20):
            group = [sample(sid, seq) for sid in range(6)]
            sent += group
            sender.sendto(b"".join(map(encode_packet, group)), ("127.0.0.1", port))
        sender.sendto(garbage + encode_packet(sample(2, 99)) + encode_packet(hello(1)), ("127.0.0.1", port))
        sender.sendto(encode_packet(sample(5, 0)), ("127.0.0.1", port))  # nothing left: no chunk
        chunks = receive(t, 21)
        time.sleep(0.05)
        chunks += t.read(0.05)
        status = t.status()
    framer = Framer()
    received = [p for c in chunks for p in framer.feed(c.data)]
    assert received == [p for p in sent if p.sensor_id in (1, 3, 4)] + [hello(1)]
    assert framer.stats.frames_bad == 1  # the garbage block, counted downstream
    assert chunks[-1].data.startswith(garbage)
    assert status["rejected_frames"] == 20 * 3 + 2
    assert status["rejected_by_id"] == {0: 20, 2: 21, 5: 21}
    assert status["datagrams"] == 22 and status["chunks"] == 21


def test_peers_allowlist_rejects_other_senders(sender):
    with transport("udp://:0?peers=127.0.0.2,10.0.0.0/8") as t:
        port = t.status()["port"]
        sender.sendto(encode_packet(hello(1)), ("127.0.0.1", port))
        assert receive(t, 1, limit_s=0.2) == []
        assert t.status()["rejected_datagrams"] == 1
        if sys.platform.startswith("linux"):  # all of 127/8 is loopback on Linux
            other = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            try:
                other.bind(("127.0.0.2", 0))
                other.sendto(encode_packet(hello(2)), ("127.0.0.1", port))
            finally:
                other.close()
            [chunk] = receive(t, 1)
            assert chunk.data == encode_packet(hello(2))
            assert t.status()["last_peer"] == "127.0.0.2"


def test_port_in_use_names_the_fix():
    with transport("udp://:0") as first:
        port = first.status()["port"]
        with pytest.raises(TransportError) as info:
            transport(f"udp://127.0.0.1:{port}").open()
    message = str(info.value)
    assert f"UDP port 127.0.0.1:{port} is already in use" in message
    assert "pick another port" in message and "\n" not in message


def test_listening_beyond_loopback_warns(caplog):
    with caplog.at_level(logging.WARNING, logger="bodypad.transports.udp"):
        t = transport("udp://0.0.0.0:0")
        t.open()
        t.close()
    [record] = caplog.records
    assert "reachable from the network" in record.getMessage()
    assert "injects input" in record.getMessage()


def test_loopback_bind_does_not_warn(caplog):
    with caplog.at_level(logging.WARNING, logger="bodypad.transports.udp"):
        with transport("udp://localhost:0") as t:
            assert t.status()["host"] == "127.0.0.1"
    assert caplog.records == []


def test_ipv6_loopback():
    if not socket.has_ipv6:
        pytest.skip("no IPv6 on this machine")
    try:
        t = transport("udp://[::1]:0")
        t.open()
    except TransportError as exc:
        pytest.skip(f"IPv6 loopback unavailable: {exc}")
    with t:
        status = t.status()
        assert status["host"] == "::1" and status["address"] == f"[::1]:{status['port']}"
        sock = socket.socket(socket.AF_INET6, socket.SOCK_DGRAM)
        try:
            sock.sendto(encode_packet(hello(9)), ("::1", status["port"]))
        finally:
            sock.close()
        [chunk] = receive(t, 1)
    assert chunk.data == encode_packet(hello(9))


def test_unknown_host_is_a_transport_error():
    with pytest.raises(TransportError, match="cannot listen for UDP on 'no-such-host.invalid'"):
        transport("udp://no-such-host.invalid:7770").open()


def test_close_is_idempotent():
    t = transport("udp://:0")
    t.close()
    t.open()
    t.close()
    t.close()
    assert t.status()["connected"] is False
    assert t.read(0.01) == []


@pytest.mark.parametrize(
    ("url", "expected"),
    [
        ("udp://127.0.0.1", "no UDP port given"),
        ("udp://", "no UDP port given"),
        ("udp://:99999", "port '99999' is not a number in 0..65535"),
        ("udp://:seven", "port 'seven' is not a number"),
        ("udp://127.0.0.1:", "port '' is not a number"),
        ("udp://[::1]", "write an IPv6 address as [ADDRESS]:PORT"),
        ("udp://::1:7770", "expected HOST:PORT"),
        ("udp://:7770?allow=300", "bad value '300' for 'allow'"),
        ("udp://:7770?allow=", "bad value '' for 'allow'"),
        ("udp://:7770?peers=bob", "'bob' is not an IP address or network"),
        ("udp://:7770?port=1", "unknown option 'port' (options: allow, peers)"),
    ],
)
def test_bad_url_restates_the_grammar(url, expected):
    with pytest.raises(SourceURLError) as info:
        transport(url)
    assert expected in str(info.value)
    assert UdpTransport.GRAMMAR in str(info.value)
