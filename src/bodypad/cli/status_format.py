"""Plain-text rendering of pipeline status: one line per update for logs and pipes (`status_line`),
a small multi-line panel for a terminal that is redrawn in place (`status_panel`, drawn by
`bodypad.cli.console`), and the end-of-run report (`summary_lines`).

All take the dict `bodypad.pipeline.Pipeline.status()` returns; `status["stages"]["rules"]`, when
present, is the rule engine's `state()` (`bodypad.rules.engine.Engine.state`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

_BAD_FRAME_KEYS = ("crc_errors", "cobs_errors", "length_errors", "version_errors", "unknown_types", "oversize")


def status_line(status: dict[str, Any]) -> str:
    """One calm line: sensors, rate, losses, bad frames, stale sensors, decode latency."""
    sensors = status["sensors"]
    framer = status["framer"]
    live = [s for s in sensors if not s["stale"]]
    rates = [s["rate_hz"] for s in live]
    rate = f"{sum(rates) / len(rates):.0f} Hz" if rates else "no data"
    lost = sum(s["lost"] for s in sensors)
    bad = sum(framer[k] for k in _BAD_FRAME_KEYS)
    stale = ",".join(_label(s) for s in sensors if s["stale"]) or "none"
    decode = status["latency"]["decode"]["p99_ms"]
    link = "" if status["transport"].get("connected", True) else " | SOURCE DISCONNECTED, reconnecting"
    return (f"[{status['t_s']:8.2f}s] sensors {len(live)}/{len(sensors)} live, {rate}, lost {lost}, "
            f"bad frames {bad}, stale: {stale} | decode p99 {decode:.3f} ms{link}{_fusion_note(status)}"
            f"{_rules_note(status)}")


def _rules_note(status: dict[str, Any]) -> str:
    rules = status.get("stages", {}).get("rules")
    if not rules:
        return ""
    paused = " PAUSED" if rules.get("paused") else ""
    return f" | profile {rules['profile']}{paused}: holding {', '.join(rules['held']) or 'nothing'}"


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


def status_panel(status: dict[str, Any], *, output: str | None = None, notes: Sequence[str] = (),
                 problems: Sequence[str] = (), keys: str | None = None, width: int = 100) -> list[str]:
    """The live panel: header (source, profile, `output` or the output stage's backends, time, latency), one
    row per sensor, the rules
    firing and the inputs held, calibration or fusion guidance, `problems` (first-run checks), `notes`
    (what a key just did) and the `keys` help. Every line is cut to `width` characters, so the panel
    takes exactly ``len(lines)`` rows of the terminal.
    """
    rules = status.get("stages", {}).get("rules")
    output = output or (status.get("stages", {}).get("output") or {}).get("backend")
    tick = status["latency"].get("tick", status["latency"]["decode"])
    head = [f"bodypad  {status['source']}"]
    if rules:
        head.append(f"profile {rules['profile']}")
    if output:
        head.append(f"output {output}")
    head.append(f"{status['t_s']:.1f} s")
    lines = ["  ·  ".join(head)]
    sensors = status["sensors"]
    live = sum(1 for s in sensors if not s["stale"])
    bad = sum(status["framer"][k] for k in _BAD_FRAME_KEYS)
    link = "" if status["transport"].get("connected", True) else "  ·  SOURCE DISCONNECTED, reconnecting"
    lines.append(f"sensors {live}/{len(sensors)} live  ·  bad frames {bad}  ·  latency p50 {tick['p50_ms']:.2f} ms, "
                 f"p99 {tick['p99_ms']:.2f} ms (frame in -> output sent){link}")
    lines.append(f"  {'id':>3}  {'sensor':<16} {'rate':>7} {'lost':>6} {'dropped':>8} {'battery':>8} {'rssi':>8}"
                 "  state")
    fusion = status.get("stages", {}).get("fusion", {}).get("sensors", {})
    for s in sensors:
        rate = f"{s['rate_hz']:.0f} Hz" if not s["stale"] else "-"
        dropped = "-" if s["device_dropped"] is None else str(s["device_dropped"])
        battery = "-" if s["battery_pct"] is None else f"{s['battery_pct']}%"
        rssi = "-" if s["rssi_dbm"] is None else f"{s['rssi_dbm']} dBm"
        lines.append(f"  {s['sensor_id']:>3}  {(s['name'] or '-'):<16} {rate:>7} {s['lost']:>6} {dropped:>8} "
                     f"{battery:>8} {rssi:>8}  {_sensor_state(s, fusion.get(str(s['sensor_id'])))}")
    if not sensors:
        lines.append("       no sensor seen yet: waiting for frames")
    if rules:
        firing = [r["name"] for r in rules["rules"] if r.get("firing")]
        paused = "  ·  PAUSED (p resumes)" if rules.get("paused") else ""
        layer = f"  ·  layer {rules['layer']}" if len(rules.get("layers", ())) > 1 else ""
        lines.append(f"rules firing: {', '.join(firing) or '-'}  ·  holding: {', '.join(rules['held']) or '-'}"
                     f"{layer}{paused}")
    guidance = _guidance(status)
    if guidance:
        lines.append(guidance)
    lines += [f"! {p}" for p in problems]
    lines += [f"> {n}" for n in notes]
    if keys:
        lines.append(keys)
    return [_clip(line, width) for line in lines]


def _sensor_state(sensor: dict[str, Any], fusion: dict[str, Any] | None) -> str:
    if sensor["stale"]:
        return "STALE (no samples)"
    if not sensor["configured"]:
        return "no HELLO yet"
    if fusion is None:
        return "ok"
    if fusion["phase"] == "keep_still":
        return "keep still: measuring gyro bias"
    return "ok" if fusion["ok"] else fusion["message"]


def _guidance(status: dict[str, Any]) -> str:
    """What the person should do now: the calibration step, else nothing."""
    skeleton = status.get("stages", {}).get("skeleton") or {}
    cal = skeleton.get("calibration") or {}
    warnings = skeleton.get("mount_warnings") or []
    if cal and cal.get("state") not in ("calibrated", None):
        return f"calibration [{cal['state']}]: {cal['message']}"
    if warnings:
        return "mounting: " + "; ".join(warnings)
    return ""


def _clip(line: str, width: int) -> str:
    return line if len(line) <= width else line[:max(width - 1, 1)] + "…"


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
