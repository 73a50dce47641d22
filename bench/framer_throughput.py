"""Decode throughput of the streaming framer, against the rate bodypad must sustain.

Builds a realistic stream (10 sensors, SAMPLE or SAMPLE_MAG frames, a HELLO every 2 s and a STATUS
every second per sensor, as `sim://` and the firmware send them), feeds it through
`bodypad.protocol.Framer` in chunks the size a USB-serial read or a UDP datagram delivers (and in
the larger chunks a full-speed replay reads), and reports frames per second, for `Framer.feed`
(one packet object per frame) and `Framer.feed_columns` (numpy columns). The target is 10 sensors x
1 kHz = 10,000 frames/s. As a reference, the same stream is decoded by the `cobs` package (C
extension) plus `binascii` CRC and `struct` unpacking, with no resynchronisation or counters, when
that package is installed.

Usage: python bench/framer_throughput.py [--seconds-of-data 10] [--json]
"""

from __future__ import annotations

import argparse
import binascii
import random
import struct
import sys

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))

from _common import best_of, emit_json, print_table  # noqa: E402
from bodypad.protocol import Framer, Hello, Sample, Status, encode_packet  # noqa: E402

TARGET_FRAMES_PER_S = 10 * 1000

#: Bytes per read: a small USB-serial read, ~40 frames (a 20 ms replay tick of 10 sensors x 200 Hz),
#: a UDP-datagram-sized read, and ~2600 frames (a 1.3 s replay step at full speed).
CHUNK_SIZES = (64, 1024, 4096, 65536)


def build_stream(seconds: float, rate_hz: int = 1000, sensors: int = 10, mag: bool = False) -> tuple[bytes, int]:
    rng = random.Random(1)
    out = bytearray()
    frames = 0
    ticks = int(seconds * rate_hz)
    for tick in range(ticks):
        if tick % (2 * rate_hz) == 0:
            for s in range(sensors):
                out += encode_packet(Hello(s, 1, 16, 2000, 4912 if mag else 0, rate_hz, (1, 0, 0), s, mag))
                frames += 1
        for s in range(sensors):
            acc = tuple(rng.randint(-3000, 3000) for _ in range(3))
            gyr = tuple(rng.randint(-500, 500) for _ in range(3))
            m = tuple(rng.randint(-1000, 1000) for _ in range(3)) if mag else None
            out += encode_packet(Sample(s, tick & 0xFFFF, (tick * 1000) & 0xFFFFFFFF, acc, gyr, m))
            frames += 1
        if tick % rate_hz == 0:
            for s in range(sensors):
                out += encode_packet(Status(s, 3900, 80, -50, 0, tick, 2500))
                frames += 1
    return bytes(out), frames


def chunks_of(data: bytes, size: int) -> list[bytes]:
    return [data[i:i + size] for i in range(0, len(data), size)]


def decode_all(chunks: list[bytes], frames: int) -> None:
    framer = Framer()
    for chunk in chunks:
        framer.feed(chunk)
    assert framer.stats.frames_ok == frames and framer.stats.frames_bad == 0


def decode_all_columns(chunks: list[bytes], frames: int) -> None:
    framer = Framer()
    decoded = 0
    for chunk in chunks:
        decoded += len(framer.feed_columns(chunk))
    assert decoded == framer.stats.frames_ok == frames and framer.stats.frames_bad == 0


def reference_decode(chunks: list[bytes]) -> int:
    """Split, COBS-decode with the C `cobs` package, check CRC, unpack: the bare minimum."""
    from cobs import cobs

    unpack = struct.Struct("<BHI3h3h").unpack_from
    pending = b""
    n = 0
    for chunk in chunks:
        pieces = (pending + chunk).split(b"\x00")
        pending = pieces.pop()
        for piece in pieces:
            raw = cobs.decode(piece)
            if binascii.crc_hqx(raw[:-2], 0xFFFF) == int.from_bytes(raw[-2:], "little"):
                if raw[1] == 0x10:
                    unpack(raw, 2)
                n += 1
    return n


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds-of-data", type=float, default=5.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()

    results: dict[str, dict[str, float]] = {}
    rows = []
    for mag in (False, True):
        stream, frames = build_stream(args.seconds_of_data, mag=mag)
        for chunk_size in CHUNK_SIZES:
            chunks = chunks_of(stream, chunk_size)

            seconds = best_of(args.repeats, lambda chunks=chunks, frames=frames: decode_all(chunks, frames))
            name = f"{'sample_mag' if mag else 'sample'}_chunk{chunk_size}"
            fps = frames / seconds
            entry = {"frames": frames, "frames_per_s": round(fps), "margin_x": round(fps / TARGET_FRAMES_PER_S, 1),
                     "mb_per_s": round(len(stream) / seconds / 1e6, 2)}
            col_seconds = best_of(args.repeats, lambda chunks=chunks, frames=frames: decode_all_columns(chunks, frames))
            col_fps = frames / col_seconds
            entry["columns_frames_per_s"] = round(col_fps)
            entry["columns_us_per_frame"] = round(col_seconds / frames * 1e6, 3)
            entry["columns_speedup_x"] = round(col_fps / fps, 1)
            ref_fps = None
            try:
                ref_seconds = best_of(args.repeats, lambda chunks=chunks: reference_decode(chunks))
                ref_fps = frames / ref_seconds
                entry["reference_cobs_frames_per_s"] = round(ref_fps)
            except ImportError:
                pass
            results[name] = entry
            rows.append([name, frames, fps, fps / TARGET_FRAMES_PER_S, entry["mb_per_s"], col_fps,
                         entry["columns_us_per_frame"], col_fps / fps, ref_fps if ref_fps else "(pip install cobs)"])
    print(f"bodypad Framer decode throughput; target {TARGET_FRAMES_PER_S:,} frames/s (10 sensors x 1 kHz)")
    print_table(["stream", "frames", "frames/s", "margin x", "MB/s", "columns frames/s", "columns us/frame",
                 "columns speedup x", "reference cobs+crc frames/s"], rows)
    if args.json:
        worst = min(r["frames_per_s"] for r in results.values())
        columns_worst = min(r["columns_frames_per_s"] for r in results.values())
        emit_json({"target_frames_per_s": TARGET_FRAMES_PER_S, "worst_frames_per_s": worst,
                   "worst_margin_x": round(worst / TARGET_FRAMES_PER_S, 1),
                   "columns_worst_frames_per_s": columns_worst, "chunk_sizes": list(CHUNK_SIZES),
                   "cases": results})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
