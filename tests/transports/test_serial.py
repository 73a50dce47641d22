"""serial:// through a real pseudo-terminal pair standing in for the receiver's serial port.

The test writes to the pty master what a receiver would send; SerialTransport reads the slave with
pyserial, exactly as it reads /dev/ttyUSB0. Closing the master makes pyserial's next read fail the
way an unplugged USB adapter does.
"""

from __future__ import annotations

import errno
import os
import random
import threading
import time

import pytest
import serial

from bodypad.errors import SourceURLError, TransportError
from bodypad.protocol import Framer, Hello, ImuModel, Packet, Sample, encode_packet
from bodypad.transports import open_source
from bodypad.transports.serial_port import SerialTransport, open_failure
from bodypad.transports.url import SourceURL
from tests.support.serial import repoint, write_all

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pseudo-terminals need POSIX")

N_SENSORS = 10
RATE_HZ = 200
BURST_S = 0.005


def transport(url: str) -> SerialTransport:
    return SerialTransport(SourceURL.parse(url))


def hello(sensor_id: int) -> Hello:
    return Hello(sensor_id, ImuModel.SIMULATED, 16, 2000, 0, RATE_HZ, (1, 2, 3), 0xB0D1_0000 + sensor_id)


def bursts(n_bursts: int, seed: int = 7, first_seq: int = 65_400) -> list[list[Sample]]:
    """One SAMPLE per sensor per burst; values span int16 (extremes and zero bytes included)."""
    rng = random.Random(seed)
    edge = (-32768, 32767, 0, 1, -1, 256, -256)

    def value() -> int:
        return rng.choice(edge) if rng.random() < 0.2 else rng.randint(-32768, 32767)

    out = []
    for k in range(n_bursts):
        seq = (first_seq + k) % 65536  # wraps during the run
        out.append([
            Sample(sid, seq, (k * 5000 + sid) % (1 << 32), (value(), value(), value()),
                   (value(), value(), value()))
            for sid in range(N_SENSORS)
        ])
    return out


class PacedWriter(threading.Thread):
    """Writes each burst of frames to `fd` at its scheduled time (every BURST_S seconds)."""

    def __init__(self, fd: int, frames: list[bytes]) -> None:
        super().__init__(daemon=True)
        self.fd, self.frames, self.error = fd, frames, None

    def run(self) -> None:
        try:
            start_s = time.monotonic()
            for i, data in enumerate(self.frames):
                delay_s = start_s + i * BURST_S - time.monotonic()
                if delay_s > 0:
                    time.sleep(delay_s)
                write_all(self.fd, data)
        except Exception as exc:  # surfaced by the test thread
            self.error = exc


def read_packets(t: SerialTransport, framer: Framer, want: int, limit_s: float) -> tuple[list[Packet], list]:
    """Read until `want` packets arrived or `limit_s` passed."""
    packets: list[Packet] = []
    chunks = []
    deadline_s = time.monotonic() + limit_s
    while len(packets) < want and time.monotonic() < deadline_s:
        for chunk in t.read(0.05):
            chunks.append(chunk)
            packets.extend(framer.feed(chunk.data))
    return packets, chunks


def test_ten_sensors_at_200_hz_arrive_intact(pty_pair):
    t = transport(f"serial://{os.ttyname(pty_pair['slave'])}?baud=921600")
    t.open()  # before writing: open() flushes input
    try:
        groups = bursts(int(2.0 / BURST_S))
        hellos = [hello(sid) for sid in range(N_SENSORS)]
        expected: list[Packet] = [*hellos] + [s for group in groups for s in group]
        frames = [b"".join(encode_packet(p) for p in hellos)]
        frames += [b"".join(encode_packet(s) for s in group) for group in groups]
        total_bytes = sum(map(len, frames))
        assert len(expected) == N_SENSORS + RATE_HZ * N_SENSORS * 2

        framer = Framer()
        writer = PacedWriter(pty_pair["master"], frames)
        t0_s = time.monotonic()
        writer.start()
        packets, chunks = read_packets(t, framer, len(expected), limit_s=8.0)
        writer.join(timeout=5.0)
        elapsed_s = time.monotonic() - t0_s
        assert writer.error is None
    finally:
        t.close()

    assert packets == expected
    assert framer.stats.frames_bad == 0
    assert framer.stats.resyncs == 0 and framer.stats.bytes_discarded == 0
    assert framer.pending_bytes == 0
    assert all(s.lost == 0 and s.duplicates == 0 for s in framer.stats.sequence.values())
    assert 1.9 < elapsed_s < 8.0  # paced like the real thing, not dumped at once
    status = t.status()
    assert status["bytes"] == total_bytes
    assert status["chunks"] == len(chunks)
    assert status["disconnects"] == 0 and status["reconnects"] == 0
    # Bytes are taken in bursts (in_waiting), not one read call per byte.
    assert len(chunks) < total_bytes / 50
    stamps = [c.t_s for c in chunks]
    assert stamps == sorted(stamps) and t0_s <= stamps[0] and stamps[-1] <= t0_s + elapsed_s


def test_unplug_and_replug_at_the_same_path(pty_pair, tmp_path):
    link = tmp_path / "usb-bodypad_receiver_0001-if00-port0"  # like /dev/serial/by-id/...
    link.symlink_to(os.ttyname(pty_pair["slave"]))
    t = transport(f"serial://{link}?reconnect_s=0.05")
    assert isinstance(open_source(t.url.raw), SerialTransport)
    t.open()
    framer = Framer()
    try:
        # Streaming before the unplug.
        before = [hello(3)] + [s for group in bursts(20, seed=1) for s in group if s.sensor_id == 3]
        write_all(pty_pair["master"], b"".join(map(encode_packet, before)))
        packets, _ = read_packets(t, framer, len(before), limit_s=2.0)
        assert packets == before
        assert t.status()["connected"] is True

        # Unplug: the device goes away under the open port and its alias dangles. (The freed
        # /dev/pts number may go to another process's pty at once, so the alias must not keep it.)
        repoint(link, tmp_path / "unplugged")
        os.close(pty_pair["master"])
        os.close(pty_pair["slave"])
        pty_pair["master"] = pty_pair["slave"] = None
        deadline_s = time.monotonic() + 2.0
        while t.status()["connected"] and time.monotonic() < deadline_s:
            assert t.read(0.02) == []
        status = t.status()
        assert status["connected"] is False
        assert status["disconnects"] == 1 and status["reconnects"] == 0
        # While it is gone, read() keeps returning [] and never waits longer than asked.
        for _ in range(10):
            start_s = time.monotonic()
            assert t.read(0.03) == []
            assert time.monotonic() - start_s < 0.25
        assert t.status()["connected"] is False
        assert "not found" in t.status()["last_error"]

        # Replug: a new device appears and the stable name is re-pointed to it atomically.
        pty_pair["master"], pty_pair["slave"] = os.openpty()
        repoint(link, os.ttyname(pty_pair["slave"]))
        deadline_s = time.monotonic() + 2.0
        while not t.status()["connected"] and time.monotonic() < deadline_s:
            assert t.read(0.02) == []
        assert t.status()["connected"] is True

        after = [hello(3)] + [s for group in bursts(30, seed=2) for s in group if s.sensor_id == 3]
        write_all(pty_pair["master"], b"".join(map(encode_packet, after)))
        packets, _ = read_packets(t, framer, len(after), limit_s=2.0)
        assert packets == after
    finally:
        t.close()
    status = t.status()
    assert status["disconnects"] == 1 and status["reconnects"] == 1
    assert status["port"] == str(link)
    assert framer.stats.frames_bad == 0


def test_read_times_out_with_no_data_and_close_is_idempotent(pty_pair):
    t = transport(f"serial://{os.ttyname(pty_pair['slave'])}")
    t.close()  # before open: harmless
    t.open()
    start_s = time.monotonic()
    assert t.read(0.1) == []
    assert 0.08 <= time.monotonic() - start_s < 0.6
    t.close()
    t.close()
    assert t.read(0.1) == []
    assert t.status()["connected"] is False


def test_disconnected_read_sleeps_at_most_timeout(pty_pair):
    t = transport(f"serial://{os.ttyname(pty_pair['slave'])}?reconnect_s=30")
    t.open()
    try:
        os.close(pty_pair["master"])
        pty_pair["master"] = None
        assert t.read(0.05) == []
        assert t.status()["connected"] is False
        start_s = time.monotonic()
        assert t.read(0.05) == []
        assert time.monotonic() - start_s < 0.5
    finally:
        t.close()


def test_missing_port_says_how_to_find_one():
    with pytest.raises(TransportError) as info:
        transport("serial:///dev/ttyUSB-bodypad-missing").open()
    message = str(info.value)
    assert "/dev/ttyUSB-bodypad-missing not found" in message
    assert "plug in the receiver" in message and "bodypad ports" in message
    assert "\n" not in message


def test_two_slashes_hint_three():
    with pytest.raises(TransportError, match=r"three slashes: serial:///dev/ttyUSB0"):
        transport("serial://dev/ttyUSB0").open()


def test_port_in_use_is_refused_with_the_fix(pty_pair):
    path = os.ttyname(pty_pair["slave"])
    first = transport(f"serial://{path}")
    first.open()
    try:
        with pytest.raises(TransportError, match="in use by another program"):
            transport(f"serial://{path}").open()
        shared = transport(f"serial://{path}?exclusive=false")
        shared.open()
        shared.close()
    finally:
        first.close()


def test_a_file_that_is_not_a_serial_port(tmp_path):
    path = tmp_path / "notes.txt"
    path.write_text("hello")
    with pytest.raises(TransportError, match="is not a serial port"):
        transport(f"serial://{path}").open()


def open_error_without_permission(path: str) -> str:
    """The message of opening `path` as a user who may not: a forked child drops root if needed."""
    url = f"serial://{path}"
    if os.geteuid() != 0:
        os.chmod(path, 0)  # the owner of the pty, without the mode bits
        with pytest.raises(TransportError) as info:
            transport(url).open()
        return str(info.value)
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # child: become nobody, try, report, exit without running pytest's teardown
        try:
            os.close(read_fd)
            os.setgid(65534)
            os.setuid(65534)
            try:
                transport(url).open()
                message = "opened"
            except TransportError as exc:
                message = str(exc)
            os.write(write_fd, message.encode())
        finally:
            os._exit(0)
    os.close(write_fd)
    with os.fdopen(read_fd, "rb") as pipe:
        message = pipe.read().decode()
    os.waitpid(pid, 0)
    return message


def test_permission_denied_names_the_group_fix(pty_pair):
    path = os.ttyname(pty_pair["slave"])
    message = open_error_without_permission(path)
    assert message.startswith(f"no permission to open serial port {path}")
    assert "dialout" in message and "uucp" in message and "log out and in" in message
    assert "\n" not in message


def test_windows_style_errors_are_recognised():
    # pyserial on Windows reports only text, no errno: these are its messages.
    missing = serial.SerialException("could not open port 'COM7': FileNotFoundError(2, 'The system cannot "
                                     "find the file specified.', None, 2)")
    assert "serial port COM7 not found" in str(open_failure("COM7", missing))
    other = serial.SerialException(errno.EIO, "could not open port /dev/ttyUSB0: [Errno 5] I/O error")
    assert str(open_failure("/dev/ttyUSB0", other)).startswith("cannot open serial port /dev/ttyUSB0: ")


@pytest.mark.parametrize(
    ("url", "expected"),
    [
        ("serial:///dev/ttyUSB0?baud=fast", "bad value 'fast' for 'baud'"),
        ("serial:///dev/ttyUSB0?baud=-9600", "must be > 0"),
        ("serial:///dev/ttyUSB0?reconnect_s=0", "must be > 0"),
        ("serial:///dev/ttyUSB0?speed=9600",
         "unknown option 'speed' (options: baud, exclusive, reconnect_s)"),
        ("serial://", "no serial port given"),
    ],
)
def test_bad_url_restates_the_grammar(url, expected):
    with pytest.raises(SourceURLError) as info:
        transport(url)
    assert expected in str(info.value)
    assert SerialTransport.GRAMMAR in str(info.value)


def test_options_and_status_shape(pty_pair):
    path = os.ttyname(pty_pair["slave"])
    t = transport(f"serial://{path}?baud=115200&reconnect_s=0.25")
    assert (t.port, t.baud, t.reconnect_s, t.exclusive) == (path, 115200, 0.25, True)
    with t:
        status = t.status()
    assert {"connected", "bytes", "chunks", "disconnects", "reconnects", "port"} <= status.keys()
    assert status["connected"] is True and status["port"] == path and status["baud"] == 115200
