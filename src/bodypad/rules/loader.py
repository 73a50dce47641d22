"""Reading a profile file: `bodypad.files.yaml` with a profile's size limit, and its problems as `ProfileError`."""

from __future__ import annotations

from pathlib import Path

from bodypad.files import yaml as yaml_file
from bodypad.files.yaml import LoadedDocument, YamlFileError
from bodypad.rules.errors import ProfileError

#: A profile is a small hand-written file; anything bigger is a mistake (or an attack).
MAX_PROFILE_BYTES = 256 * 1024
#: What the messages call the file.
WHAT = "profile"


def read_text(path: str | Path) -> str:
    """The text of a profile file; `ProfileError` (one line, with the fix) when it cannot be read."""
    try:
        return yaml_file.read_text(path, WHAT, max_bytes=MAX_PROFILE_BYTES)
    except YamlFileError as exc:
        raise _profile_error(exc) from None


def parse_yaml(text: str, source: str) -> LoadedDocument:
    """Parse `text` (YAML, safe loader) into plain data plus a `LineIndex`; `source` names it in messages."""
    try:
        return yaml_file.parse_yaml(text, source, WHAT)
    except YamlFileError as exc:
        raise _profile_error(exc) from None


def _profile_error(exc: YamlFileError) -> ProfileError:
    return ProfileError(exc.problems)
