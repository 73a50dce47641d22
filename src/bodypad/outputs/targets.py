"""Which target names each kind of output accepts, and the check a profile runs when it loads.

`validate_target("pynput", "spce")` raises `UnknownTargetError` with "did you mean 'space'?";
`validate_target("gamepad", "LB")` returns the canonical name ``"lb"``. Pure data and difflib: no
device library is imported, so any machine can validate any profile.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Literal

from bodypad.outputs.errors import UnknownTargetError
from bodypad.outputs.keys import KEY_ALIASES, KEYS
from bodypad.outputs.layout import GAMEPAD, GAMEPAD_ALIASES

#: What an action does with its target: press/release/tap a button, set an axis, set a hat.
TargetKind = Literal["button", "axis", "hat"]

KIND_WORDS = {"button": "key or button", "axis": "axis", "hat": "hat"}


@dataclass(frozen=True)
class TargetSet:
    """The names one kind of output accepts.

    `axes` maps each axis to its value range (low, high) in bodypad units; `pointer` says whether
    relative mouse moves are accepted.
    """

    label: str
    buttons: frozenset[str]
    axes: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    hats: frozenset[str] = frozenset()
    pointer: bool = False
    aliases: Mapping[str, str] = field(default_factory=dict)

    def names(self, kind: TargetKind) -> frozenset[str]:
        if kind == "button":
            return self.buttons
        if kind == "axis":
            return frozenset(self.axes)
        return self.hats

    def kind_of(self, name: str) -> TargetKind | None:
        """The kind of a canonical name, or None when the name is unknown."""
        for kind in ("button", "axis", "hat"):
            if name in self.names(kind):  # type: ignore[arg-type]
                return kind  # type: ignore[return-value]
        return None

    def canonical(self, name: str) -> str:
        """Lower case, spaces and dashes as underscores, aliases resolved (not validated)."""
        text = name.strip().lower()
        if len(text) > 1:
            text = re.sub(r"[\s-]+", "_", text)
        if text in self.buttons or text in self.axes or text in self.hats:
            return text
        return self.aliases.get(text, self.aliases.get(name, text))


def _union(label: str, sets: Iterable[TargetSet]) -> TargetSet:
    sets = list(sets)
    aliases: dict[str, str] = {}
    for s in reversed(sets):
        aliases.update(s.aliases)
    return TargetSet(label, frozenset().union(*(s.buttons for s in sets)),
                     {k: v for s in sets for k, v in s.axes.items()}, frozenset().union(*(s.hats for s in sets)),
                     any(s.pointer for s in sets), aliases)


KEYBOARD_MOUSE = TargetSet("keyboard and mouse", frozenset(KEYS), pointer=True, aliases=KEY_ALIASES)
GAMEPAD_TARGETS = TargetSet("gamepad", GAMEPAD.press_targets, {a.name: (a.low, a.high) for a in GAMEPAD.axes.values()},
                            frozenset(GAMEPAD.hats), aliases=GAMEPAD_ALIASES)
#: What the `log` and `record` outputs accept: anything a real backend would.
ANY_TARGET = _union("any output", [KEYBOARD_MOUSE, GAMEPAD_TARGETS])


def _a(word: str) -> str:
    return f"{'an' if word[0] in 'aeiou' else 'a'} {word}"


def suggest(name: str, candidates: Iterable[str]) -> str | None:
    """The candidate nearest to `name` (difflib ratio >= 0.6), or None."""
    found = difflib.get_close_matches(name.strip().lower(), sorted(candidates), n=1, cutoff=0.6)
    return found[0] if found else None


def check_target(targets: TargetSet, name: str, kind: TargetKind, output: str) -> str:
    """The canonical name of `name` as a `kind` target of `targets`; raises `UnknownTargetError`."""
    if isinstance(name, int) and not isinstance(name, bool):  # YAML reads `key: 1` as a number
        name = str(name)
    if not isinstance(name, str) or not name:
        raise UnknownTargetError(f"output {output!r} needs a {KIND_WORDS[kind]} name here, not {name!r}")
    canonical = targets.canonical(name)
    if canonical in targets.names(kind):
        return canonical
    actual = targets.kind_of(canonical)
    if actual is not None:
        raise UnknownTargetError(f"{name!r} is {_a(KIND_WORDS[actual])} on output {output!r}, "
                                 f"not {_a(KIND_WORDS[kind])}: "
                                 f"use it with a {'press/release/tap' if actual == 'button' else 'set ' + actual} "
                                 "action instead")
    candidates = set(targets.names(kind)) | {a for a, c in targets.aliases.items() if c in targets.names(kind)}
    best = suggest(canonical, candidates)
    hint = f"did you mean {targets.canonical(best)!r}?" if best else "no similar name exists"
    raise UnknownTargetError(f"unknown {KIND_WORDS[kind]} {name!r} for output {output!r} ({targets.label}): {hint} "
                             "(every name is listed in docs/outputs.md)")
