"""What the rule engine reads each tick: a feature frame, and which of the features it reads are usable.

The features stage hands on one `FeatureFrame` per tick (`bodypad.core.feature_frame`): values and
freshness in the slots of the run's layout. Values by kind:

- number: a float in the feature's unit (``torso.lean_roll_deg`` -> degrees);
- bool: True/False;
- event: how many events happened since the previous frame (0 when none).

`fresh` is False when the value cannot be trusted now (a sensor it depends on is stale or the pose
is implausible). A feature missing from the frame, not fresh, or with an unusable value (NaN, None,
text) counts as stale: every rule reading it releases what it holds and disarms until it is fresh
again and its condition has been seen false.

The engine compiles the features its rules read to slots once (`FrameReads`) and asks each tick which
of them are stale. Any other mapping of name -> ``(value, fresh)`` (`make_frame`, a test's dict, a
frame of another layout) is first put into the engine's layout by name (`as_frame`), each value as its
kind is held (`slot_value`: True counts as 1 event, a whole number as a float, and so on).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from operator import itemgetter
from typing import Any

from bodypad.core.feature_catalog import BOOL, EVENT, NUMBER, Feature
from bodypad.core.feature_frame import FeatureFrame, FeaturesByName, FrameLayout

__all__ = ["Feature", "FeatureFrame", "FeaturesByName", "FrameReads", "as_frame", "make_frame", "slot_value"]

#: The value of a stale slot that `as_frame` fills (never read: a rule reading it is stale).
_NO_VALUE = 0.0


def make_frame(values: Mapping[str, Any], stale: Iterable[str] = ()) -> dict[str, Feature]:
    """A frame from plain values; names in `stale` are marked not fresh."""
    stale_names = set(stale)
    return {name: Feature(value, name not in stale_names) for name, value in values.items()}


def slot_value(value: Any, kind: str) -> tuple[float | int | bool, bool]:
    """``(value, usable)``: `value` as a slot of `kind` holds it, a float for a number, a bool for a bool,
    an int count for an event. Not usable: None, text, a bool read as a number, NaN or infinity, a
    negative count."""
    if isinstance(value, bool):
        return (_NO_VALUE, False) if kind == NUMBER else (value if kind == BOOL else int(value), True)
    if value is None or isinstance(value, str | bytes):
        return _NO_VALUE, False
    try:  # ints, floats, numpy scalars and other real numbers
        number = float(value)
    except (TypeError, ValueError):
        return _NO_VALUE, False
    if not math.isfinite(number):
        return _NO_VALUE, False
    if kind == NUMBER:
        return number, True
    if kind == BOOL:
        return number != 0, True
    return (int(number), True) if kind == EVENT and number >= 0 else (_NO_VALUE, False)


def as_frame(features: FeaturesByName, layout: FrameLayout) -> FeatureFrame:
    """`features` in the slots of `layout`: the frame itself when it already has that layout, else its
    entries by name (`slot_value`); a name it lacks, an entry that is not a ``(value, fresh)`` pair, or
    an unusable value gives a stale slot."""
    if type(features) is FeatureFrame and features.layout is layout:
        return features
    values: list[float | int | bool] = []
    fresh: list[bool] = []
    for name, kind in zip(layout.names, layout.kinds, strict=True):
        value, usable = _NO_VALUE, False
        entry = features.get(name)
        if entry is not None:
            try:
                raw, ok = entry
            except (TypeError, ValueError):
                ok = False
            if ok:
                value, usable = slot_value(raw, kind)
        values.append(value)
        fresh.append(usable)
    return FeatureFrame(layout, values, fresh)


def _picker(slots: tuple[int, ...]) -> Callable[[Sequence[Any]], tuple[Any, ...]]:
    """``seq -> tuple of seq[i] for i in slots``: an `itemgetter` (which gives a bare item for one slot)."""
    if not slots:
        return lambda seq: ()
    if len(slots) == 1:
        slot = slots[0]
        return lambda seq: (seq[slot],)
    return itemgetter(*slots)


class FrameReads:
    """Features read as kinds (``(name, kind)`` pairs), compiled to the slots of `layout` once.

    `stale(frame)` gives the reads that are not usable in a frame of that layout: not fresh, a number
    that is NaN or infinite, or a bool read as a number (never usable). Every name read must be in
    the layout. A rule reads each feature as its own kind; an analog rule reads a number, and gets
    an event's count as it is.
    """

    __slots__ = ("_checks", "_fresh_of", "_numbers_of", "_usable_ever", "reads")

    def __init__(self, reads: Iterable[tuple[str, str]], layout: FrameLayout) -> None:
        self.reads: tuple[tuple[str, str], ...] = tuple(dict.fromkeys(reads))
        slots = tuple(layout.index[name] for name, _ in self.reads)
        numbers = tuple(layout.kinds[slot] == NUMBER for slot in slots)
        never = tuple(kind == NUMBER and layout.kinds[slot] == BOOL
                      for (_, kind), slot in zip(self.reads, slots, strict=True))
        #: Per read: the read, its slot, whether the slot holds a number, whether it can never be used.
        self._checks = tuple(zip(self.reads, slots, numbers, never, strict=True))
        self._usable_ever = not any(never)
        self._fresh_of = _picker(slots)
        number_slots = dict.fromkeys(slot for slot, number in zip(slots, numbers, strict=True) if number)
        self._numbers_of = _picker(tuple(number_slots))

    def stale(self, frame: FeatureFrame) -> tuple[tuple[str, str], ...]:
        """The reads not usable in `frame` (of the layout compiled for), in `reads` order; () when all are."""
        values, fresh = frame.slot_values, frame.slot_fresh
        read_fresh = self._fresh_of(fresh)
        if all(read_fresh):
            if self._usable_ever and all(map(math.isfinite, self._numbers_of(values))):
                return ()
        elif not any(read_fresh):  # nothing tracked (before calibration, sensors gone): every read
            return self.reads
        return tuple(read for read, slot, number, never in self._checks
                     if never or not fresh[slot] or (number and not math.isfinite(values[slot])))
