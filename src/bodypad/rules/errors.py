"""Profile problems: one `ProfileIssue` per finding, one `ProfileError` carrying all of a file's errors.

Every issue renders as one line that names the file, the line where known, the path inside the
profile (``rules[2].when.feature``), what was expected and what was found::

    fps.yaml:14: rules[2].do.key: expected a keyboard key name, found 'spce' (did you mean 'space'?)
    fps.yaml:9: warning: rules[0].when.abvoe: unknown key, ignored (did you mean 'above'?)
"""

from __future__ import annotations

from bodypad.errors import BodypadError
from bodypad.files.yaml import ERROR, WARNING, YamlProblem, in_file_order

__all__ = ["ERROR", "WARNING", "ProfileError", "ProfileIssue", "sort_issues"]

#: One finding in one profile file: the YAML loader's finding, with its severity.
ProfileIssue = YamlProblem
#: Issues in file order (by line; issues without a line first), otherwise as found.
sort_issues = in_file_order


class ProfileError(BodypadError):
    """A profile that cannot be used: it does not parse, or it breaks the schema.

    `issues` holds every error found in the file (warnings are in `warnings`). `str()` is the first
    error on one line, with a count of the others and the command that lists them all.
    """

    def __init__(self, issues: list[ProfileIssue] | tuple[ProfileIssue, ...],
                 warnings: list[ProfileIssue] | tuple[ProfileIssue, ...] = ()) -> None:
        if not issues:
            raise ValueError("ProfileError needs at least one issue")
        self.issues: tuple[ProfileIssue, ...] = sort_issues(issues)
        self.warnings: tuple[ProfileIssue, ...] = sort_issues(warnings)
        first = str(self.issues[0])
        more = len(self.issues) - 1
        if more:
            first += (f" (and {more} more error{'s' if more > 1 else ''}: "
                      f"`bodypad validate {self.issues[0].source}` lists them all)")
        super().__init__(first)

    def lines(self) -> list[str]:
        """Every error, then every warning, one line each."""
        return [str(issue) for issue in (*self.issues, *self.warnings)]
