"""Reading a YAML file a person writes: the safe loader, the line of every key and list item, repeated keys.

`yaml.SafeLoader` builds only plain values (mappings, lists, strings, numbers, booleans, null,
dates); a tag such as ``!!python/object`` is refused, so nothing in the file can become code. The
document is composed to nodes first so that each key's line can be remembered (`LineIndex`) and
repeated keys, which YAML would silently collapse to the last one, can be reported. Aliases are
allowed, but a recursive alias and documents that expand beyond `MAX_NODES` are refused.

Profiles (`bodypad.rules.loader`), body configurations (`bodypad.files.body_config`) and scenarios
(`bodypad.sim.scenario`) are read here. Every problem is a `YamlProblem`, one line in the style of
the profile messages: ``body.yaml:4: sensors: expected each key once, found 'sensors' again (first on
line 2): remove one``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from bodypad.errors import BodypadError

#: Files a person writes are small; anything bigger is a mistake (or an attack).
MAX_BYTES = 256 * 1024
#: Nodes visited while indexing, aliases expanded: guards against alias bombs.
MAX_NODES = 100_000

PathParts = tuple[str | int, ...]
_PART = re.compile(r"\[(\d+)\]|\.?([^.\[]+)")


def path_text(parts: PathParts) -> str:
    """``("rules", 2, "when", "feature")`` -> ``"rules[2].when.feature"``."""
    text = ""
    for part in parts:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += f".{part}" if text else str(part)
    return text


def path_parts(text: str) -> PathParts:
    """``"rules[2].when.feature"`` -> ``("rules", 2, "when", "feature")``: the inverse of `path_text`."""
    return tuple(int(m.group(1)) if m.group(1) is not None else m.group(2) for m in _PART.finditer(text))


@dataclass
class LineIndex:
    """1-based line of each key or list item, by path (``("rules", 2, "when")``)."""

    lines: dict[PathParts, int] = field(default_factory=dict)

    def line(self, path: PathParts | str) -> int | None:
        """The line of `path` (parts, or text as `path_text` writes it), or of its nearest ancestor that has one."""
        parts = path_parts(path) if isinstance(path, str) else path
        for end in range(len(parts), -1, -1):
            found = self.lines.get(parts[:end])
            if found is not None:
                return found
        return None


@dataclass
class LoadedDocument:
    """A parsed file: its plain data, where each part came from, and the name to show in messages."""

    data: Any
    lines: LineIndex
    source: str

    def where(self, path: PathParts | str = ()) -> str:
        """``"file:line"`` for `path` (its nearest ancestor's line), or the file alone when no line is known."""
        line = self.lines.line(path)
        return f"{self.source}:{line}" if line is not None else self.source


ERROR = "error"
WARNING = "warning"


@dataclass(frozen=True, slots=True)
class YamlProblem:
    """One finding in one file. `path` is ``""`` for the document as a whole; `line` is 1-based;
    `severity` `ERROR` or `WARNING` (shown as ``warning:``)."""

    source: str
    path: str
    message: str
    line: int | None = None
    severity: str = ERROR

    def __str__(self) -> str:
        where = f"{self.source}:{self.line}" if self.line is not None else self.source
        level = "warning: " if self.severity == WARNING else ""
        inside = f"{self.path}: " if self.path else ""
        return f"{where}: {level}{inside}{self.message}"


def in_file_order(problems: list[YamlProblem] | tuple[YamlProblem, ...]) -> tuple[YamlProblem, ...]:
    """Problems in file order (by line; problems without a line first), otherwise as found."""
    return tuple(sorted(problems, key=lambda problem: -1 if problem.line is None else problem.line))


class YamlFileError(BodypadError):
    """A file that cannot be read or is not plain YAML; `problems` lists every finding, `str()` is the first."""

    def __init__(self, problems: list[YamlProblem]) -> None:
        self.problems = in_file_order(problems)
        super().__init__(str(self.problems[0]))


def read_text(path: str | Path, what: str, *, max_bytes: int = MAX_BYTES, missing_fix: str = "check the path") -> str:
    """The text of the `what` file at `path` ("profile", "scenario"); `YamlFileError` with the fix when unreadable.

    `missing_fix` completes the message for a file that does not exist.
    """
    source = str(path)
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > max_bytes:
            raise _fail(source, f"expected a {what} of at most {max_bytes // 1024} KiB, found {size} bytes: "
                                "is this the right file?")
        raw = p.read_bytes()
    except FileNotFoundError:
        raise _fail(source, f"expected a {what} file, found no such file: {missing_fix}") from None
    except IsADirectoryError:
        raise _fail(source, f"expected a {what} file, found a directory: name a .yaml file in it") from None
    except OSError as exc:
        raise _fail(source, f"cannot read the {what} ({exc.strerror or exc}): check its permissions") from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise _fail(source, f"expected UTF-8 text, found a byte that is not (offset {exc.start}): "
                            "save the file as UTF-8") from None


def parse_yaml(text: str, source: str, what: str) -> LoadedDocument:
    """Parse `text` (YAML, safe loader) into plain data plus a `LineIndex`; `source` names the `what` in messages."""
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        lines = LineIndex()
        problems: list[YamlProblem] = []
        if node is not None:
            _Indexer(source, what, lines, problems).visit(node, ())
        if problems:
            raise YamlFileError(problems)
        data = loader.construct_document(node) if node is not None else None
    except yaml.constructor.ConstructorError as exc:
        mark = exc.problem_mark or exc.context_mark
        tag = _tag_of(str(exc.problem or ""))
        raise YamlFileError([YamlProblem(source, "", (
            f"expected plain data (mappings, lists, text, numbers, true/false), found the tag {tag}: "
            f"remove it (a {what} is data only)"), mark.line + 1 if mark is not None else None)]) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        said = " ".join(str(part) for part in (exc.context, exc.problem) if part)
        line = mark.line + 1 if mark is not None else None
        raise YamlFileError([YamlProblem(source, "", f"expected valid YAML, found a syntax error: {said}"
                                                     " (check indentation, colons and quotes)", line)]) from None
    except yaml.YAMLError as exc:
        raise YamlFileError([YamlProblem(source, "", f"expected valid YAML, found an error: {exc}")]) from None
    finally:
        loader.dispose()
    return LoadedDocument(data, lines, source)


def load_document(path: str | Path, what: str, **read: Any) -> LoadedDocument:
    """`read_text` then `parse_yaml`; `read` passes `max_bytes` or `missing_fix` on."""
    return parse_yaml(read_text(path, what, **read), str(path), what)


def _tag_of(problem: str) -> str:
    """``"... for the tag 'tag:yaml.org,2002:python/object'"`` -> ``'!!python/object'``."""
    start = problem.find("'")
    tag = problem[start + 1:problem.rfind("'")] if start >= 0 else problem
    return repr(tag.replace("tag:yaml.org,2002:", "!!")) if tag else "an unknown tag"


def _fail(source: str, message: str) -> YamlFileError:
    return YamlFileError([YamlProblem(source, "", message)])


class _Indexer:
    """Walks the composed node tree recording lines, repeated keys and runaway aliases."""

    def __init__(self, source: str, what: str, lines: LineIndex, problems: list[YamlProblem]) -> None:
        self.source = source
        self.what = what
        self.lines = lines
        self.problems = problems
        self.visited = 0
        self.stack: set[int] = set()

    def visit(self, node: yaml.Node, path: PathParts) -> None:
        self.visited += 1
        if self.visited > MAX_NODES:
            if self.visited == MAX_NODES + 1:
                self.problems.append(YamlProblem(self.source, path_text(path), (
                    f"expected at most {MAX_NODES} values, found more (aliases expand too far): write the "
                    f"{self.what} out without nested aliases"), node.start_mark.line + 1))
            return
        if id(node) in self.stack:
            self.problems.append(YamlProblem(self.source, path_text(path), (
                "expected plain nested values, found an alias that contains itself: remove the recursive alias"),
                node.start_mark.line + 1))
            return
        self.lines.lines.setdefault(path, node.start_mark.line + 1)
        if isinstance(node, yaml.MappingNode):
            self.stack.add(id(node))
            seen: dict[str, int] = {}
            for key_node, value_node in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    merged = value_node.value if isinstance(value_node, yaml.SequenceNode) else [value_node]
                    for item in merged:
                        if isinstance(item, yaml.MappingNode):
                            self.visit(item, path)
                    continue
                key = key_node.value if isinstance(key_node, yaml.ScalarNode) else f"<{key_node.id}>"
                line = key_node.start_mark.line + 1
                if key in seen:
                    self.problems.append(YamlProblem(self.source, path_text((*path, key)), (
                        f"expected each key once, found {key!r} again (first on line {seen[key]}): remove one"),
                        line))
                    continue
                seen[key] = line
                self.lines.lines[(*path, key)] = line
                self.visit(value_node, (*path, key))
            self.stack.discard(id(node))
        elif isinstance(node, yaml.SequenceNode):
            self.stack.add(id(node))
            for index, item in enumerate(node.value):
                self.lines.lines.setdefault((*path, index), item.start_mark.line + 1)
                self.visit(item, (*path, index))
            self.stack.discard(id(node))
