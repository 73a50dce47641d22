"""The body configuration file: body size, which sensor drives which segment, unsensed segments, ROM limits.

YAML, loaded with the safe loader (nothing evaluated; `bodypad.files.yaml`)::

    version: 1
    height_m: 1.75                       # segment lengths follow from it (bodypad.core.skeleton)
    lengths_m: {upper_arm_m: 0.33}       # optional per-user overrides, any BodyDimensions length field
    sensors:                             # sensor id -> segment; mount: optional axis remap (core.frames.Mount)
      - {id: 0, segment: chest}
      - {id: 4, segment: left_forearm, mount: "+X-Z+Y"}
    pelvis: chest_heading                # chest | chest_heading | thighs_heading | sensor | fixed
    unsensed:                            # optional: what a segment without a sensor does
      left_clavicle: chest               #   rigid with that segment, "pelvis", or "rest" (N-pose)
    rom:                                 # optional: joint limits in degrees (bodypad.core.rom); null = off
      left_shoulder: {flexion_deg: 90, extension_deg: 60, abduction_deg: 90, adduction_deg: 40}
      left_elbow: {flexion_deg: [-10, 150], lateral_deg: 30, twist_deg: [-80, 80]}

Every joint also takes ``twist_deg: [min, max]`` (or null), its axial rotation about the child's long
axis: positive is internal rotation (shoulder, hip), pronation (elbow), a turn to the left (neck, spine).

A sensor entry with a ``mount`` declares that after that remap the board is aligned with its segment
(x forward, y left, z up in the N-pose); calibration then reports boards that are not ("left forearm
sensor appears upside down"). Without ``mount`` any orientation is accepted and calibration finds it.

Unsensed segments default to: clavicles rigid with the chest, pelvis segments with the pelvis,
head with the chest, forearm with its upper arm, upper arm with the chest, shin with its thigh,
thigh with the pelvis. The pelvis orientation (``pelvis``) is the chest's (``chest``), the chest's
heading kept upright (``chest_heading``, default), the mean heading of the thighs kept upright
(``thighs_heading``), the orientation of a lower-back sensor (``sensor``: a sensor on ``pelvis``), or
the N-pose (``fixed``).

Besides the skeleton's segments a sensor may sit on a site that is not a segment of the model
(`SENSOR_SITES`): ``pelvis`` (lower back, at L5/sacrum) and ``left_foot`` / ``right_foot`` (on the
instep or shoe, x to the toe, y left, z up with the foot flat). They feed the gait: heel strikes come
from the foot sensors when both feet carry one (`bodypad.core.steps_foot`), else from the shin/thigh
sensors, else from a trunk sensor on the pelvis or chest (`bodypad.core.steps_trunk`).

The default configuration is the paper's ten-sensor placement (§III-A) in the simulator's id order:
0 chest, 1 head, 2/3 left/right upper arm, 4/5 left/right forearm, 6/7 left/right thigh, 8/9
left/right shin. Errors are `BodyConfigError`: one line naming the file, the line, the path inside
it (``sensors[2].segment``), what was expected and what was found.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from bodypad.core.frames import Mount, MountError
from bodypad.core.rom import DEFAULT_LIMITS, JointLimit
from bodypad.core.skeleton import SEGMENT_NAMES, BodyDimensions, Skeleton
from bodypad.errors import BodypadError
from bodypad.files.yaml import LineIndex, LoadedDocument, YamlFileError, load_document

__all__ = ["BodyConfigError", "SensorBinding", "BodyConfig", "DEFAULT_BODY", "load_body_config", "parse_body_config",
           "PELVIS_MODES", "DEFAULT_UNSENSED", "SENSOR_SITES", "EXTRA_SITES"]

VERSION = 1
PELVIS_MODES = ("chest", "chest_heading", "thighs_heading", "sensor", "fixed")
#: Where a sensor may sit that is not a segment of the skeleton (module docstring).
EXTRA_SITES = ("pelvis", "left_foot", "right_foot")
SENSOR_SITES = (*SEGMENT_NAMES, *EXTRA_SITES)
_LENGTH_FIELDS = tuple(f.name for f in fields(BodyDimensions) if f.name != "height_m")
_TOP_KEYS = ("version", "height_m", "lengths_m", "sensors", "pelvis", "unsensed", "rom")

#: What each segment follows when no sensor drives it (module docstring).
DEFAULT_UNSENSED: dict[str, str] = {
    "chest": "pelvis", "head": "chest",
    "left_clavicle": "chest", "right_clavicle": "chest",
    "left_upper_arm": "chest", "right_upper_arm": "chest",
    "left_forearm": "left_upper_arm", "right_forearm": "right_upper_arm",
    "left_pelvis": "pelvis", "right_pelvis": "pelvis",
    "left_thigh": "pelvis", "right_thigh": "pelvis",
    "left_shin": "left_thigh", "right_shin": "right_thigh",
}
PAPER_SENSORS = ("chest", "head", "left_upper_arm", "right_upper_arm", "left_forearm", "right_forearm",
                 "left_thigh", "right_thigh", "left_shin", "right_shin")


class BodyConfigError(BodypadError):
    """A body configuration file that does not match the documented layout."""


@dataclass(frozen=True)
class SensorBinding:
    """Sensor `sensor_id` drives `segment`; `mount` the axis remap applied before fusion, or None."""

    sensor_id: int
    segment: str
    mount: Mount | None = None


@dataclass(frozen=True)
class BodyConfig:
    """A validated body configuration (see the module docstring)."""

    height_m: float = 1.75
    lengths_m: dict[str, float] = field(default_factory=dict)
    sensors: tuple[SensorBinding, ...] = tuple(SensorBinding(i, s) for i, s in enumerate(PAPER_SENSORS))
    pelvis: str = "chest_heading"
    unsensed: dict[str, str] = field(default_factory=lambda: dict(DEFAULT_UNSENSED))
    rom: dict[str, JointLimit | None] = field(default_factory=lambda: dict(DEFAULT_LIMITS))
    source: str = "<default>"

    def skeleton(self) -> Skeleton:
        """The body model sized from `height_m` and the overrides."""
        return Skeleton(BodyDimensions(height_m=self.height_m, **self.lengths_m))

    @property
    def segment_by_sensor(self) -> dict[int, str]:
        return {b.sensor_id: b.segment for b in self.sensors}

    @property
    def mounts(self) -> dict[int, Mount]:
        """Sensor id -> mount remap, for `FusionStage(mounts=...)`."""
        return {b.sensor_id: b.mount for b in self.sensors if b.mount is not None}

    def follow_order(self) -> list[tuple[str, str]]:
        """(segment, followed) for every unsensed segment, in an order where the followed one comes first."""
        sensed = {b.segment for b in self.sensors}
        pending = {s: self.unsensed[s] for s in SEGMENT_NAMES if s not in sensed}
        done = set(sensed) | {"pelvis", "rest"}
        order = []
        while pending:
            ready = [s for s, f in pending.items() if f in done]
            if not ready:  # validated against cycles; a defensive stop
                break
            for s in ready:
                order.append((s, pending.pop(s)))
                done.add(s)
        return order


DEFAULT_BODY = BodyConfig()


def _err(doc: LoadedDocument, path: str, expected: str, found: Any) -> BodyConfigError:
    return BodyConfigError(f"{doc.where(path)}: {path}: expected {expected}, found {found!r}")


def _number(doc: LoadedDocument, path: str, value: Any, lo: float, hi: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not lo <= float(value) <= hi:
        raise _err(doc, path, f"a number from {lo:g} to {hi:g}", value)
    return float(value)


def _limit(doc: LoadedDocument, path: str, name: str, value: Any) -> JointLimit | None:
    if value is None:
        return None
    base = DEFAULT_LIMITS[name]
    if not isinstance(value, dict):
        raise _err(doc, path, "a mapping of limits in degrees, or null", value)
    allowed = ("flexion_deg", "lateral_deg", "twist_deg") if base.kind == "hinge" else \
        ("flexion_deg", "extension_deg", "abduction_deg", "adduction_deg", "twist_deg")
    out: dict[str, Any] = {}
    for key, v in value.items():
        if key not in allowed:
            raise _err(doc, f"{path}.{key}", f"one of {', '.join(allowed)}", key)
        if key == "twist_deg" and v is None:
            out[key] = None  # no limit on the axial rotation of this joint
        elif (base.kind == "hinge" and key == "flexion_deg") or key == "twist_deg":
            lo_max = (-90, 180) if key == "flexion_deg" else (-180, 180)
            if not (isinstance(v, list) and len(v) == 2):
                expected = "[min, max] in degrees" + (" or null" if key == "twist_deg" else "")
                raise _err(doc, f"{path}.{key}", expected, v)
            lo = _number(doc, f"{path}.{key}[0]", v[0], *lo_max)
            hi = _number(doc, f"{path}.{key}[1]", v[1], *lo_max)
            if lo >= hi:
                raise _err(doc, f"{path}.{key}", "min below max", v)
            out[key] = (lo, hi)
        else:
            out[key] = _number(doc, f"{path}.{key}", v, 0, 180)
    return JointLimit(**{**base.__dict__, **out})


def parse_body_config(data: Any, source: str = "<body config>", lines: LineIndex | None = None) -> BodyConfig:
    """Validate a parsed YAML document into a `BodyConfig`; raise `BodyConfigError` naming the line and path.

    `lines` (from `bodypad.files.yaml`) gives each message its line; without it messages name the path only.
    """
    doc = LoadedDocument(data, lines or LineIndex(), source)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise _err(doc, "(top level)", "a mapping", type(data).__name__)
    for key in data:
        if key not in _TOP_KEYS:
            raise _err(doc, str(key), f"one of {', '.join(_TOP_KEYS)}", key)
    if data.get("version", VERSION) != VERSION:
        raise _err(doc, "version", str(VERSION), data.get("version"))
    height = _number(doc, "height_m", data.get("height_m", 1.75), 0.8, 2.5)
    lengths_raw = data.get("lengths_m") or {}
    if not isinstance(lengths_raw, dict):
        raise _err(doc, "lengths_m", "a mapping of length names to metres", lengths_raw)
    lengths = {}
    for key, v in lengths_raw.items():
        if key not in _LENGTH_FIELDS:
            raise _err(doc, f"lengths_m.{key}", f"one of {', '.join(_LENGTH_FIELDS)}", key)
        lengths[key] = _number(doc, f"lengths_m.{key}", v, 0.01, 1.5)
    sensors_raw = data.get("sensors")
    if sensors_raw is None:
        sensors = DEFAULT_BODY.sensors
    else:
        if not isinstance(sensors_raw, list) or not sensors_raw:
            raise _err(doc, "sensors", "a non-empty list of {id, segment, mount}", sensors_raw)
        out = []
        seen_ids: set[int] = set()
        seen_segments: set[str] = set()
        for i, entry in enumerate(sensors_raw):
            path = f"sensors[{i}]"
            if not isinstance(entry, dict):
                raise _err(doc, path, "a mapping {id, segment, mount}", entry)
            for key in entry:
                if key not in ("id", "segment", "mount"):
                    raise _err(doc, f"{path}.{key}", "one of id, segment, mount", key)
            sid = entry.get("id")
            if isinstance(sid, bool) or not isinstance(sid, int) or not 0 <= sid <= 255:
                raise _err(doc, f"{path}.id", "a sensor id 0-255", sid)
            if sid in seen_ids:
                raise _err(doc, f"{path}.id", "each sensor id once", sid)
            seg = entry.get("segment")
            if seg not in SENSOR_SITES:
                raise _err(doc, f"{path}.segment", f"one of {', '.join(SENSOR_SITES)}", seg)
            if seg in seen_segments:
                raise _err(doc, f"{path}.segment", "each segment driven by one sensor", seg)
            mount = None
            if entry.get("mount") is not None:
                try:
                    mount = Mount.parse(entry["mount"])
                except MountError as exc:
                    raise BodyConfigError(f"{doc.where(f'{path}.mount')}: {path}.mount: {exc}") from None
            seen_ids.add(sid)
            seen_segments.add(seg)
            out.append(SensorBinding(sid, seg, mount))
        sensors = tuple(out)
    pelvis = data.get("pelvis", "chest_heading")
    if pelvis not in PELVIS_MODES:
        raise _err(doc, "pelvis", f"one of {', '.join(PELVIS_MODES)}", pelvis)
    unsensed = dict(DEFAULT_UNSENSED)
    unsensed_raw = data.get("unsensed") or {}
    if not isinstance(unsensed_raw, dict):
        raise _err(doc, "unsensed", "a mapping segment -> segment it follows", unsensed_raw)
    targets = (*SEGMENT_NAMES, "pelvis", "rest")
    for key, v in unsensed_raw.items():
        if key not in SEGMENT_NAMES:
            raise _err(doc, f"unsensed.{key}", f"a segment name ({', '.join(SEGMENT_NAMES)})", key)
        if v not in targets or v == key:
            raise _err(doc, f"unsensed.{key}", "another segment name, pelvis or rest", v)
        unsensed[key] = v
    rom = dict(DEFAULT_LIMITS)
    rom_raw = data.get("rom") or {}
    if not isinstance(rom_raw, dict):
        raise _err(doc, "rom", "a mapping joint -> limits", rom_raw)
    for key, v in rom_raw.items():
        if key not in DEFAULT_LIMITS:
            raise _err(doc, f"rom.{key}", f"one of {', '.join(DEFAULT_LIMITS)}", key)
        rom[key] = _limit(doc, f"rom.{key}", key, v)
    config = BodyConfig(height, lengths, sensors, pelvis, unsensed, rom, source)
    sensed = {b.segment for b in sensors}
    order = {s for s, _ in config.follow_order()}
    stuck = [s for s in SEGMENT_NAMES if s not in sensed and s not in order]
    if stuck:
        raise _err(doc, f"unsensed.{stuck[0]}", "a chain that ends at a sensed segment, pelvis or rest (no loop)",
                   unsensed[stuck[0]])
    if pelvis == "chest_heading" or pelvis == "chest":
        if "chest" not in sensed:
            raise _err(doc, "pelvis", "thighs_heading or fixed when no sensor is on the chest", pelvis)
    if pelvis == "sensor" and "pelvis" not in sensed:
        raise _err(doc, "pelvis", "another mode when no sensor is on the pelvis (segment: pelvis)", pelvis)
    if pelvis == "thighs_heading" and not {"left_thigh", "right_thigh"} & sensed:
        raise _err(doc, "pelvis", "chest_heading or fixed when no sensor is on a thigh", pelvis)
    try:
        config.skeleton()
    except ValueError as exc:
        raise BodyConfigError(f"{doc.where('lengths_m')}: lengths_m: {exc}") from None
    return config


def load_body_config(path: str | Path | None) -> BodyConfig:
    """Read and validate a body configuration file; None gives `DEFAULT_BODY`."""
    if path is None:
        return DEFAULT_BODY
    try:
        doc = load_document(path, "body configuration")
    except YamlFileError as exc:
        raise BodyConfigError(str(exc)) from None
    return parse_body_config(doc.data, doc.source, doc.lines)
