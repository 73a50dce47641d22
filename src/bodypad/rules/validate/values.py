"""Plain values: the report that collects a document's issues, and the walk over a schema table's checked keys.

Every check of a plain key is data in `bodypad.rules.schema` (its `Key.check` and `Key.default`);
`Report.plain` runs them for one mapping and `Report.value` for one key. Each message names the
path, what was expected and what was found (`found`), and the nearest name when there is one.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import Any

from bodypad.files.yaml import LoadedDocument, PathParts, path_text
from bodypad.rules.checks import Mismatch, nearest
from bodypad.rules.errors import ERROR, WARNING, ProfileIssue
from bodypad.rules.schema import Key


class Invalid(Exception):
    """The value at hand was reported; stop building this part."""


def found(value: Any) -> str:
    """How a YAML value reads in a message: ``'text'``, ``12``, ``true``, ``a list``, ``nothing (null)``."""
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return repr(value if len(value) <= 40 else value[:37] + "...")
    if isinstance(value, dict):
        return "a mapping" if value else "an empty mapping"
    if isinstance(value, list):
        return "a list" if value else "an empty list"
    return f"a {type(value).__name__}"


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the nearest candidate, or ``""``."""
    best = nearest(name, candidates)
    return f" (did you mean {best!r}?)" if best else ""


def number_text(value: float) -> str:
    """A number as a message shows it: ``0.1``, ``900``."""
    return f"{value:g}"


class Report:
    """The errors and warnings found in one document, each with its path and line."""

    def __init__(self, doc: LoadedDocument) -> None:
        self.doc = doc
        self.errors: list[ProfileIssue] = []
        self.warnings: list[ProfileIssue] = []

    def issue(self, path: PathParts, message: str, severity: str = ERROR) -> ProfileIssue:
        return ProfileIssue(self.doc.source, path_text(path), message, self.doc.lines.line(path), severity)

    def error(self, path: PathParts, message: str) -> None:
        self.errors.append(self.issue(path, message))

    def fail(self, path: PathParts, message: str) -> Invalid:
        """Report an error and return the exception that stops building this part: ``raise report.fail(...)``."""
        self.error(path, message)
        return Invalid()

    def warn(self, path: PathParts, message: str) -> None:
        self.warnings.append(self.issue(path, message, WARNING))

    def optional(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        """Run a check; return None instead of raising when it reported a problem."""
        try:
            return fn(*args, **kwargs)
        except Invalid:
            return None

    def check_keys(self, mapping: Mapping[Any, Any], path: PathParts, allowed: Iterable[str],
                   elsewhere: Mapping[str, str] | None = None) -> None:
        """Warn about keys not in `allowed`; `elsewhere` explains keys that belong to another kind of mapping."""
        allowed = list(allowed)
        for key in mapping:
            text = str(key)
            if text in allowed:
                continue
            if elsewhere and text in elsewhere:
                self.warn((*path, text), f"ignored: {elsewhere[text]}")
            else:
                self.warn((*path, text), f"unknown key, ignored{did_you_mean(text, allowed)}")

    def mapping(self, value: Any, path: PathParts, expected: str) -> dict[Any, Any]:
        if not isinstance(value, dict):
            raise self.fail(path, f"expected {expected}, found {found(value)}")
        return value

    def missing(self, path: PathParts, key: Key) -> None:
        """Report that the required `key` is absent from the mapping at `path`."""
        self.error(path, f"expected a {key.name!r} key ({key.missing or key.help}), found none")

    def check(self, value: Any, check: Callable[[Any], Any], path: PathParts, **fields: str) -> Any:
        """`value` through `check`; a `Mismatch` is reported at `path` (its text filled in from `fields`)."""
        try:
            return check(value)
        except Mismatch as exc:
            hint = f" ({exc.hint})" if exc.hint else ""
            expected = exc.expected.format(**fields) if fields else exc.expected
            raise self.fail(path, f"expected {expected}, found {found(value)}{hint}") from None

    def value(self, mapping: Mapping[Any, Any], key: Key, path: PathParts, **fields: str) -> Any:
        """The checked value of `key` in the mapping at `path`, or its default; `Invalid` when reported."""
        if key.name not in mapping:
            if key.required:
                self.missing(path, key)
                raise Invalid()
            return key.default
        assert key.check is not None, f"{key.name} has no check"
        return self.check(mapping[key.name], key.check, (*path, key.name), **fields)

    def plain(self, mapping: Mapping[Any, Any], table: Mapping[str, Key], path: PathParts,
              **fields: str) -> dict[str, Any]:
        """Every optional key of `table` that has a check, in table order: its value, its default when absent,
        or None when it was wrong (and reported). `fields` fill in the checks' texts (``{unit}``)."""
        return {key.name: self.optional(self.value, mapping, key, path, **fields)
                for key in table.values() if key.check is not None and not key.required}
