"""Checks for one value of a profile, as cfgv's ``check_*`` functions are (asottile/cfgv, ``cfgv.py``).

A check is called with the YAML value and returns it as the profile keeps it, or raises `Mismatch`
saying what was expected and, where one helps, a hint. The validator adds the file, line and path
and how the value reads: ``wrong_types.yaml:14: rules[1].analog.deadzone: expected a number >= 0
(deg), found -1``. `Mismatch.expected` may name fields (``{unit}``) that the validator fills in
from the rule at hand. `bodypad.rules.schema` gives each plain key its check.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

#: Rule, layer, gesture and cooldown group names.
NAME_PATTERN = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.\-]*$")
MAX_NAME = 64


class Mismatch(ValueError):
    """A value a check refuses: `expected` completes "expected ..., found ..."; `hint` is said after it."""

    def __init__(self, expected: str, hint: str = "") -> None:
        super().__init__(expected)
        self.expected = expected
        self.hint = hint


def nearest(name: str, candidates: Iterable[str]) -> str | None:
    """The candidate closest to `name` (difflib ratio >= 0.6), or None."""
    best = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return best[0] if best else None


@dataclass(frozen=True, slots=True)
class Number:
    """A finite int or float, not a boolean, within the bounds (`above` is exclusive); returned as a float."""

    expected: str
    minimum: float | None = None
    maximum: float | None = None
    above: float | None = None

    def __call__(self, value: Any) -> float:
        ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
        if ok and self.minimum is not None and value < self.minimum:
            ok = False
        if ok and self.maximum is not None and value > self.maximum:
            ok = False
        if ok and self.above is not None and not value > self.above:
            ok = False
        if not ok:
            raise Mismatch(self.expected)
        return float(value)


@dataclass(frozen=True, slots=True)
class Text:
    """A string that is not blank."""

    expected: str = "text"

    def __call__(self, value: Any) -> str:
        if not isinstance(value, str) or not value.strip():
            raise Mismatch(self.expected)
        return value


@dataclass(frozen=True, slots=True)
class Boolean:
    """true or false."""

    def __call__(self, value: Any) -> bool:
        if not isinstance(value, bool):
            raise Mismatch("true or false")
        return value


@dataclass(frozen=True, slots=True)
class Name:
    """A name of letters, digits and ``_ . -`` (not starting with ``.`` or ``-``), at most `MAX_NAME` long."""

    what: str

    def __call__(self, value: Any) -> str:
        if not isinstance(value, str) or not NAME_PATTERN.match(value) or len(value) > MAX_NAME:
            raise Mismatch(f"{self.what} (letters, digits, _ . -; at most {MAX_NAME})")
        return value


@dataclass(frozen=True, slots=True)
class OneOf:
    """One of the `choices` (strings), with the nearest one as the hint for a misspelling."""

    choices: tuple[str, ...]
    expected: str

    def __call__(self, value: Any) -> str:
        if isinstance(value, str) and value in self.choices:
            return value
        best = nearest(value, self.choices) if isinstance(value, str) else None
        raise Mismatch(self.expected, f"did you mean {best!r}?" if best else "")


@dataclass(frozen=True, slots=True)
class Version:
    """A schema version this bodypad reads; a newer one is told to upgrade."""

    supported: tuple[int, ...]

    def __call__(self, value: Any) -> int:
        number = isinstance(value, int) and not isinstance(value, bool)
        if not number or value not in self.supported:
            newer = number and value > max(self.supported)
            raise Mismatch(f"the schema version ({', '.join(str(v) for v in self.supported)})",
                           "written for a newer bodypad? upgrade it" if newer else "")
        return value
