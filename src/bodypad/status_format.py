"""Plain-text rendering of pipeline status for terminals and logs (one line per update)."""

from __future__ import annotations

from typing import Any


def status_line(status: dict[str, Any]) -> str:
    """One calm line: sensors, rate, losses, bad frames, stale sensors, decode latency."""
    sensors = status["sensors"]
    framer = status["framer"]
    live = [s for s in sensors if not s["stale"]]
    rates = [s["rate_hz"] for s in live]
    rate = f"{sum(rates) / len(rates):.0f} Hz" if rates else "no data"
    lost = sum(s["lost"] for s in sensors)
    bad = sum(framer[k] for k in ("crc_errors", "cobs_errors", "length_errors", "version_errors",
                                  "unknown_types", "oversize"))
    stale = ",".join(_label(s) for s in sensors if s["stale"]) or "none"
    decode = status["latency"]["decode"]["p99_ms"]
    link = "" if status["transport"].get("connected", True) else " | SOURCE DISCONNECTED, reconnecting"
    return (f"[{status['t_s']:8.2f}s] sensors {len(live)}/{len(sensors)} live, {rate}, lost {lost}, "
            f"bad frames {bad}, stale: {stale} | decode p99 {decode:.3f} ms{link}{_fusion_note(status)}")


def _fusion_note(status: dict[str, Any]) -> str:
    fusion = status.get("stages", {}).get("fusion")
    if not fusion:
        return ""
    per_sensor = fusion["sensors"]
    still = [sid for sid, s in per_sensor.items() if s["phase"] == "keep_still"]
    if still:
        return f" | KEEP STILL: measuring gyro bias on {len(still)} sensor(s)"
    flagged = [f"{sid}: {s['message']}" for sid, s in per_sensor.items() if not s["ok"] and s["phase"] == "running"]
    return (" | " + "; ".join(flagged[:3]) + (" ..." if len(flagged) > 3 else "")) if flagged else ""



def summary_lines(summary: dict[str, Any]) -> list[str]:
    """A short end-of-run report: why it ended, then one line per sensor."""
    framer = summary["framer"]
    lines = [f"run ended ({summary['reason']}) after {summary['wall_s']:.1f} s wall, "
             f"{summary['source_s']:.1f} s of source time; frames ok {framer['frames_ok']}, "
             f"crc errors {framer['crc_errors']}, resyncs {framer['resyncs']}"]
    for s in summary["sensors"]:
        battery = f", battery {s['battery_pct']}%" if s["battery_pct"] is not None else ""
        rssi = f", rssi {s['rssi_dbm']} dBm" if s["rssi_dbm"] is not None else ""
        lines.append(f"  sensor {_label(s):>18}: {s['samples']} samples, lost {s['lost']}, "
                     f"{s['imu'] or 'no HELLO yet'}{battery}{rssi}{', STALE' if s['stale'] else ''}")
    return lines


def _label(sensor: dict[str, Any]) -> str:
    return f"{sensor['sensor_id']}:{sensor['name']}" if sensor.get("name") else str(sensor["sensor_id"])
