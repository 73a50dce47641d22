"""The receiver's USB serial adapter unplugged and plugged back in while `bodypad run` is running.

A pseudo-terminal pair stands in for the adapter (../shared/TESTING.md): the test writes the
simulator's real frames, paced at 200 Hz, to the master; the pipeline reads the slave through
``serial://`` at a stable alias (like /dev/serial/by-id/...). Unplug closes the pty and points the
alias nowhere; replug opens a new pty at the alias. tests/transports/test_serial.py checks the
transport alone; here the whole loop keeps going: no crash, the held input released while the
source is gone and back afterwards, the session records both events, the status line says so.
"""

from __future__ import annotations

import os
import threading
import time

import pytest

from bodypad.cli.status_format import status_line
from bodypad.errors import EndOfStream
from bodypad.events import Press
from bodypad.files.session import SessionWriter, read_session
from bodypad.outputs import OutputStage, create_backend
from bodypad.pipeline import Pipeline
from bodypad.stages.fusion import FusionStage
from bodypad.transports import open_source
from tests.support.outputs import ScriptStage
from tests.support.serial import repoint, write_all

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pseudo-terminals need POSIX")

SIM = "sim://still?speed=max&rate_hz=200&sensors=10"


def wait_for(predicate, timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


class Receiver(threading.Thread):
    """Writes the simulator's chunks to the pty master in real time: `phase_s` seconds, an unplug, a replug."""

    def __init__(self, pty: dict, link, pipeline: Pipeline, phase_s: float = 0.6, gone_s: float = 0.7) -> None:
        super().__init__(daemon=True)
        self.pty, self.link, self.pipeline = pty, link, pipeline
        self.phase_s, self.gone_s = phase_s, gone_s
        self.sim = open_source(SIM)
        self.sent = 0  # SAMPLE chunks written
        self.error: BaseException | None = None
        self.unplugged_at = self.replugged_at = 0.0

    def stream(self, seconds: float) -> None:
        start = time.monotonic()
        t0 = None
        while time.monotonic() - start < seconds:
            try:
                chunks = self.sim.read(0.0)
            except EndOfStream:
                return
            for chunk in chunks:
                t0 = chunk.t_s if t0 is None else t0
                delay = start + (chunk.t_s - t0) - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                write_all(self.pty["master"], chunk.data)
                self.sent += 1

    def samples_seen(self) -> int:
        return min((s.samples for s in self.pipeline.sensors.sensors.values()), default=0)

    def run(self) -> None:
        try:
            self.sim.open()
            assert wait_for(lambda: self.pipeline.source.status().get("connected") is True)
            self.stream(self.phase_s)
            assert wait_for(lambda: self.samples_seen() >= self.sent - 1)  # read before the plug is pulled
            # Unplug.
            repoint(self.link, self.link.with_name("unplugged"))
            os.close(self.pty["master"])
            os.close(self.pty["slave"])
            self.pty["master"] = self.pty["slave"] = None
            self.unplugged_at = time.monotonic()
            time.sleep(self.gone_s)
            # Replug: a new device at the same alias; the stream goes on where the sensors are now.
            self.pty["master"], self.pty["slave"] = os.openpty()
            repoint(self.link, os.ttyname(self.pty["slave"]))
            self.replugged_at = time.monotonic()
            assert wait_for(lambda: self.pipeline.source.status().get("connected") is True)
            self.sim.read(0.0)
            self.stream(self.phase_s)
            time.sleep(0.2)
        except BaseException as exc:  # surfaced by the test thread
            self.error = exc
        finally:
            self.pipeline.stop("test done")


def test_unplug_and_replug_while_running(pty_pair, tmp_path):
    link = tmp_path / "usb-bodypad_receiver_0001-if00-port0"
    link.symlink_to(os.ttyname(pty_pair["slave"]))
    out = create_backend("record")
    output = OutputStage(out)  # default stall watchdog: 0.25 s without a tick releases everything
    session = tmp_path / "session.bpr"
    recorder = SessionWriter(session, {"sensor_names": {}})
    statuses: list[dict] = []
    pipeline = Pipeline(open_source(f"serial://{link}?reconnect_s=0.05"),
                        [FusionStage(), ScriptStage({0: [Press("w")]}), output], recorder=recorder,
                        status_interval_s=0.1, on_status=statuses.append)
    receiver = Receiver(pty_pair, link, pipeline)
    receiver.start()
    summary = pipeline.run(duration_s=15.0)
    receiver.join(timeout=5.0)
    assert receiver.error is None, receiver.error
    assert summary.reason == "test done"

    transport = summary.status["transport"]
    assert transport["disconnects"] == 1 and transport["reconnects"] == 1
    # Every sensor streamed before and after; frames cut by the unplug are at most one per sensor.
    for s in summary.status["sensors"]:
        assert s["samples"] >= receiver.sent - 2 * 10, s
    fusion = summary.status["stages"]["fusion"]["sensors"]
    assert len(fusion) == 10 and all(f["counters"]["used"] > 100 for f in fusion.values())
    # The held key went neutral while the adapter was gone, came back with the stream, and was released at the end.
    assert out.calls[:3] == [("press", "w"), ("release", "w"), ("press", "w")]
    assert out.calls[-1] == ("release", "w") and out.held.targets() == frozenset()
    assert output.stalls >= 1
    events = [e.data["event"] for e in read_session(session).events()]
    assert events == ["disconnected", "reconnected"]
    gone = [s for s in statuses if not s["transport"]["connected"]]
    assert gone and all("SOURCE DISCONNECTED" in status_line(s) for s in gone)
    assert all(s["stages"]["output"]["held"] == [] for s in gone if s["stages"]["output"]["stalls"])
    back = [s for s in statuses if s["transport"]["connected"] and s["transport"]["reconnects"] == 1]
    assert back and "SOURCE DISCONNECTED" not in status_line(back[-1])
