"""`sim://` — a simulated body wearing IMUs, speaking the real wire protocol (demos, tests, benchmarks).

Grammar::

    sim://NAME[?OPTIONS]            a built-in scenario: still (default body), fps-demo, flight-demo,
                                    slides-demo, calibration, tour
    sim://PATH.yaml[?OPTIONS]       a scenario file (format: bodypad.sim.scenario), e.g.
                                    sim://my-moves.yaml or sim:///abs/path/moves.yaml
    sim://bvh?file=PATH[&OPTIONS]   a motion capture clip retargeted onto the body (bodypad.sim.retarget)

    OPTIONS: rate_hz=200 & sensors=10 & seed=0 & speed=1|max & duration_s=S|end & mag=false & loss=0
             & noise=mpu6050|mpu6050-raw|none & jitter_us=US & mount=random|aligned & height_m=1.75
             & acc_range_g=2|4|8|16 & gyr_range_dps=250|500|1000|2000 & dropout=ID:T0-T1[,ID:T0-T1…]

``rate_hz`` samples per second per sensor; ``sensors`` how many (1-10, the paper's placement in
order: chest, head, left/right upper arm, left/right forearm, left/right thigh, left/right shin);
``seed`` for noise, offsets, mounting, sway and losses; ``speed`` times real time, or ``max`` for as
fast as possible; ``duration_s`` ends the stream (EndOfStream) after that much simulated time, ``end``
at the scenario's or clip's scripted end (a BVH clip always ends there); without it a scenario keeps
doing its last step for ever; ``mag`` sends 9-axis SAMPLE_MAG frames; ``loss`` drops that fraction
of SAMPLE frames at random (sequence gaps, as a lossy radio would); ``noise`` the IMU error model
(bodypad.sim.sensor_model: MPU-6050 datasheet noise after offset calibration, uncalibrated, or
none), ``jitter_us`` overrides its sample-time jitter (standard deviation, microseconds); ``mount``
how boards sit on their segments; ``height_m`` the body height the segment lengths follow;
``acc_range_g`` / ``gyr_range_dps`` the full-scale ranges (int16 counts clip beyond them);
``dropout`` silences a sensor id from T0 to T1 seconds (it resumes afterwards; its STATUS then counts
the samples it could not send).

Frames are HELLO at start and every 2 s, SAMPLE (or SAMPLE_MAG) per tick, STATUS every second; one
chunk per sample tick holding every sensor's frame, the way a receiver forwards them. The source
clock starts at 0 and advances in simulated seconds; each node's device clock (``t_device_us``)
runs from its own power-on, 0.5-3 s before the stream began, plus its sample-time jitter. Same
URL, same seed: identical bytes.

`SimTransport.simulation` is the `bodypad.sim.Simulation` behind the stream: ground truth (segment
orientations, joint positions, gesture events, heel strikes) for tests and benchmarks.
`sensor_names` maps sensor id to placement name.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from bodypad.errors import BodypadError, EndOfStream, SourceURLError
from bodypad.protocol import Hello, ImuModel, Status, encode_packet
from bodypad.sim.placement import DEFAULT_PLACEMENT
from bodypad.sim.sensor_model import ACC_RANGES_G, GYR_RANGES_DPS, MAG_RANGE_UT, PRESETS
from bodypad.sim.simulation import Dropout, Simulation
from bodypad.sim.wire import sample_frames
from bodypad.transports.base import Chunk, Transport
from bodypad.transports.url import Option, boolean, non_negative_float, positive_float, positive_int

HELLO_PERIOD_S = 2.0
STATUS_PERIOD_S = 1.0
#: At speed=max, simulate at most this much per read() so callers stay responsive.
MAX_BLOCK_S = 0.05
GRAMMAR = ("sim://NAME|PATH.yaml|bvh?file=PATH[&rate_hz=200&sensors=10&seed=0&speed=1|max&duration_s=S|end"
           "&mag=false&loss=0&noise=mpu6050|mpu6050-raw|none&jitter_us=US&mount=random|aligned&height_m=1.75"
           "&acc_range_g=16&gyr_range_dps=2000&dropout=ID:T0-T1,...]")


def _speed(text: str) -> float:
    return math.inf if text == "max" else positive_float(text)


def _duration(text: str) -> float | str:
    return "end" if text == "end" else non_negative_float(text)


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


def _choice(values: tuple[Any, ...], parse=str):
    def check(text: str) -> Any:
        value = parse(text)
        if value not in values:
            raise ValueError(f"must be one of {', '.join(str(v) for v in values)}")
        return value
    return check


def _height(text: str) -> float:
    value = float(text)
    if not 0.8 <= value <= 2.5:
        raise ValueError("must be between 0.8 and 2.5 metres")
    return value


def _dropouts(text: str) -> tuple[Dropout, ...]:
    out = []
    for part in filter(None, (p.strip() for p in text.split(","))):
        try:
            sid, _, window = part.partition(":")
            start, _, end = window.partition("-")
            d = Dropout(int(sid), float(start), float(end))
        except ValueError:
            raise ValueError(f"{part!r} is not ID:T0-T1 (e.g. 3:5-8)") from None
        if not (0 <= d.sensor_id < len(DEFAULT_PLACEMENT) and 0 <= d.start_s < d.end_s):
            raise ValueError(f"{part!r}: needs a sensor id 0-9 and 0 <= T0 < T1")
        out.append(d)
    return tuple(out)


class SimTransport(Transport):
    scheme = "sim"
    GRAMMAR = GRAMMAR
    OPTIONS = {
        "rate_hz": Option(positive_float, 200.0, "samples per second per sensor"),
        "sensors": Option(_sensor_count, len(DEFAULT_PLACEMENT), "number of sensors, 1-10"),
        "seed": Option(int, 0, "random seed"),
        "speed": Option(_speed, 1.0, "times real time, or max"),
        "duration_s": Option(_duration, None, "simulated seconds before the stream ends, or end"),
        "mag": Option(boolean, False, "send magnetometer samples"),
        "loss": Option(_fraction, 0.0, "fraction of SAMPLE frames dropped"),
        "noise": Option(_choice(tuple(PRESETS)), "mpu6050", "IMU error model"),
        "jitter_us": Option(non_negative_float, None, "sample-time jitter, microseconds"),
        "mount": Option(_choice(("random", "aligned")), "random", "how boards sit on their segments"),
        "height_m": Option(_height, None, "body height in metres"),
        "acc_range_g": Option(_choice(ACC_RANGES_G, int), 16, "accelerometer full scale, g"),
        "gyr_range_dps": Option(_choice(GYR_RANGES_DPS, int), 2000, "gyroscope full scale, deg/s"),
        "dropout": Option(_dropouts, (), "sensor silences ID:T0-T1"),
        "file": Option(str, None, "the BVH file (sim://bvh only)"),
    }

    def __init__(self, url) -> None:
        super().__init__(url)
        opts = self.options
        self.motion = self._motion(url, opts)
        self.rate_hz: float = opts["rate_hz"]
        self.speed: float = opts["speed"]
        self.realtime = math.isfinite(self.speed)
        self.simulation = Simulation(
            self.motion, rate_hz=self.rate_hz, n_sensors=opts["sensors"], noise=opts["noise"],
            jitter_us=opts["jitter_us"], seed=opts["seed"], mount=opts["mount"], acc_range_g=opts["acc_range_g"],
            gyr_range_dps=opts["gyr_range_dps"], loss=opts["loss"], dropouts=opts["dropout"])
        self.sensor_names = dict(self.simulation.sensor_names)
        duration = opts["duration_s"]
        if duration == "end" or (duration is None and self._is_clip):
            duration = self.motion.duration_s
            if not math.isfinite(duration):
                raise SourceURLError(f"{url.raw}: duration_s=end needs a scenario whose last step is finite "
                                     f"(this one goes on for ever); give duration_s=SECONDS; grammar: {GRAMMAR}")
        self.duration_s: float | None = duration
        self._tick = 0
        self._t0_mono: float | None = None
        self._next_hello_s = 0.0
        self._next_status_s = STATUS_PERIOD_S
        self._frames_cache: tuple[int, Any] | None = None
        # Each node's clock started when it was switched on, a little before the stream.
        self._boot_s = np.random.default_rng([opts["seed"], 0xB007]).uniform(0.5, 3.0, len(self.sensor_names))

    def _motion(self, url, opts):
        from bodypad.sim.scenario import builtin_names, load_scenario

        target = url.target
        self._is_clip = target == "bvh"
        if opts["file"] is not None and not self._is_clip:
            raise SourceURLError(f"{url.raw}: option 'file' is only for sim://bvh; grammar: {GRAMMAR}")
        try:
            if self._is_clip:
                if opts["file"] is None:
                    raise SourceURLError(f"{url.raw}: sim://bvh needs file=PATH to a BVH clip; grammar: {GRAMMAR}")
                from bodypad.sim.retarget import load_bvh_motion

                return load_bvh_motion(opts["file"], height_m=opts["height_m"] or 1.75)
            if target.endswith((".yaml", ".yml")):
                return load_scenario(target, seed=opts["seed"], height_m=opts["height_m"])
            if target in builtin_names():
                return load_scenario(target, seed=opts["seed"], height_m=opts["height_m"])
        except SourceURLError:
            raise
        except BodypadError as exc:
            raise type(exc)(f"{url.raw}: {exc}") from None
        raise SourceURLError(f"{url.raw}: unknown simulated body {target!r} (built in: {', '.join(builtin_names())}; "
                             f"or a scenario file ending .yaml, or bvh?file=PATH); grammar: {GRAMMAR}")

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
        duration = self.duration_s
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

    def _page_frames(self, page: int) -> Any:
        """Encoded SAMPLE frames (P, S, L), sent mask (P, S) and all-sent rows (P,) for one page of ticks."""
        if self._frames_cache is not None and self._frames_cache[0] == page:
            return self._frames_cache[1]
        sim = self.simulation
        first = page * sim.page_ticks
        block = sim.block(first, first + sim.page_ticks - 1)
        n, s = block.sent.shape
        seq = np.broadcast_to(block.ticks[:, None], (n, s))
        t_us = np.rint((block.t_sample_s + self._boot_s) * 1e6).astype(np.int64)
        frames = sample_frames(np.arange(s), seq, t_us, block.acc, block.gyr,
                               block.mag if self.options["mag"] else None)
        entry = (frames, block.sent, block.sent.all(axis=1))
        self._frames_cache = (page, entry)
        return entry

    def _generate(self, first: int, last: int) -> list[Chunk]:
        sim = self.simulation
        sensors = list(self.sensor_names)
        per_page = sim.page_ticks
        chunks = []
        for tick in range(first, last + 1):
            frames, sent, all_sent = self._page_frames(tick // per_page)
            row = tick % per_page
            t = tick / self.rate_hz
            data = bytearray()
            if t + 1e-9 >= self._next_hello_s:
                data += b"".join(encode_packet(self._hello(s)) for s in sensors if not sim.in_dropout(s, t))
                self._next_hello_s += HELLO_PERIOD_S
            data += (frames[row] if all_sent[row] else frames[row][sent[row]]).tobytes()
            if t + 1e-9 >= self._next_status_s:
                data += b"".join(encode_packet(self._status(s, t)) for s in sensors if not sim.in_dropout(s, t))
                self._next_status_s += STATUS_PERIOD_S
            chunks.append(Chunk(t, bytes(data)))
        self._tick = last + 1
        return chunks

    def _hello(self, sensor: int) -> Hello:
        mag = self.options["mag"]
        return Hello(sensor, ImuModel.SIMULATED, self.simulation.acc_range_g, self.simulation.gyr_range_dps,
                     MAG_RANGE_UT if mag else 0, int(round(self.rate_hz)), (0, 2, 0), 0x51000000 + sensor, mag)

    def _status(self, sensor: int, t_s: float) -> Status:
        # A 600 mAh LiPo draining slowly from 4.1 V.
        battery_mv = int(4100 - 0.05 * t_s)
        return Status(sensor, battery_mv, max(0, min(100, int((battery_mv - 3300) / 8))), -45 - sensor,
                      self.simulation.dropped_samples(sensor, t_s), int(t_s * 1000) & 0xFFFFFFFF, 3000)

    def status(self) -> dict[str, Any]:
        status = super().status()
        status["sim_t_s"] = self._t_of(self._tick)
        return status
