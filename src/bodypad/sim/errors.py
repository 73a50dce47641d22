"""Errors a user can cause with simulator inputs: a bad scenario file, an unreadable motion file."""

from __future__ import annotations

from bodypad.errors import BodypadError


class ScenarioError(BodypadError):
    """A scenario (YAML) that cannot be used; the message names the file and the path inside it."""


class MotionFileError(BodypadError):
    """A motion capture file (BVH) that cannot be read or retargeted; the message names the file and line."""
