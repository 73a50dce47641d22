"""The viewer's stream format: one JSON object per frame, built from a `Pose` plus optional fields.

`snapshot` runs on the pipeline thread and only copies what the pose holds (a few hundred bytes of
arrays), so the pipeline never pays for JSON; `encode_frame` turns a snapshot into the bytes sent to
browsers, on a server thread, once per frame however many browsers watch. The schema is in
docs/viewer.md ("The stream"); `SCHEMA_VERSION` changes when a field changes meaning.

Segment states, in the order a segment's colour is chosen:

- ``rom``: outside its range of motion this tick (`Pose.rom_flagged`, paper §III-D, eq. 10);
- ``stale``: not driven by a live, calibrated sensor this tick (`Pose.segment_fresh` False);
- ``ok``: otherwise.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import fields, is_dataclass
from typing import Any

import numpy as np

from bodypad.core.skeleton import JOINTS, SEGMENT_CHILD_JOINT, SEGMENT_NAMES, SEGMENT_PARENT_JOINT

SCHEMA_VERSION = 1
SEGMENT_STATES = ("ok", "stale", "rom")
#: Joint coordinates are sent rounded to this many decimals of a metre (10 micrometres).
JOINT_DECIMALS = 5
#: Optional fields a frame may carry, set with `bodypad.viewer.feed.ViewerFeed.publish` (or passed to `snapshot`).
OPTIONAL_FIELDS = ("sensors", "features", "rules", "calibration", "thresholds")


def topology() -> dict[str, Any]:
    """What the page needs once per connection: joint names and segments as (name, parent, child) indices."""
    return {
        "joints": list(JOINTS),
        "segments": [[name, int(p), int(c)] for name, p, c in
                     zip(SEGMENT_NAMES, SEGMENT_PARENT_JOINT, SEGMENT_CHILD_JOINT, strict=True)],
        "segment_states": list(SEGMENT_STATES),
    }


def segment_states(fresh: Any, rom_flagged: Any) -> list[str]:
    """(14,) bools each -> one state name per segment (``rom`` wins over ``stale``, see module doc)."""
    fresh_a = np.asarray(fresh, dtype=bool).reshape(-1)
    rom_a = np.asarray(rom_flagged, dtype=bool).reshape(-1)
    return ["rom" if r else ("ok" if f else "stale") for f, r in zip(fresh_a.tolist(), rom_a.tolist(), strict=True)]


def snapshot(pose: Any, extras: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """A frame's raw content from a `bodypad.core.pose.Pose` (copies its arrays), plus optional fields.

    Cheap: array copies and references only. `extras` values are kept by reference; whoever publishes
    them must not mutate them afterwards (hand over a fresh dict each time).
    """
    frame: dict[str, Any] = {
        "t_s": float(pose.t_s),
        "joint_m": np.array(pose.joint_m, dtype=np.float64, copy=True),
        "fresh": np.array(pose.segment_fresh, dtype=bool, copy=True),
        "rom": np.array(getattr(pose, "rom_flagged", np.zeros(len(SEGMENT_NAMES), bool)), dtype=bool, copy=True),
        "calibrated": bool(getattr(pose, "calibrated", False)),
        "gait": getattr(pose, "gait", None),
    }
    if extras:
        frame.update({k: v for k, v in extras.items() if v is not None})
    return frame


def frame_payload(frame: Mapping[str, Any], frame_id: int, session: str) -> dict[str, Any]:
    """The JSON-able object sent for one frame (schema: docs/viewer.md)."""
    joints = np.round(np.asarray(frame["joint_m"], dtype=np.float64), JOINT_DECIMALS)
    payload: dict[str, Any] = {
        "v": SCHEMA_VERSION,
        "id": frame_id,
        "session": session,
        "t_s": frame["t_s"],
        "joints": [[_finite(x) for x in row] for row in joints.tolist()],
        "segments": segment_states(frame["fresh"], frame["rom"]),
        "calibrated": frame["calibrated"],
        "gait": gait_payload(frame.get("gait")),
    }
    if frame.get("sensors") is not None:
        payload["sensors"] = sensor_rows(frame["sensors"], frame.get("calibration"))
    if frame.get("features") is not None:
        payload["features"] = feature_gauges(frame["features"], frame.get("thresholds"))
    if frame.get("rules") is not None:
        payload["rules"] = plain(frame["rules"])
    if frame.get("calibration") is not None:
        payload["calibration"] = calibration_guidance(frame["calibration"])
    return payload


def encode_frame(frame: Mapping[str, Any], frame_id: int, session: str) -> bytes:
    """`frame_payload` as compact UTF-8 JSON."""
    return json.dumps(frame_payload(frame, frame_id, session), separators=(",", ":"), allow_nan=False).encode()


def gait_payload(gait: Any) -> dict[str, Any] | None:
    """A `bodypad.core.pose.GaitState` as plain values (None stays None)."""
    if gait is None:
        return None
    return {"support": gait.support, "walking": bool(gait.walking),
            "cadence_steps_min": _finite(gait.cadence_steps_min),
            "left": gait.left.phase, "right": gait.right.phase}


def sensor_rows(status: Any, calibration: Any = None) -> list[dict[str, Any]]:
    """Per-sensor rows from `Pipeline.status()` (or just its ``sensors`` list).

    Each row keeps the sensor table's fields (`bodypad.pipeline.sensors.SensorTable.summary`: rate_hz, lost,
    device_dropped, battery_pct, rssi_dbm, stale ...) and gains ``calibration``: the state given in
    ``calibration["sensors"]`` (by id or name) when published, else the fusion filter's phase.
    """
    if isinstance(status, Mapping):
        rows = status.get("sensors") or []
        fusion = ((status.get("stages") or {}).get("fusion") or {}).get("sensors") or {}
    else:
        rows, fusion = status, {}
    per_sensor = calibration.get("sensors") if isinstance(calibration, Mapping) else None
    out = []
    for row in rows:
        entry = plain(dict(row))
        sid = entry.get("sensor_id")
        state = None
        if isinstance(per_sensor, Mapping):
            state = per_sensor.get(sid, per_sensor.get(str(sid), per_sensor.get(entry.get("name"))))
        if state is None and str(sid) in fusion:
            state = fusion[str(sid)].get("phase")
        entry["calibration"] = plain(state)
        out.append(entry)
    return out


def feature_gauges(features: Any, thresholds: Any = None) -> dict[str, dict[str, Any]]:
    """Feature frame -> ``{name: {value, fresh, kind, unit, limits, thresholds}}`` for the gauges.

    `features` maps name to a `bodypad.rules.frame.Feature`, a ``(value, fresh)`` pair, a plain value,
    or a dict with ``value`` (and optionally ``fresh``, ``unit``, ``limits``, ``thresholds``). Kind,
    unit and limits default from `bodypad.core.feature_catalog.FEATURES`; `thresholds` maps feature
    name to the numbers a profile compares it with.
    """
    from bodypad.core.feature_catalog import FEATURES

    out: dict[str, dict[str, Any]] = {}
    for name, entry in dict(features).items():
        extra: Mapping[str, Any] = {}
        if isinstance(entry, Mapping):
            extra = entry
            value, fresh = entry.get("value"), entry.get("fresh", True)
        elif isinstance(entry, tuple) and len(entry) == 2:
            value, fresh = entry
        else:
            value, fresh = entry, True
        spec = FEATURES.get(name)
        limits = extra.get("limits", spec.limits if spec else None)
        marks = extra.get("thresholds", (thresholds or {}).get(name, []))
        out[str(name)] = {
            "value": plain(value),
            "fresh": bool(fresh),
            "kind": extra.get("kind", spec.kind if spec else None),
            "unit": extra.get("unit", spec.unit if spec else ""),
            "limits": plain(list(limits)) if limits is not None else None,
            "thresholds": plain(list(marks)),
        }
    return out


def calibration_guidance(calibration: Any) -> dict[str, Any]:
    """Calibration guidance for the page: ``{text, pose, countdown_s, suspect_sensors, sensors}``.

    Accepts a plain string (shown as the text) or a dict with any of those keys.
    """
    if isinstance(calibration, str):
        return {"text": calibration, "pose": None, "countdown_s": None, "suspect_sensors": []}
    data = plain(dict(calibration))
    return {"text": data.get("text"), "pose": data.get("pose"), "countdown_s": data.get("countdown_s"),
            "suspect_sensors": data.get("suspect_sensors") or [],
            **({"sensors": data["sensors"]} if "sensors" in data else {})}


def plain(value: Any) -> Any:
    """JSON-able copy: numpy to Python, tuples/sets to lists, NaN/inf to None, dataclasses to dicts."""
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        return _finite(value)
    if isinstance(value, np.generic):
        return plain(value.item())
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, list | tuple | set | frozenset):
        return [plain(v) for v in value]
    return str(value)


def _finite(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None
