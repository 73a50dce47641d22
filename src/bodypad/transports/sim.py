"""`sim://` — simulated sensors speaking the real wire protocol, for demos, tests and benchmarks.

Grammar::

    sim://NAME[?rate_hz=200&sensors=10&seed=0&speed=1&duration_s=S&mag=false&loss=0]

NAME is a built-in body: ``still`` (standing quietly with postural sway, `bodypad.sim.standing`).
Options: ``rate_hz`` samples per second per sensor; ``sensors`` how many (1-10, the paper's
placement in order: chest, head, upper arms, forearms, thighs, shins); ``seed`` for noise, bias and
mounting; ``speed`` = times real time, or ``max`` for as fast as possible; ``duration_s`` ends the
stream (EndOfStream) after that much simulated time; ``mag`` sends 9-axis SAMPLE_MAG frames;
``loss`` drops that fraction of SAMPLE frames at random (seq gaps, as a lossy radio would).

Frames are HELLO at start and every 2 s, SAMPLE per tick, STATUS every second; one chunk per
sample tick holding every sensor's frame, the way a receiver forwards them. The source clock starts
at 0 and advances in simulated seconds. Same URL, same seed: identical bytes.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from bodypad.errors import EndOfStream, SourceURLError
from bodypad.protocol import Hello, ImuModel, Sample, Status, encode_packet
from bodypad.protocol.scaling import COUNTS_FULL_SCALE, STANDARD_GRAVITY_M_S2
from bodypad.sim.standing import DEFAULT_PLACEMENT, StandingBody, StandingParams
from bodypad.transports.base import Chunk, Transport
from bodypad.transports.url import Option, boolean, non_negative_float, positive_float, positive_int

BODIES = ("still",)
ACC_RANGE_G = 16
GYR_RANGE_DPS = 2000
MAG_RANGE_UT = 4912
HELLO_PERIOD_S = 2.0
STATUS_PERIOD_S = 1.0
#: At speed=max, simulate at most this much per read() so callers stay responsive.
MAX_BLOCK_S = 0.05


def _speed(text: str) -> float:
    return math.inf if text == "max" else positive_float(text)


def _fraction(text: str) -> float:
    value = float(text)
    if not 0.0 <= value < 1.0:
        raise ValueError("must be in [0, 1)")
    return value


def _sensor_count(text: str) -> int:
    value = positive_int(text)
    if value > len(DEFAULT_PLACEMENT):
        raise ValueError(f"at most {len(DEFAULT_PLACEMENT)}")
    return value


def _counts(values: np.ndarray, counts_per_unit: float) -> np.ndarray:
    """Quantise to int16 counts with clipping, as the IMU's ADC does."""
    return np.clip(np.rint(values * counts_per_unit), -32768, 32767).astype(int)


class SimTransport(Transport):
    scheme = "sim"
    GRAMMAR = "sim://still[?rate_hz=200&sensors=10&seed=0&speed=1|max&duration_s=S&mag=false&loss=0]"
    OPTIONS = {
        "rate_hz": Option(positive_float, 200.0, "samples per second per sensor"),
        "sensors": Option(_sensor_count, len(DEFAULT_PLACEMENT), "number of sensors, 1-10"),
        "seed": Option(int, 0, "random seed"),
        "speed": Option(_speed, 1.0, "times real time, or max"),
        "duration_s": Option(non_negative_float, None, "simulated seconds before the stream ends"),
        "mag": Option(boolean, False, "send magnetometer samples"),
        "loss": Option(_fraction, 0.0, "fraction of SAMPLE frames dropped"),
    }

    def __init__(self, url) -> None:
        super().__init__(url)
        if url.target not in BODIES:
            raise SourceURLError(f"{url.raw}: unknown simulated body {url.target!r} (built in: "
                                 f"{', '.join(BODIES)}); grammar: {self.GRAMMAR}")
        opts = self.options
        self.rate_hz: float = opts["rate_hz"]
        self.speed: float = opts["speed"]
        self.realtime = math.isfinite(self.speed)
        self.sensor_names = dict(enumerate(DEFAULT_PLACEMENT[: opts["sensors"]]))
        self._body = StandingBody(opts["sensors"], StandingParams(rate_hz=self.rate_hz, seed=opts["seed"]))
        self._loss_rng = np.random.default_rng(opts["seed"] + 1)
        self._tick = 0
        self._t0_mono: float | None = None
        self._next_hello_s = 0.0
        self._next_status_s = STATUS_PERIOD_S

    def open(self) -> None:
        self._t0_mono = time.monotonic()

    def close(self) -> None:
        self._t0_mono = None

    def _t_of(self, tick: int) -> float:
        return tick / self.rate_hz

    def now_s(self) -> float:
        if self.realtime and self._t0_mono is not None:
            return (time.monotonic() - self._t0_mono) * self.speed
        return self._t_of(max(self._tick - 1, 0))

    def read(self, timeout_s: float) -> list[Chunk]:
        duration = self.options["duration_s"]
        if duration is not None and self._t_of(self._tick) > duration + 1e-9:
            raise EndOfStream
        if self.realtime:
            due = self.now_s()
            if self._t_of(self._tick) > due:
                wait_s = min(timeout_s, (self._t_of(self._tick) - due) / self.speed)
                time.sleep(max(wait_s, 0.0))
                due = self.now_s()
            last = math.floor(due * self.rate_hz + 1e-9)
        else:
            last = self._tick + max(1, int(MAX_BLOCK_S * self.rate_hz)) - 1
        if duration is not None:
            last = min(last, math.floor(duration * self.rate_hz + 1e-9))
        if last < self._tick:
            return []
        return [self._count(c) for c in self._generate(self._tick, last)]

    def _generate(self, first: int, last: int) -> list[Chunk]:
        ticks = np.arange(first, last + 1)
        t_s = ticks / self.rate_hz
        per_sensor: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        acc_scale = COUNTS_FULL_SCALE / (ACC_RANGE_G * STANDARD_GRAVITY_M_S2)
        gyr_scale = COUNTS_FULL_SCALE / math.radians(GYR_RANGE_DPS)
        mag_scale = COUNTS_FULL_SCALE / MAG_RANGE_UT
        for sensor in self.sensor_names:
            acc, gyr, mag = self._body.block(t_s, sensor)
            per_sensor.append((_counts(acc, acc_scale), _counts(gyr, gyr_scale), _counts(mag, mag_scale)))
        keep = self._loss_rng.random((len(ticks), len(per_sensor))) >= self.options["loss"]
        chunks = []
        for row, tick in enumerate(ticks):
            t = float(t_s[row])
            frames = bytearray()
            if t + 1e-9 >= self._next_hello_s:
                frames += b"".join(encode_packet(self._hello(s)) for s in self.sensor_names)
                self._next_hello_s += HELLO_PERIOD_S
            t_us = int(round(t * 1e6)) & 0xFFFFFFFF
            for sensor, (acc, gyr, mag) in enumerate(per_sensor):
                if keep[row, sensor]:
                    frames += encode_packet(Sample(
                        sensor, int(tick) & 0xFFFF, t_us, tuple(acc[row]), tuple(gyr[row]),
                        tuple(mag[row]) if self.options["mag"] else None))
            if t + 1e-9 >= self._next_status_s:
                frames += b"".join(encode_packet(self._status(s, t)) for s in self.sensor_names)
                self._next_status_s += STATUS_PERIOD_S
            chunks.append(Chunk(t, bytes(frames)))
        self._tick = last + 1
        return chunks

    def _hello(self, sensor: int) -> Hello:
        return Hello(sensor, ImuModel.SIMULATED, ACC_RANGE_G, GYR_RANGE_DPS,
                     MAG_RANGE_UT if self.options["mag"] else 0, int(round(self.rate_hz)), (0, 1, 0),
                     0x51000000 + sensor, self.options["mag"])

    def _status(self, sensor: int, t_s: float) -> Status:
        # A 600 mAh LiPo draining slowly from 4.1 V.
        battery_mv = int(4100 - 0.05 * t_s)
        return Status(sensor, battery_mv, max(0, min(100, int((battery_mv - 3300) / 8))), -45 - sensor,
                      0, int(t_s * 1000) & 0xFFFFFFFF, 3000)

    def status(self) -> dict[str, Any]:
        status = super().status()
        status["sim_t_s"] = self._t_of(self._tick)
        return status
