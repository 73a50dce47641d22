"""Reading a profile file: YAML through the safe loader, with the line of every key and list item.

`yaml.SafeLoader` builds only plain values (mappings, lists, strings, numbers, booleans, null,
dates); a tag such as ``!!python/object`` is refused, so nothing in a profile can become code. The
document is composed to nodes first so that each key's line can be remembered (`LineIndex`) and
repeated keys, which YAML would silently collapse to the last one, can be reported. Aliases are
allowed, but a recursive alias and documents that expand beyond `MAX_NODES` are refused.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from bodypad.rules.errors import ProfileError, ProfileIssue, path_text

#: A profile is a small hand-written file; anything bigger is a mistake (or an attack).
MAX_PROFILE_BYTES = 256 * 1024
#: Nodes visited while indexing, aliases expanded: guards against alias bombs.
MAX_NODES = 100_000

PathParts = tuple[str | int, ...]


@dataclass
class LineIndex:
    """1-based line of each key or list item, by path (``("rules", 2, "when")``)."""

    lines: dict[PathParts, int] = field(default_factory=dict)

    def line(self, path: PathParts) -> int | None:
        """The line of `path`, or of its nearest ancestor that has one."""
        for end in range(len(path), -1, -1):
            found = self.lines.get(path[:end])
            if found is not None:
                return found
        return None


@dataclass
class LoadedDocument:
    """A parsed profile: its plain data, where each part came from, and the name to show in messages."""

    data: Any
    lines: LineIndex
    source: str


def read_text(path: str | Path) -> str:
    """The text of a profile file; `ProfileError` (one line, with the fix) when it cannot be read."""
    source = str(path)
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > MAX_PROFILE_BYTES:
            raise _fail(source, f"expected a profile of at most {MAX_PROFILE_BYTES // 1024} KiB, found "
                                f"{size} bytes: is this the right file?")
        raw = p.read_bytes()
    except FileNotFoundError:
        raise _fail(source, "expected a profile file, found no such file: check the path") from None
    except IsADirectoryError:
        raise _fail(source, "expected a profile file, found a directory: name a .yaml file in it") from None
    except OSError as exc:
        raise _fail(source, f"cannot read the profile ({exc.strerror or exc}): check its permissions") from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise _fail(source, f"expected UTF-8 text, found a byte that is not (offset {exc.start}): "
                            "save the file as UTF-8") from None


def parse_yaml(text: str, source: str) -> LoadedDocument:
    """Parse `text` (YAML, safe loader) into plain data plus a `LineIndex`; `source` names it in messages."""
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        lines = LineIndex()
        issues: list[ProfileIssue] = []
        if node is not None:
            _Indexer(source, lines, issues).visit(node, ())
        if issues:
            raise ProfileError(issues)
        data = loader.construct_document(node) if node is not None else None
    except yaml.constructor.ConstructorError as exc:
        mark = exc.problem_mark or exc.context_mark
        tag = _tag_of(str(exc.problem or ""))
        raise ProfileError([ProfileIssue(source, "", (
            f"expected plain data (mappings, lists, text, numbers, true/false), found the tag {tag}: "
            "remove it (a profile is data only)"), mark.line + 1 if mark is not None else None)]) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        what = " ".join(str(part) for part in (exc.context, exc.problem) if part)
        line = mark.line + 1 if mark is not None else None
        raise ProfileError([ProfileIssue(source, "", f"expected valid YAML, found a syntax error: {what}"
                                                     " (check indentation, colons and quotes)", line)]) from None
    except yaml.YAMLError as exc:
        raise ProfileError([ProfileIssue(source, "", f"expected valid YAML, found an error: {exc}")]) from None
    finally:
        loader.dispose()
    return LoadedDocument(data, lines, source)


def load_document(path: str | Path) -> LoadedDocument:
    """`read_text` then `parse_yaml`."""
    return parse_yaml(read_text(path), str(path))


def _tag_of(problem: str) -> str:
    """``"... for the tag 'tag:yaml.org,2002:python/object'"`` -> ``'!!python/object'``."""
    start = problem.find("'")
    tag = problem[start + 1:problem.rfind("'")] if start >= 0 else problem
    return repr(tag.replace("tag:yaml.org,2002:", "!!")) if tag else "an unknown tag"


def _fail(source: str, message: str) -> ProfileError:
    return ProfileError([ProfileIssue(source, "", message)])


class _Indexer:
    """Walks the composed node tree recording lines, repeated keys and runaway aliases."""

    def __init__(self, source: str, lines: LineIndex, issues: list[ProfileIssue]) -> None:
        self.source = source
        self.lines = lines
        self.issues = issues
        self.visited = 0
        self.stack: set[int] = set()

    def visit(self, node: yaml.Node, path: PathParts) -> None:
        self.visited += 1
        if self.visited > MAX_NODES:
            if self.visited == MAX_NODES + 1:
                self.issues.append(ProfileIssue(self.source, path_text(path), (
                    f"expected at most {MAX_NODES} values, found more (aliases expand too far): write the "
                    "profile out without nested aliases"), node.start_mark.line + 1))
            return
        if id(node) in self.stack:
            self.issues.append(ProfileIssue(self.source, path_text(path), (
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
                    self.issues.append(ProfileIssue(self.source, path_text((*path, key)), (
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
