"""Save and load a calibration result (`bodypad.core.calibration.Calibration`) as versioned JSON.

Layout (``format`` and ``version`` first; quaternions scalar-first (w, x, y, z))::

    {"format": "bodypad-calibration", "version": 1, "t_s": 19.5, "recenter_yaw_rad": 0.0,
     "sensors": {"0": {"segment": "chest", "mount_quat": [w, x, y, z], "world_yaw_rad": 0.12,
                       "heading_resolved": true, "cue_deg": 3.9, "still_deg": 0.8}, ...}}

``mount_quat`` is the sensor-to-segment rotation, ``world_yaw_rad`` the sensor's heading offset
(see `bodypad.core.calibration`). Errors are `CalibrationFileError` with a one-line message.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from bodypad.core.calibration import Calibration, SensorCalibration
from bodypad.core.skeleton import SEGMENT_NAMES
from bodypad.errors import BodypadError

FORMAT = "bodypad-calibration"
VERSION = 1

__all__ = ["CalibrationFileError", "save_calibration", "load_calibration", "to_dict", "from_dict"]


class CalibrationFileError(BodypadError):
    """A calibration file that cannot be read or does not match the documented layout."""


def to_dict(cal: Calibration) -> dict[str, Any]:
    """The JSON-able form of `cal`."""
    return {
        "format": FORMAT, "version": VERSION, "t_s": float(cal.t_s), "recenter_yaw_rad": float(cal.recenter_yaw_rad),
        "sensors": {str(sid): {"segment": s.segment, "mount_quat": [float(v) for v in s.mount_quat],
                               "world_yaw_rad": float(s.world_yaw_rad), "heading_resolved": bool(s.heading_resolved),
                               "cue_deg": float(s.cue_deg), "still_deg": float(s.still_deg)}
                    for sid, s in sorted(cal.sensors.items())},
    }


def _bad(source: str, path: str, expected: str, found: Any) -> CalibrationFileError:
    return CalibrationFileError(f"{source}: {path}: expected {expected}, found {found!r}; "
                                f"run `bodypad calibrate` to write a new one")


def from_dict(data: Any, source: str = "<calibration>") -> Calibration:
    """Validate and rebuild a `Calibration` from its JSON form."""
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise _bad(source, "format", f'"{FORMAT}"', data.get("format") if isinstance(data, dict) else data)
    if data.get("version") != VERSION:
        raise _bad(source, "version", str(VERSION), data.get("version"))
    sensors_raw = data.get("sensors")
    if not isinstance(sensors_raw, dict):
        raise _bad(source, "sensors", "a mapping of sensor id to calibration", sensors_raw)
    sensors = {}
    for key, entry in sensors_raw.items():
        path = f"sensors.{key}"
        if not str(key).isdigit():
            raise _bad(source, path, "a sensor id (digits)", key)
        if not isinstance(entry, dict):
            raise _bad(source, path, "a mapping", entry)
        if entry.get("segment") not in SEGMENT_NAMES:
            raise _bad(source, f"{path}.segment", "a segment name", entry.get("segment"))
        q = entry.get("mount_quat")
        if not (isinstance(q, list) and len(q) == 4 and all(isinstance(v, int | float) for v in q)) or \
                not math.isclose(float(np.linalg.norm(q)), 1.0, abs_tol=1e-3):
            raise _bad(source, f"{path}.mount_quat", "a unit quaternion [w, x, y, z]", q)
        yaw = entry.get("world_yaw_rad")
        if not isinstance(yaw, int | float) or not math.isfinite(yaw):
            raise _bad(source, f"{path}.world_yaw_rad", "a number (rad)", yaw)
        sensors[int(key)] = SensorCalibration(entry["segment"], np.asarray(q, float) / np.linalg.norm(q), float(yaw),
                                              bool(entry.get("heading_resolved", True)),
                                              float(entry.get("cue_deg", 0.0)), float(entry.get("still_deg", 0.0)))
    recenter = data.get("recenter_yaw_rad", 0.0)
    if not isinstance(recenter, int | float):
        raise _bad(source, "recenter_yaw_rad", "a number (rad)", recenter)
    return Calibration(sensors, float(recenter), float(data.get("t_s", 0.0)))


def save_calibration(cal: Calibration, path: str | Path) -> Path:
    """Write `cal` to `path` as JSON (atomically: a temporary file, then rename). Returns the path."""
    p = Path(path)
    tmp = p.with_name(p.name + ".tmp")
    try:
        tmp.write_text(json.dumps(to_dict(cal), indent=2) + "\n", encoding="utf-8")
        tmp.replace(p)
    except OSError as exc:
        raise CalibrationFileError(f"{p}: cannot write the calibration ({exc.strerror}); "
                                   f"choose another path with -o") from None
    return p


def load_calibration(path: str | Path) -> Calibration:
    """Read a calibration file written by `save_calibration`."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise CalibrationFileError(f"{p}: cannot read the calibration ({exc.strerror}); check the path "
                                   f"or run `bodypad calibrate`") from None
    except json.JSONDecodeError as exc:
        raise CalibrationFileError(f"{p}: line {exc.lineno}: expected JSON, found a syntax error ({exc.msg}); "
                                   f"run `bodypad calibrate` to write a new one") from None
    return from_dict(data, str(p))
