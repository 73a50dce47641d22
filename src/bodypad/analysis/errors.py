"""Errors of the analysis commands (export, plot, compare, correction); one line each, with the fix."""

from __future__ import annotations

from bodypad.errors import BodypadError


class AnalysisError(BodypadError):
    """An analysis input that cannot be used as given (bad file, too little data, missing stage)."""


class ReferenceFormatError(AnalysisError):
    """A reference file (joint CSV or BVH) whose layout does not match the documented one."""


class CorrectionModelError(AnalysisError):
    """A correction model file that cannot be read, or does not fit the body it is applied to."""


class MissingDependencyError(AnalysisError):
    """An optional package the command needs (matplotlib for plots) is not installed."""
