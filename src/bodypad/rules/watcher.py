"""Hot reload: notice that a profile file changed, reload it, keep the last good version on a bad edit.

No threads and no clock: `ProfileWatcher.check()` looks at the file when called (``stat`` first:
modification time, size, inode; the text is read and hashed only when those changed, and a
reload happens only when the SHA-256 of the text differs from the last one seen). `LiveEngine`
wraps an `Engine` and a watcher for the pipeline: it checks every `check_every_s` of source time,
and on a good change releases everything the old profile held (`Neutral(None)`) before the new
one runs; on a bad change it keeps running the last good profile and reports why, once per edit.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from bodypad.events import InputEvent
from bodypad.rules.engine import Engine
from bodypad.rules.errors import ProfileError, ProfileIssue
from bodypad.rules.frame import FeaturesByName
from bodypad.rules.loader import read_text
from bodypad.rules.model import Profile
from bodypad.rules.validate import profile_from_text


@dataclass(frozen=True)
class Reload:
    """The outcome of a change: `ok` with the new `profile`, or not with the `issues` that made it unusable.

    `message` is one line for the status output; `warnings` are the new profile's warnings.
    """

    ok: bool
    message: str
    profile: Profile | None = None
    issues: tuple[ProfileIssue, ...] = ()
    warnings: tuple[ProfileIssue, ...] = ()


def _signature(path: Path) -> tuple[int, int, int] | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return (st.st_mtime_ns, st.st_size, st.st_ino)


class ProfileWatcher:
    """Watches one profile file. `profile` is always the last good version.

    The first load happens in the constructor and raises `ProfileError` if the file is unusable
    (there is no good version to fall back to yet).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._signature = _signature(self.path)
        text = read_text(self.path)
        self.profile: Profile = profile_from_text(text, str(self.path))
        self._digest = self.profile.digest
        self.last: Reload | None = None
        self._missing_reported = False

    def check(self, *, force: bool = False) -> Reload | None:
        """Look at the file now; a `Reload` when its content changed, else None.

        `force` reads and hashes the file even when its modification time, size and inode look the
        same (for file systems with coarse timestamps).
        """
        signature = _signature(self.path)
        if signature == self._signature and not force:
            return None
        self._signature = signature
        source = str(self.path)
        try:
            text = read_text(self.path)
        except ProfileError as exc:
            if self._missing_reported:
                return None
            self._missing_reported = True
            return self._done(Reload(False, f"{exc}; keeping the last good version of {source}", None, exc.issues))
        self._missing_reported = False
        digest = hashlib.sha256(text.encode("utf-8")).hexdigest()
        if digest == self._digest:
            return None
        self._digest = digest
        try:
            profile = profile_from_text(text, source)
        except ProfileError as exc:
            return self._done(Reload(False, f"{exc}; keeping the last good version of {source}", None,
                                     exc.issues, exc.warnings))
        self.profile = profile
        count = len(profile.rules)
        warned = f", {len(profile.warnings)} warning(s)" if profile.warnings else ""
        return self._done(Reload(True, f"reloaded {source} ({count} rule{'s' if count != 1 else ''}{warned})",
                                 profile, (), profile.warnings))

    def _done(self, result: Reload) -> Reload:
        self.last = result
        return result


class LiveEngine:
    """An `Engine` that follows its profile file: `update` checks for edits every `check_every_s`.

    `on_report(line)` receives one line per reload attempt (success or the reason it was refused);
    `reports` keeps them too. Use `close(t_s)` at shutdown for the final release events.
    """

    def __init__(self, path: str | Path, *, check_every_s: float = 0.5,
                 on_report: Callable[[str], None] | None = None) -> None:
        self.watcher = ProfileWatcher(path)
        self.engine = Engine(self.watcher.profile)
        self.check_every_s = check_every_s
        self.on_report = on_report
        self.reports: list[str] = []
        self._next_check_s: float | None = None

    @property
    def profile(self) -> Profile:
        return self.engine.profile

    def poll(self, t_s: float, *, force: bool = False) -> list[InputEvent]:
        """Check the file now; on a good change switch engines. The release events of the switch."""
        result = self.watcher.check(force=force)
        if result is None:
            return []
        self.reports.append(result.message)
        del self.reports[:-50]
        if self.on_report is not None:
            self.on_report(result.message)
        if not result.ok or result.profile is None:
            return []
        events = self.engine.release_all(t_s, f"profile reloaded: {self.watcher.path}")
        self.engine = Engine(result.profile)
        return events

    def update(self, features: FeaturesByName, t_s: float) -> list[InputEvent]:
        """Check the file when due, then run the engine on this tick."""
        events: list[InputEvent] = []
        due = self._next_check_s is None or t_s >= self._next_check_s
        if self._next_check_s is not None and t_s < self._next_check_s - self.check_every_s:
            due = True  # the source clock went back (a replay looped): start counting again
        if due:
            self._next_check_s = t_s + self.check_every_s
            events += self.poll(t_s)
        updated = self.engine.update(features, t_s)
        return events + updated if events else updated

    def close(self, t_s: float | None = None) -> list[InputEvent]:
        """Release everything (the last events to send)."""
        return self.engine.release_all(t_s, "rules stopped")
