"""The firmware's C protocol core (firmware/common/) against the golden vectors and bodypad's Python side.

Builds firmware/test/ with the host's gcc into a temporary directory (plain and with
AddressSanitizer + UndefinedBehaviorSanitizer), runs the C tests, then checks both directions of a
round trip on random packets over the full value ranges: the C encoder's bytes decoded by the
Python Framer, and Python's `encode_packet` bytes decoded by the C streaming decoder. The text
form of packets exchanged with the helper programs is the field syntax of tests/vectors/frames.txt
(firmware/test/packet_text.h).
"""

from __future__ import annotations

import os
import random
import shutil
import subprocess
from fractions import Fraction
from pathlib import Path

import pytest

from bodypad.protocol import Framer, Hello, Sample, Status, encode_packet, encode_raw_frame
from bodypad.protocol.cobs import cobs_encode
from bodypad.protocol.crc import crc16_ccitt_false
from tests.support.vectors import VECTORS_DIR, golden_frames

ROOT = Path(__file__).resolve().parents[2]
FIRMWARE_TEST = ROOT / "firmware" / "test"
C_PROGRAMS = ("test_protocol", "c_encode", "c_decode", "c_scale")
SAN_ENV = {"ASAN_OPTIONS": "detect_leaks=0:abort_on_error=0",
           "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}
SEED = 20240917
COUNTERS = ("bytes_in", "frames_ok", "crc_errors", "cobs_errors", "length_errors", "version_errors",
            "unknown_types", "oversize", "resyncs", "bytes_discarded", "recovered")

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None,
                                reason="gcc is not installed: the C tests need it")
JOBS = f"-j{os.cpu_count() or 2}"


def _run(args, **kwargs) -> subprocess.CompletedProcess:
    env = {**os.environ, **SAN_ENV}
    return subprocess.run(args, capture_output=True, env=env, timeout=120, check=False, **kwargs)


def _gcc_build(build: Path) -> None:
    """Without make: the same compiler lines as firmware/test/Makefile, for the C programs only."""
    common = ROOT / "firmware" / "common"
    strict = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
    core_strict = strict + ["-Wconversion", "-Wsign-conversion", "-Wshadow", "-Wcast-qual",
                            "-Wstrict-prototypes"]
    san = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer",
           "-g", "-O0"]
    core = [common / "bodypad_protocol.c", common / "bodypad_node.c"]
    for variant, extra in (("", ["-O1"]), ("san", san)):
        out = build / variant
        out.mkdir(parents=True, exist_ok=True)
        objects = []
        for source in core:
            obj = out / (source.stem + ".o")
            subprocess.run(["gcc", *core_strict, *extra, f"-I{common}", "-c", str(source), "-o", str(obj)],
                           check=True)
            objects.append(str(obj))
        for program in C_PROGRAMS:
            subprocess.run(["gcc", *strict, *extra, f"-I{common}", f"-I{FIRMWARE_TEST}",
                            str(FIRMWARE_TEST / f"{program}.c"), str(FIRMWARE_TEST / "packet_text.c"),
                            *objects, "-o", str(out / program)], check=True)


@pytest.fixture(scope="module")
def build(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("firmware-build")
    if shutil.which("make"):
        # Plain test_protocol (-O2) and every program with the sanitizers (what the tests run).
        targets = [str(out / "test_protocol")] + [str(out / "san" / p) for p in C_PROGRAMS]
        result = _run(["make", "-s", JOBS, "-C", str(FIRMWARE_TEST), f"BUILD={out}", *targets])
        assert result.returncode == 0, result.stderr.decode()
    else:
        _gcc_build(out)
    return out


# ---- the C tests themselves -------------------------------------------------------------------


@pytest.mark.parametrize("variant", ["", "san"], ids=["plain", "asan+ubsan"])
def test_c_unit_tests_pass(build, variant):
    result = _run([str(build / variant / "test_protocol"), str(VECTORS_DIR)])
    out = result.stdout.decode() + result.stderr.decode()
    assert result.returncode == 0, out
    assert " 0 failed" in out and f"({len(golden_frames())} golden vectors" in out, out


@pytest.mark.skipif(shutil.which("g++") is None or shutil.which("make") is None,
                    reason="g++ and make are needed for the C++ driver tests and sketch checks")
def test_imu_drivers_and_sketches(tmp_path):
    """IMU drivers against simulated register maps (both builds) and the sketches against API stand-ins."""
    drivers = [str(tmp_path / "test_drivers"), str(tmp_path / "san" / "test_drivers")]
    result = _run(["make", "-s", JOBS, "-C", str(FIRMWARE_TEST), f"BUILD={tmp_path}", *drivers, "sketches"])
    assert result.returncode == 0, result.stderr.decode()
    for binary in drivers:
        run = _run([binary])
        assert run.returncode == 0 and b" 0 failed" in run.stdout, run.stdout.decode() + run.stderr.decode()


@pytest.mark.skipif(shutil.which("avr-gcc") is None or shutil.which("make") is None,
                    reason="avr-gcc (Debian gcc-avr + avr-libc) is not installed")
def test_portable_sources_compile_for_atmega328p(tmp_path):
    result = _run(["make", "-s", "-C", str(FIRMWARE_TEST), f"BUILD={tmp_path}", "avr"])
    assert result.returncode == 0, result.stdout.decode() + result.stderr.decode()


# ---- text form shared with the helpers -------------------------------------------------------


def _triple(values) -> str:
    return ",".join(str(v) for v in values)


def packet_line(p) -> str:
    if isinstance(p, Hello):
        return (f"HELLO sensor_id={p.sensor_id} imu_model={p.imu_model} acc_range_g={p.acc_range_g} "
                f"gyr_range_dps={p.gyr_range_dps} mag_range_uT={p.mag_range_uT} odr_hz={p.odr_hz} "
                f"firmware={p.firmware[0]}.{p.firmware[1]}.{p.firmware[2]} uid={p.uid} "
                f"has_mag={int(p.has_mag)}")
    if isinstance(p, Sample):
        kind = "SAMPLE" if p.mag_raw is None else "SAMPLE_MAG"
        line = (f"{kind} sensor_id={p.sensor_id} seq={p.seq} t_device_us={p.t_device_us} "
                f"acc={_triple(p.acc_raw)} gyr={_triple(p.gyr_raw)}")
        return line if p.mag_raw is None else f"{line} mag={_triple(p.mag_raw)}"
    return (f"STATUS sensor_id={p.sensor_id} battery_mv={p.battery_mv} battery_pct={p.battery_pct} "
            f"rssi_dbm={p.rssi_dbm} dropped_samples={p.dropped_samples} uptime_ms={p.uptime_ms} "
            f"temperature_cdeg={p.temperature_cdeg}")


def parse_line(line: str):
    kind, *pairs = line.split()
    f = dict(pair.split("=", 1) for pair in pairs)

    def tri(key):
        x, y, z = (int(v) for v in f[key].split(","))
        return (x, y, z)

    if kind == "HELLO":
        major, minor, patch = (int(v) for v in f["firmware"].split("."))
        return Hello(int(f["sensor_id"]), int(f["imu_model"]), int(f["acc_range_g"]), int(f["gyr_range_dps"]),
                     int(f["mag_range_uT"]), int(f["odr_hz"]), (major, minor, patch), int(f["uid"]),
                     bool(int(f["has_mag"])))
    if kind in ("SAMPLE", "SAMPLE_MAG"):
        return Sample(int(f["sensor_id"]), int(f["seq"]), int(f["t_device_us"]), tri("acc"), tri("gyr"),
                      tri("mag") if kind == "SAMPLE_MAG" else None)
    assert kind == "STATUS", line
    keys = ("sensor_id", "battery_mv", "battery_pct", "rssi_dbm", "dropped_samples", "uptime_ms",
            "temperature_cdeg")
    return Status(*(int(f[k]) for k in keys))


def random_packets(rng: random.Random, n: int) -> list:
    """Random packets of every type over the full range of every field, the extremes included."""

    def pick(lo, hi):
        return rng.choice((lo, hi, lo + 1, hi - 1, 0 if lo <= 0 <= hi else lo, rng.randint(lo, hi),
                           rng.randint(lo, hi), rng.randint(lo, hi)))

    def i16():
        return pick(-32768, 32767)

    out = []
    for _ in range(n):
        kind = rng.randrange(4)
        if kind == 0:
            out.append(Hello(pick(0, 255), pick(0, 255), pick(0, 255), pick(0, 65535), pick(0, 65535),
                             pick(0, 65535), (pick(0, 255), pick(0, 255), pick(0, 255)), pick(0, 2**32 - 1),
                             rng.random() < 0.5))
        elif kind in (1, 2):
            mag = (i16(), i16(), i16()) if kind == 2 else None
            out.append(Sample(pick(0, 255), pick(0, 65535), pick(0, 2**32 - 1), (i16(), i16(), i16()),
                              (i16(), i16(), i16()), mag))
        else:
            out.append(Status(pick(0, 255), pick(0, 65535), pick(0, 255), pick(-128, 127), pick(0, 2**32 - 1),
                              pick(0, 2**32 - 1), i16()))
    return out


def c_decode(build: Path, stream: bytes, variant: str = "san", chunk: int | None = None):
    args = [str(build / variant / "c_decode")] + (["-c", str(chunk)] if chunk else [])
    result = _run(args, input=stream)
    assert result.returncode == 0, result.stderr.decode()
    lines = result.stdout.decode().splitlines()
    assert lines and lines[-1].startswith("STATS "), lines[-1:]
    stats = {k: int(v) for k, v in (pair.split("=") for pair in lines[-1].split()[1:])}
    return [parse_line(line) for line in lines[:-1]], stats


def c_encode(build: Path, lines: list[str], variant: str = "san") -> bytes:
    result = _run([str(build / variant / "c_encode")], input=("\n".join(lines) + "\n").encode())
    assert result.returncode == 0, result.stderr.decode()
    return result.stdout


# ---- round trips ---------------------------------------------------------------------------------


def test_c_encode_helper_reproduces_the_golden_wire_bytes(build):
    vectors = golden_frames()
    lines = [f"{v.type_name} " + " ".join(f"{k}={val}" for k, val in v.fields.items()) for v in vectors]
    result = _run([str(build / "san" / "c_encode"), "-x"], input=("\n".join(lines) + "\n").encode())
    assert result.returncode == 0, result.stderr.decode()
    assert result.stdout.decode().split() == [v.wire.hex() for v in vectors]


def test_c_encoder_output_decodes_in_python_to_identical_values(build):
    packets = random_packets(random.Random(SEED), 3000)
    wire = c_encode(build, [packet_line(p) for p in packets])
    # Byte for byte what Python would send...
    assert wire == b"".join(encode_packet(p) for p in packets)
    # ...and the Python Framer gets every value back, whatever the chunking.
    framer = Framer()
    assert framer.feed(wire) == packets
    assert framer.stats.frames_ok == len(packets) and framer.stats.frames_bad == 0
    rng = random.Random(SEED + 1)
    chunked, pos, framer = [], 0, Framer()
    while pos < len(wire):
        step = rng.randint(1, 70)
        chunked += framer.feed(wire[pos:pos + step])
        pos += step
    assert chunked == packets


def test_python_encoder_output_decodes_in_c_to_identical_values(build):
    packets = random_packets(random.Random(SEED + 2), 3000)
    stream = b"\x00" + b"".join(encode_packet(p) for p in packets)
    for chunk in (None, 1, 7):
        decoded, stats = c_decode(build, stream, chunk=chunk)
        assert decoded == packets
        assert stats["frames_ok"] == len(packets) and stats["bytes_in"] == len(stream)
        assert all(stats[k] == 0 for k in ("crc_errors", "cobs_errors", "length_errors", "version_errors",
                                           "unknown_types", "oversize", "resyncs", "bytes_discarded"))


def _garbage_stream(rng: random.Random) -> bytes:
    """Frames mixed with the damage PROTOCOL.md section 2 describes, including hand-made bad frames."""
    parts = [b"\x00"]
    for packet in random_packets(rng, 1500):
        wire = encode_packet(packet)
        roll = rng.random()
        if roll < 0.08:  # junk, then a delimiter
            parts.append(bytes(rng.randrange(1, 256) for _ in range(rng.randint(1, 120))) + b"\x00")
        elif roll < 0.16:  # junk glued to the frame
            parts.append(bytes(rng.randrange(1, 256) for _ in range(rng.randint(1, 200))))
        elif roll < 0.19:  # a run longer than any piece, glued or not
            parts.append(bytes(rng.randrange(1, 256) for _ in range(rng.randint(256, 700))))
            if rng.random() < 0.5:
                parts.append(b"\x00")
        elif roll < 0.25:  # a bit flip inside the frame
            broken = bytearray(wire)
            broken[rng.randrange(len(wire) - 1)] ^= 1 << rng.randrange(8)
            wire = bytes(broken)
        elif roll < 0.28:  # a newer sender's type, good CRC
            head_body = bytes([1, rng.choice([0x02, 0x12, 0x21, 0x7E, 0xFF])]) + bytes(rng.randrange(256)
                                                                                      for _ in range(19))
            raw = head_body + crc16_ccitt_false(head_body).to_bytes(2, "little")
            parts.append(cobs_encode(raw) + b"\x00")
        elif roll < 0.30:  # protocol version 2, good CRC
            parts.append(cobs_encode(encode_raw_frame(packet, version=2)) + b"\x00")
        elif roll < 0.33:  # idle fill
            parts.append(b"\x00" * rng.randint(1, 3))
        parts.append(wire)
    return b"".join(parts)


def test_c_decoder_counts_garbage_exactly_like_the_python_framer(build):
    """Same packets and the same counters as the Framer fed byte by byte (chunking must not matter)."""
    stream = _garbage_stream(random.Random(SEED + 3))
    byte_framer = Framer()
    expected = [p for i in range(len(stream)) for p in byte_framer.feed(stream[i:i + 1])]
    assert Framer().feed(stream) == expected
    py_stats = byte_framer.stats.as_dict()
    assert py_stats["recovered"] > 0 and py_stats["oversize"] > 0 and py_stats["unknown_types"] > 0
    for variant, chunk in (("san", None), ("san", 1), ("san", 13)):
        decoded, stats = c_decode(build, stream, variant, chunk)
        assert decoded == expected
        assert {k: stats[k] for k in COUNTERS} == {k: py_stats[k] for k in COUNTERS}
        assert stats["pending"] == byte_framer.pending_bytes


# ---- fixed-point scaling (PROTOCOL.md section 6) -----------------------------------------------


def _round_half_away(x: Fraction) -> int:
    q, r = divmod(abs(x.numerator), x.denominator)
    n = q + (1 if 2 * r >= x.denominator else 0)
    return n if x >= 0 else -n


def test_scaling_helpers_match_exact_arithmetic(build):
    rng = random.Random(SEED + 4)
    cases = []
    for _ in range(1500):
        counts = rng.choice([-32768, 32767, 0, 1, -1, rng.randint(-32768, 32767)])
        fs = rng.choice([2, 4, 8, 16, 250, 500, 1000, 2000, 4912, 1, 65535, rng.randint(1, 65535)])
        milli = rng.choice([0, rng.randint(-10**6, 10**6), rng.randint(-2**31, 2**31 - 1)])
        cases.append((counts, fs, milli))
    lines = []
    for counts, fs, milli in cases:
        lines += [f"counts_to_milli {counts} {fs}", f"milli_to_counts {milli} {fs}",
                  f"acc_counts_to_mm_s2 {counts} {fs}", f"acc_mm_s2_to_counts {milli} {fs}",
                  f"gyr_counts_to_mrad_s {counts} {fs}", f"gyr_mrad_s_to_counts {milli} {fs}"]
    result = _run([str(build / "san" / "c_scale")], input=("\n".join(lines) + "\n").encode())
    assert result.returncode == 0, result.stderr.decode()
    got = [int(v) for v in result.stdout.split()]
    assert len(got) == len(lines)

    def sat(v: int) -> int:
        return max(-32768, min(32767, v))

    g0 = Fraction(980665, 100000)
    pi = Fraction(314159265358979, 10**14)
    for i, (counts, fs, milli) in enumerate(cases):
        c2m, m2c, acc, acc_inv, gyr, gyr_inv = got[6 * i:6 * i + 6]
        assert c2m == _round_half_away(Fraction(counts * fs * 1000, 32768)), (counts, fs)
        assert m2c == sat(_round_half_away(Fraction(milli * 32768, fs * 1000))), (milli, fs)
        assert acc == _round_half_away(counts * fs * g0 * 1000 / 32768), (counts, fs)
        assert acc_inv == sat(_round_half_away(Fraction(milli) * 32768 / (fs * g0 * 1000))), (milli, fs)
        # pi enters as a 9-digit constant: exact except within 1e-6 of a rounding boundary.
        exact_gyr = counts * fs * pi / 180 * 1000 / 32768
        if abs(abs(exact_gyr - int(exact_gyr)) - Fraction(1, 2)) > Fraction(1, 10**6):
            assert gyr == _round_half_away(exact_gyr), (counts, fs)
        exact_inv = Fraction(milli) * 180 * 32768 / (fs * pi * 1000)
        if abs(abs(exact_inv - int(exact_inv)) - Fraction(1, 2)) > Fraction(1, 10**6):
            assert gyr_inv == sat(_round_half_away(exact_inv)), (milli, fs)
