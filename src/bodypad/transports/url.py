"""Source URLs: ``scheme://target?option=value&...``, with typed, documented options.

Every transport declares its options; an unknown option or a bad value is a `SourceURLError`
whose message restates that transport's grammar.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any
from urllib.parse import parse_qsl, urlsplit

from bodypad.errors import SourceURLError


@dataclass(frozen=True, slots=True)
class SourceURL:
    """A split source URL. `target` is host[:port] and/or path joined as written."""

    raw: str
    scheme: str
    target: str
    query: tuple[tuple[str, str], ...]

    @classmethod
    def parse(cls, raw: str) -> SourceURL:
        if "://" not in raw:
            raise SourceURLError(
                f"source {raw!r} is not a URL: write it as scheme://target, e.g. serial:///dev/ttyUSB0, "
                "udp://127.0.0.1:7770, replay://session.bpr or sim://still"
            )
        try:
            parts = urlsplit(raw)
        except ValueError as exc:
            raise SourceURLError(f"source {raw!r} is not a valid URL ({exc}); write it as scheme://target") from None
        try:
            query = tuple(parse_qsl(parts.query, keep_blank_values=True, strict_parsing=bool(parts.query)))
        except ValueError:
            raise SourceURLError(
                f"source {raw!r} has a malformed query: write options as ?name=value&name=value") from None
        return cls(raw=raw, scheme=parts.scheme.lower(), target=parts.netloc + parts.path, query=query)


@dataclass(frozen=True, slots=True)
class Option:
    """One URL option: how to parse it, its default, and a few words for the grammar."""

    parse: Callable[[str], Any]
    default: Any
    help: str


def parse_options(url: SourceURL, options: dict[str, Option], grammar: str) -> dict[str, Any]:
    """Typed option values for `url`, defaults filled in; errors restate `grammar`."""
    values = {name: opt.default for name, opt in options.items()}
    seen: set[str] = set()
    for name, text in url.query:
        if name not in options:
            known = ", ".join(sorted(options)) or "none"
            raise SourceURLError(f"{url.raw}: unknown option {name!r} (options: {known}); grammar: {grammar}")
        if name in seen:
            raise SourceURLError(f"{url.raw}: option {name!r} given twice; grammar: {grammar}")
        seen.add(name)
        try:
            values[name] = options[name].parse(text)
        except (ValueError, TypeError) as exc:
            raise SourceURLError(
                f"{url.raw}: bad value {text!r} for {name!r} ({options[name].help}: {exc}); grammar: {grammar}"
            ) from None
    return values


# Option parsers. Each raises ValueError with a short reason.

def positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise ValueError("must be > 0")
    return value


def non_negative_float(text: str) -> float:
    value = float(text)
    if not value >= 0:
        raise ValueError("must be >= 0")
    return value


def positive_int(text: str) -> int:
    value = int(text)
    if value <= 0:
        raise ValueError("must be > 0")
    return value


def boolean(text: str) -> bool:
    lowered = text.strip().lower()
    if lowered in ("1", "true", "yes", "on"):
        return True
    if lowered in ("0", "false", "no", "off"):
        return False
    raise ValueError("must be true/false or 1/0")


def sensor_id_set(text: str) -> frozenset[int]:
    """``1,2,5-9`` -> {1, 2, 5, 6, 7, 8, 9}; ids are 0..254."""
    ids: set[int] = set()
    for part in filter(None, (p.strip() for p in text.split(","))):
        low, _, high = part.partition("-")
        first, last = int(low), int(high or low)
        if not 0 <= first <= last <= 254:
            raise ValueError(f"{part!r} is not a sensor id or range within 0..254")
        ids.update(range(first, last + 1))
    if not ids:
        raise ValueError("empty list")
    return frozenset(ids)
