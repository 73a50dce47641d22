"""What the rule engine reads each tick: a feature frame, name -> `Feature(value, fresh)`.

The features stage produces one frame per tick: a mapping from feature name (the catalogue in
`bodypad.core.feature_catalog`) to a `Feature`, or to any ``(value, fresh)`` pair. Values by kind:

- number: a float in the feature's unit (``torso.lean_roll_deg`` -> degrees);
- bool: True/False;
- event: how many events happened since the previous frame (0 when none; True counts as 1).

`fresh` is False when the value cannot be trusted now (a sensor it depends on is stale or the pose
is implausible). A feature missing from the frame, not fresh, or with an unusable value (NaN, None,
text) counts as stale: every rule reading it releases what it holds and disarms until it is fresh
again and its condition has been seen false.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from bodypad.core.feature_catalog import BOOL, EVENT, NUMBER, Feature, FeatureFrame

__all__ = ["Feature", "FeatureFrame", "make_frame", "read_feature"]


def make_frame(values: Mapping[str, Any], stale: Iterable[str] = ()) -> dict[str, Feature]:
    """A frame from plain values; names in `stale` are marked not fresh."""
    stale_names = set(stale)
    return {name: Feature(value, name not in stale_names) for name, value in values.items()}


def read_feature(frame: FeatureFrame, name: str, kind: str) -> tuple[float | bool | int, bool]:
    """``(value, usable)`` for `name` read as `kind`: float for number, bool for bool, int count for event.

    `usable` is False when the feature is missing, not fresh or its value does not fit the kind.
    """
    entry = frame.get(name)
    if entry is None:
        return 0.0, False
    try:
        value, fresh = entry
    except (TypeError, ValueError):
        return 0.0, False
    if not fresh:
        return 0.0, False
    cls = type(value)  # exact type tests first: this runs for every feature a rule reads, every tick
    if cls is float and kind == NUMBER:  # the usual case, as the general path below gives it
        return (value, True) if math.isfinite(value) else (0.0, False)
    if cls is bool:
        if kind == NUMBER:
            return 0.0, False
        return (value, True) if kind == BOOL else (int(value), True)
    if cls is not float and not isinstance(value, (int, float)):
        try:  # numpy scalars and other real numbers
            value = float(value)
        except (TypeError, ValueError):
            return 0.0, False
    if not math.isfinite(value):
        return 0.0, False
    if kind == NUMBER:
        return float(value), True
    if kind == BOOL:
        return value != 0, True
    if kind == EVENT:
        return (int(value), True) if value >= 0 else (0, False)
    return 0.0, False
