"""One tick's features in a fixed order: a `FrameLayout` (the names, fixed for a run) and a `FeatureFrame`.

The features stage fills a frame's two lists, `slot_values` and `slot_fresh`, slot by slot: the
catalogue first (`bodypad.core.feature_catalog.FEATURES`, in its order), then the learned gestures a
profile declares (``gesture.NAME`` and ``gesture.NAME_distance`` per gesture, in the profile's order,
`gesture_layout`). The rules look each feature name up in the layout once, when a profile is
compiled, and read the lists by index every tick. Everything else reads a frame by name: it is a
read-only mapping of feature name -> `Feature(value, fresh)`.

A slot holds a value of its feature's kind: a float for a number (NaN or infinite when it could not
be computed), a bool for a bool, an int count (0 or more) for an event.

Layouts are shared: `frame_layout` returns one object per list of names, so that a frame's layout
can be compared by identity.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from types import MappingProxyType
from typing import Any

from bodypad.core.feature_catalog import (
    FEATURES,
    GESTURE_DISTANCE_SUFFIX,
    GESTURE_PREFIX,
    Feature,
    gesture_feature_kind,
)


def feature_kind(name: str) -> str:
    """The value kind of a feature name: the catalogue's, else a learned gesture's (`gesture_feature_kind`)."""
    spec = FEATURES.get(name)
    return spec.kind if spec is not None else gesture_feature_kind(name)


def gesture_feature_names(gesture: str) -> tuple[str, str]:
    """The feature names of learned gesture `gesture`: its event and its distance number."""
    return f"{GESTURE_PREFIX}{gesture}", f"{GESTURE_PREFIX}{gesture}{GESTURE_DISTANCE_SUFFIX}"


class FrameLayout:
    """The slots of a feature frame: `names` in order, `index` name -> slot, `kinds` each slot's value kind."""

    __slots__ = ("index", "kinds", "names")

    def __init__(self, names: Iterable[str]) -> None:
        self.names: tuple[str, ...] = tuple(dict.fromkeys(names))
        self.index: Mapping[str, int] = MappingProxyType({name: i for i, name in enumerate(self.names)})
        self.kinds: tuple[str, ...] = tuple(feature_kind(name) for name in self.names)

    def __len__(self) -> int:
        return len(self.names)

    def __repr__(self) -> str:
        extra = self.names[len(FEATURES):] if self.names[:len(FEATURES)] == tuple(FEATURES) else self.names
        return f"FrameLayout({len(self.names)} slots{': ' + ', '.join(extra) if extra else ''})"


_LAYOUTS: dict[tuple[str, ...], FrameLayout] = {}


def frame_layout(extra: Iterable[str] = ()) -> FrameLayout:
    """The layout of the catalogue followed by the `extra` names (catalogue names and repeats left out).

    One object per distinct list of names: two stages that build the layout of one profile get the same one.
    """
    names = tuple(dict.fromkeys(name for name in extra if name not in FEATURES))
    layout = _LAYOUTS.get(names)
    if layout is None:
        layout = _LAYOUTS[names] = FrameLayout((*FEATURES, *names))
    return layout


def gesture_layout(gestures: Iterable[str]) -> FrameLayout:
    """The layout of a run whose profile declares the learned `gestures` (names, in the profile's order)."""
    return frame_layout(name for gesture in gestures for name in gesture_feature_names(gesture))


#: The catalogue's features alone: the frame of a profile without learned gestures.
CATALOGUE = frame_layout()


#: Features by name, name -> `Feature` or any ``(value, fresh)`` pair: what the rule engine accepts (a
#: `FeatureFrame` is one; `bodypad.rules.frame.as_frame` puts any other into a layout).
FeaturesByName = Mapping[str, Feature | tuple[Any, bool]]


class FeatureFrame(Mapping[str, Feature]):
    """One tick's features: `slot_values` and `slot_fresh`, two lists in `layout` order (module docstring).

    Read by name it is a mapping of feature name -> `Feature(value, fresh)` (``frame[name]``, ``get``,
    iteration over the names in layout order); the rules read the lists by slot.
    """

    __slots__ = ("layout", "slot_fresh", "slot_values")

    def __init__(self, layout: FrameLayout, values: list[float | int | bool], fresh: list[bool]) -> None:
        self.layout = layout
        self.slot_values = values
        self.slot_fresh = fresh

    def __getitem__(self, name: str) -> Feature:
        i = self.layout.index[name]
        return Feature(self.slot_values[i], self.slot_fresh[i])

    def __contains__(self, name: object) -> bool:
        return name in self.layout.index

    def __iter__(self) -> Iterator[str]:
        return iter(self.layout.names)

    def __len__(self) -> int:
        return len(self.layout.names)

    def stale(self) -> list[str]:
        """The names of the features that are not fresh, in layout order."""
        return [name for name, fresh in zip(self.layout.names, self.slot_fresh, strict=True) if not fresh]

    def __repr__(self) -> str:
        return f"FeatureFrame({dict(self.items())!r})"
