"""The server: loopback only by default, clear errors, latest-frame-only streams, clean restarts."""

import http.client
import json
import socket
import time

import pytest

from bodypad.errors import BodypadError
from bodypad.viewer import ViewerPortInUseError, ViewerServer
from bodypad.viewer.frames import snapshot
from tests.support.viewer import make_pose, open_stream


def get(server, path, host=None):
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=5)
    conn.request("GET", path, headers={"Host": host} if host else {})
    response = conn.getresponse()
    body = response.read()
    conn.close()
    return response.status, response.getheader("Content-Type"), body


def read_until(sock, marker, limit_s=5.0):
    data = b""
    deadline = time.monotonic() + limit_s
    while marker not in data and time.monotonic() < deadline:
        chunk = sock.recv(65536)
        if not chunk:
            break
        data += chunk
    return data


def non_loopback_ipv4():
    """An address of this machine other than 127.x, or None (no network interface)."""
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        probe.connect(("192.0.2.254", 9))  # no packet is sent: this only picks the outgoing interface
        address = probe.getsockname()[0]
    except OSError:
        return None
    finally:
        probe.close()
    return None if address.startswith("127.") or address == "0.0.0.0" else address


def test_binds_loopback_only_by_default():
    server = ViewerServer(port=0)
    assert server.host == "127.0.0.1"
    with server:
        assert server.address[0] == "127.0.0.1"
        assert server.url == f"http://127.0.0.1:{server.port}/"
        assert get(server, "/")[0] == 200
        other = non_loopback_ipv4()
        if other is not None:  # the same port on this machine's network address is closed
            with pytest.raises(OSError):
                socket.create_connection((other, server.port), timeout=2).close()


def test_port_in_use_is_a_one_line_user_error_with_the_fix(server):
    with pytest.raises(ViewerPortInUseError) as info:
        ViewerServer(port=server.port).start()
    message = str(info.value)
    assert isinstance(info.value, BodypadError) and "\n" not in message
    assert str(server.port) in message and "--port" in message


def test_out_of_range_port_is_a_user_error():
    with pytest.raises(BodypadError, match="--port"):
        ViewerServer(port=70000)


def test_serves_page_script_and_style_from_the_package(server):
    status, kind, page = get(server, "/")
    assert status == 200 and kind.startswith("text/html")
    assert b'id="bodypad-status"' in page and b'src="/viewer.js"' in page
    assert b"http://" not in page and b"https://" not in page  # nothing from elsewhere (no CDN)
    status, kind, script = get(server, "/viewer.js")
    assert status == 200 and "javascript" in kind and b"EventSource" in script
    assert b"http://" not in script and b"https://" not in script
    assert get(server, "/viewer.css")[0] == 200
    assert get(server, "/nothing")[0] == 404


def test_requests_for_another_host_name_are_refused(server):
    """DNS rebinding: a page on evil.example resolving to 127.0.0.1 must not read the stream."""
    assert get(server, "/frame.json", host=f"evil.example:{server.port}")[0] == 403
    assert get(server, "/frame.json", host=f"localhost:{server.port}")[0] == 204


def test_frame_json_is_the_latest_frame(server):
    assert get(server, "/frame.json")[0] == 204
    server.publish(snapshot(make_pose(t_s=1.0)))
    frame_id = server.publish(snapshot(make_pose(t_s=2.0)))
    status, _, body = get(server, "/frame.json")
    data = json.loads(body)
    assert status == 200 and data["id"] == frame_id == 2 and data["t_s"] == 2.0
    assert server.frame(1)["t_s"] == 1.0 and server.frame(99) is None


def test_stream_sends_hello_then_frames_then_pings(server):
    server.heartbeat_s = 0.2
    server.publish(snapshot(make_pose(t_s=0.5)))
    sock = open_stream(server.port)
    try:
        data = read_until(sock, b"event: frame")
        data += read_until(sock, b"event: ping")
    finally:
        sock.close()
    head, _, body = data.partition(b"\r\n\r\n")
    assert b"200 OK" in head and b"text/event-stream" in head
    events = [block for block in body.split(b"\n\n") if block]
    assert events[0].startswith(b"retry: 1000\nevent: hello\ndata: ")
    hello = json.loads(events[0].split(b"data: ", 1)[1])
    assert hello["session"] == server.session and len(hello["segments"]) == 14
    frame = json.loads(events[1].split(b"data: ", 1)[1])
    assert frame["id"] == 1 and frame["t_s"] == 0.5
    assert any(e.startswith(b"event: ping") for e in events[2:])


def test_a_reader_that_fell_behind_gets_the_newest_frame_only(server):
    sock = open_stream(server.port)
    try:
        read_until(sock, b"event: hello")
        with server._cond:  # the stream thread cannot look while ten frames are published
            for i in range(10):
                last = server.publish(snapshot(make_pose(t_s=float(i))))
        data = read_until(sock, f'"id":{last},'.encode())
    finally:
        sock.close()
    frames = [json.loads(line[6:]) for line in data.split(b"\n") if line.startswith(b"data: {\"v\"")]
    assert frames[-1]["id"] == last and len(frames) <= 2


def test_close_ends_streams_and_a_restart_keeps_the_port():
    server = ViewerServer(port=0).start()
    port, first_session = server.port, server.session
    sock = open_stream(port)
    read_until(sock, b"event: hello")
    server.close()
    assert read_until(sock, b"never", limit_s=3.0).endswith(b"") and sock.recv(10) == b""  # EOF, promptly
    sock.close()
    server.start()
    try:
        assert server.port == port and server.session != first_session
        assert get(server, "/")[0] == 200
    finally:
        server.close()
    server.close()  # idempotent


def test_a_browser_that_takes_nothing_is_dropped_after_the_write_timeout():
    with ViewerServer(port=0, write_timeout_s=0.5, send_buffer_bytes=4096) as server:
        stuck = open_stream(server.port, rcvbuf=2048)
        try:
            deadline = time.monotonic() + 10
            pose = make_pose()
            seen_client = False
            while time.monotonic() < deadline:
                server.publish(snapshot(pose, {"rules": {"padding": "x" * 4000}}))
                clients = server.status()["clients"]
                seen_client = seen_client or bool(clients)
                if seen_client and not clients:
                    break
                time.sleep(0.01)
            assert seen_client and server.status()["clients"] == []
        finally:
            stuck.close()


def test_publish_does_not_wait_for_a_stuck_stream():
    with ViewerServer(port=0, send_buffer_bytes=4096) as server:
        stuck = open_stream(server.port, rcvbuf=2048)
        try:
            big = {"rules": {"padding": "x" * 8000}}
            pose = make_pose()
            durations = []
            for _ in range(300):
                frame = snapshot(pose, big)
                started = time.perf_counter()
                server.publish(frame)
                durations.append(time.perf_counter() - started)
                time.sleep(0.002)
            client = server.status()["clients"][0]
        finally:
            stuck.close()
    assert server.published == 300 and client["sent"] <= 3 and client["behind"] >= 290  # stalled, not queued
    # publish never waits on the stuck socket: a blocking write would stall for write_timeout_s (10 s);
    # the bound leaves room for a loaded machine without turning this into a speed test
    assert max(durations) < 0.5
