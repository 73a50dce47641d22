"""Reader for the golden vector files in tests/vectors/ (format in their header comments)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from bodypad.protocol.packets import Hello, Packet, Sample, Status

VECTORS_DIR = Path(__file__).resolve().parents[1] / "vectors"


@dataclass(frozen=True)
class GoldenFrame:
    name: str
    type_name: str
    fields: dict[str, str]
    raw: bytes
    wire: bytes


def _lines(path: Path) -> list[str]:
    return [line for line in path.read_text().splitlines() if line.strip() and not line.startswith("#")]


def golden_frames() -> list[GoldenFrame]:
    out = []
    for line in _lines(VECTORS_DIR / "frames.txt"):
        head, raw_hex, wire_hex = (part.strip() for part in line.split(" : "))
        name, type_name, *pairs = head.split()
        fields = dict(pair.split("=", 1) for pair in pairs)
        out.append(GoldenFrame(name, type_name, fields, bytes.fromhex(raw_hex), bytes.fromhex(wire_hex)))
    return out


def bad_frames() -> list[tuple[str, str, bytes]]:
    out = []
    for line in _lines(VECTORS_DIR / "bad_frames.txt"):
        head, wire_hex = line.split(" : ")
        name, counter = head.split()
        out.append((name, counter, bytes.fromhex(wire_hex.strip())))
    return out


def _triple(text: str) -> tuple[int, int, int]:
    x, y, z = (int(v) for v in text.split(","))
    return (x, y, z)


def packet_from_fields(vector: GoldenFrame) -> Packet:
    """Build the packet object a vector documents, from its field text alone."""
    f = vector.fields
    if vector.type_name == "HELLO":
        major, minor, patch = (int(v) for v in f["firmware"].split("."))
        return Hello(int(f["sensor_id"]), int(f["imu_model"]), int(f["acc_range_g"]), int(f["gyr_range_dps"]),
                     int(f["mag_range_uT"]), int(f["odr_hz"]), (major, minor, patch), int(f["uid"]),
                     bool(int(f["has_mag"])))
    if vector.type_name in ("SAMPLE", "SAMPLE_MAG"):
        mag = _triple(f["mag"]) if "mag" in f else None
        return Sample(int(f["sensor_id"]), int(f["seq"]), int(f["t_device_us"]), _triple(f["acc"]),
                      _triple(f["gyr"]), mag)
    if vector.type_name == "STATUS":
        return Status(*(int(f[k]) for k in ("sensor_id", "battery_mv", "battery_pct", "rssi_dbm",
                                            "dropped_samples", "uptime_ms", "temperature_cdeg")))
    raise ValueError(f"unknown vector type {vector.type_name}")
