"""The one error hierarchy. The CLI turns every `BodypadError` into one line and an exit code.

Each message says what was wrong and how to fix it; it must read well on its own line.
"""


class BodypadError(Exception):
    """Base of every error a user can cause (bad URL, bad file, missing device, ...)."""

    exit_code = 2


class UsageError(BodypadError):
    """A command line that cannot work as written."""


class SourceURLError(BodypadError):
    """A source URL with an unknown scheme, a bad option or a bad value; the message restates the grammar."""


class TransportError(BodypadError):
    """A transport that cannot be opened or used (missing port, address in use, unreadable file)."""


class RecordingError(BodypadError):
    """A session file that cannot be written or read."""


class ImportFormatError(BodypadError):
    """A foreign recording (CSV) whose layout does not match the documented one."""


class AnalysisError(BodypadError):
    """An analysis input or a learned model that cannot be used as given (bad file, too little data)."""


class CorrectionModelError(AnalysisError):
    """A correction model file that cannot be read, or does not fit the body it is applied to."""


class EndOfStream(Exception):
    """Raised by a finite source (replay, a timed simulation) when it has delivered everything.

    Not a user error: the pipeline stops cleanly when it sees it.
    """
