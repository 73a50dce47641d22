"""For the viewer tests: poses (at rest, the simulator's truth), a pipeline in a thread, the stream, a browser."""

from __future__ import annotations

import contextlib
import shutil
import socket
import tempfile
import threading
from collections import OrderedDict
from collections.abc import Iterator, Sequence

import numpy as np

from bodypad.core.pose import Pose
from bodypad.core.skeleton import SEGMENT_INDEX, SEGMENT_NAMES, Skeleton
from bodypad.pipeline import Pipeline, Tick

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
COLOURS = {"ok": (53, 196, 106), "stale": (140, 147, 157), "rom": (255, 77, 77)}  # viewer.js COLOURS


def make_pose(t_s=1.25, **kw):
    """The rest pose at `t_s`, every segment fresh and calibrated; `kw` replaces any `Pose` field."""
    joints = Skeleton.from_height(1.75).rest_joint_positions_m((0.0, 0.0, 0.93))
    fields = dict(t_s=t_s, joint_m=joints, segment_quat=np.tile([1.0, 0, 0, 0], (14, 1)),
                  segment_fresh=np.ones(14, bool), segment_rate_rad_s=np.zeros((14, 3)), calibrated=True)
    fields.update(kw)
    return Pose(**fields)


class TruthPoseStage:
    """Stage ``truth-pose``: a `Tick` from `sim://` in, the simulator's true `Pose` at the tick's time out.

    Stands in for the skeleton stage. Truth is computed a page of `page_ticks` at a time (batched,
    much cheaper than per tick). `stale` / `rom` name segments reported stale / outside their range
    of motion. The last `keep` poses are kept by source time in `poses`.
    """

    name = "truth-pose"

    def __init__(self, simulation, *, stale: Sequence[str] = (), rom: Sequence[str] = (), keep: int = 4000,
                 page_ticks: int = 200) -> None:
        self.simulation = simulation
        self.rate_hz = simulation.rate_hz
        self.page_ticks = page_ticks
        self.fresh = np.ones(len(SEGMENT_NAMES), dtype=bool)
        self.fresh[[SEGMENT_INDEX[s] for s in stale]] = False
        self.rom = np.zeros(len(SEGMENT_NAMES), dtype=bool)
        self.rom[[SEGMENT_INDEX[s] for s in rom]] = True
        self.keep = keep
        self.poses: OrderedDict[float, Pose] = OrderedDict()
        self._page: tuple[int, object] | None = None
        self._lock = threading.Lock()

    def _truth(self, tick: int):
        page = tick // self.page_ticks
        if self._page is None or self._page[0] != page:
            first = page * self.page_ticks
            t = np.arange(first, first + self.page_ticks) / self.rate_hz
            self._page = (page, self.simulation.truth(t))
        truth = self._page[1]
        row = tick % self.page_ticks
        return truth.joint_m[row], truth.segment_quat[row]

    def process(self, tick: Tick) -> Pose:
        joint_m, segment_quat = self._truth(int(round(tick.t_s * self.rate_hz)))
        pose = Pose(t_s=tick.t_s, joint_m=joint_m.copy(), segment_quat=segment_quat.copy(),
                    segment_fresh=self.fresh.copy(), segment_rate_rad_s=np.zeros((len(SEGMENT_NAMES), 3)),
                    rom_flagged=self.rom.copy(), calibrated=True)
        with self._lock:
            self.poses[tick.t_s] = pose
            while len(self.poses) > self.keep:
                self.poses.popitem(last=False)
        return pose

    def pose_at(self, t_s: float) -> Pose | None:
        with self._lock:
            return self.poses.get(t_s)

    def close(self) -> None:
        pass


class PipelineThread:
    """Runs `pipeline.run()` in a background thread; `stop()` ends it and re-raises what it raised."""

    def __init__(self, pipeline: Pipeline, duration_s: float | None = None) -> None:
        self.pipeline = pipeline
        self.summary = None
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, args=(duration_s,), daemon=True)

    def _run(self, duration_s: float | None) -> None:
        try:
            self.summary = self.pipeline.run(duration_s)
        except BaseException as exc:  # re-raised in stop()
            self.error = exc

    def __enter__(self) -> PipelineThread:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def stop(self, timeout_s: float = 10.0):
        self.pipeline.stop()
        self._thread.join(timeout_s)
        assert not self._thread.is_alive(), "pipeline did not stop"
        if self.error is not None:
            raise self.error
        return self.summary


def chromium_available() -> bool:
    return shutil.which(CHROMIUM) is not None


@contextlib.contextmanager
def browser_page(width: int = 1000, height: int = 700) -> Iterator[object]:
    """A Playwright page in headless Debian Chromium (TESTING.md flags) with a fresh profile directory."""
    from playwright.sync_api import sync_playwright

    profile = tempfile.mkdtemp(prefix="bodypad-chromium-")
    try:
        with sync_playwright() as p:
            # Playwright takes the profile directory itself (it refuses --user-data-dir in args).
            context = p.chromium.launch_persistent_context(profile, executable_path=CHROMIUM, args=CHROMIUM_ARGS,
                                                           viewport={"width": width, "height": height})
            try:
                yield context.pages[0] if context.pages else context.new_page()
            finally:
                context.close()
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def open_stream(port, rcvbuf=None):
    """A socket that sent ``GET /stream`` to the viewer on `port` (receive buffer `rcvbuf` when given)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    if rcvbuf is not None:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    sock.settimeout(5)
    sock.connect(("127.0.0.1", port))
    sock.sendall(b"GET /stream HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n")
    return sock
