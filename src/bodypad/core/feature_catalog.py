"""The named posture features a profile can use: name, value kind, unit, one-line meaning.

Pure data, no computation: the features stage computes these values from the pose, the gait
state and the raw sensor signals, and the rule engine consumes them (a frame has one slot per
feature, in this order, then a profile's learned gestures: `bodypad.core.feature_frame`). This
table is the contract between the two (issue 6, "Features"); `bodypad features` prints it.

Value kinds:

- ``number``: a float in `unit`;
- ``bool``: true/false (a state such as "walking");
- ``event``: an instant; its value in a frame is the number of events since the previous frame
  (0 when none), so a rule sees it on exactly one tick.

Signs follow the body frame (DESIGN.md, "Conventions": x forward, y left, z up) where that is
natural for a user: lean roll is positive leaning right (right-hand rotation about the forward
axis), lean and head pitch positive forward/down (about the left axis), yaw and twist positive to
the left (counter-clockwise seen from above). Lateral hand motion is positive towards the user's
right, as on a screen. Features marked ``relative`` are measured from the calibrated neutral
posture, and a profile's ``recenter`` action makes the current value their new zero.

`limits` is the span a human body can produce (for the lean and head angles the extremes of the
active range of motion, AAOS "Joint Motion: Method of Measuring and Recording", 1965: thoracolumbar
lateral flexion 35°, flexion 80°, rotation 45°; cervical flexion, extension and lateral flexion 45°,
rotation 60°);
the profile validator warns about thresholds outside it. It is not a clamp.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import NamedTuple

NUMBER = "number"
BOOL = "bool"
EVENT = "event"
KINDS = (NUMBER, BOOL, EVENT)


class Feature(NamedTuple):
    """One feature's value this tick and whether it is trustworthy (see `bodypad.rules.frame`); a tick's
    features together are a `bodypad.core.feature_frame.FeatureFrame`."""

    value: float | int | bool
    fresh: bool = True

#: Feature names of a learned gesture NAME declared under a profile's ``gestures``: an event when it is
#: recognised, and a number, its distance to the nearest example in units of its rejection threshold.
GESTURE_PREFIX = "gesture."
GESTURE_DISTANCE_SUFFIX = "_distance"


def gesture_feature_kind(name: str) -> str:
    """The kind of a learned-gesture feature name: ``number`` for ``gesture.NAME_distance``, else ``event``."""
    return NUMBER if name.endswith(GESTURE_DISTANCE_SUFFIX) else EVENT


@dataclass(frozen=True, slots=True)
class FeatureSpec:
    """One named feature: value kind, unit ("" for bool and event), meaning, plausible span."""

    name: str
    kind: str
    unit: str
    description: str
    limits: tuple[float, float] | None = None
    relative: bool = False

    @property
    def group(self) -> str:
        """The part before the dot: ``torso``, ``right_hand``, ``gait`` ..."""
        return self.name.split(".", 1)[0]


def _hand(side: str) -> tuple[FeatureSpec, ...]:
    h = f"{side}_hand"
    return (
        FeatureSpec(f"{h}.height_above_head_m", NUMBER, "m",
                    f"height of the {side} wrist above the head joint (negative below it)", (-2.0, 1.0)),
        FeatureSpec(f"{h}.height_above_shoulder_m", NUMBER, "m",
                    f"height of the {side} wrist above the {side} shoulder (negative below it)", (-1.0, 1.0)),
        FeatureSpec(f"{h}.raised", BOOL, "", f"the {side} hand is held up above the head"),
        FeatureSpec(f"{h}.elevation_deg", NUMBER, "deg",
                    f"{side} upper-arm angle from hanging down: 0 by the side, 90 horizontal, 180 straight up",
                    (0.0, 180.0)),
        FeatureSpec(f"{h}.forward_reach_m", NUMBER, "m",
                    f"how far the {side} wrist is in front of the {side} shoulder, along the body's forward axis",
                    (-1.0, 1.0)),
        FeatureSpec(f"{h}.swipe_velocity_m_s", NUMBER, "m/s",
                    f"sideways speed of the {side} hand across the body, positive towards the user's right",
                    (-10.0, 10.0)),
        FeatureSpec(f"{h}.swipe_left", EVENT, "", f"a completed swipe of the {side} hand towards the user's left"),
        FeatureSpec(f"{h}.swipe_right", EVENT, "", f"a completed swipe of the {side} hand towards the user's right"),
    )


def _leg(side: str) -> tuple[FeatureSpec, ...]:
    g = f"{side}_leg"
    return (
        FeatureSpec(f"{g}.step", EVENT, "", f"a step of the {side} leg (its heel strike, paper §III-F)"),
        FeatureSpec(f"{g}.stance", BOOL, "",
                    f"the {side} foot is on the ground (stance phase); false during swing (paper §III-F)"),
    )


_ALL: tuple[FeatureSpec, ...] = (
    FeatureSpec("torso.lean_roll_deg", NUMBER, "deg",
                "sideways lean of the chest from neutral, positive leaning right", (-90.0, 90.0), relative=True),
    FeatureSpec("torso.lean_pitch_deg", NUMBER, "deg",
                "forward lean of the chest from neutral, positive leaning forward", (-90.0, 90.0), relative=True),
    FeatureSpec("torso.twist_deg", NUMBER, "deg",
                "rotation of the chest against the pelvis about the vertical, positive twisting left",
                (-90.0, 90.0), relative=True),
    FeatureSpec("torso.turn_rate_deg_s", NUMBER, "deg/s",
                "how fast the chest turns about the vertical, positive turning left", (-1000.0, 1000.0)),
    FeatureSpec("head.yaw_deg", NUMBER, "deg",
                "head turned against the chest, positive looking left", (-90.0, 90.0), relative=True),
    FeatureSpec("head.pitch_deg", NUMBER, "deg",
                "head nodded against the chest, positive looking down", (-90.0, 90.0), relative=True),
    FeatureSpec("head.roll_deg", NUMBER, "deg",
                "head tilted against the chest, positive towards the right shoulder", (-90.0, 90.0), relative=True),
    *_hand("left"),
    *_hand("right"),
    FeatureSpec("hands.distance_m", NUMBER, "m", "distance between the two wrists (hands together: about 0.1)",
                (0.0, 2.5)),
    *_leg("left"),
    *_leg("right"),
    FeatureSpec("gait.walking", BOOL, "", "walking or stepping in place (paper §III-F, Algorithm 3)"),
    FeatureSpec("gait.cadence_steps_min", NUMBER, "steps/min",
                "steps per minute over the last few steps, 0 when standing", (0.0, 300.0)),
    FeatureSpec("body.crouch_deg", NUMBER, "deg",
                "crouch depth: knee flexion of the straighter leg (both knees bend in a crouch, one in a step)",
                (0.0, 160.0)),
    FeatureSpec("body.airborne", BOOL, "", "both feet off the ground (a jump)"),
)

#: Every feature by name, in display order.
FEATURES: Mapping[str, FeatureSpec] = MappingProxyType({spec.name: spec for spec in _ALL})


def feature_names() -> tuple[str, ...]:
    """All feature names, in display order."""
    return tuple(FEATURES)


def iter_features(kind: str | None = None) -> Iterator[FeatureSpec]:
    """The features, optionally only those of one value kind (``number``, ``bool``, ``event``)."""
    return (spec for spec in _ALL if kind is None or spec.kind == kind)


def catalog_lines() -> list[str]:
    """The catalogue as aligned text lines: name, kind, unit, meaning (what `bodypad features` prints)."""
    width = max(len(name) for name in FEATURES)
    return [f"{spec.name:<{width}}  {spec.kind:<6}  {spec.unit or '-':<9}  {spec.description}" for spec in _ALL]
