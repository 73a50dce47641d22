"""Errors of the analysis commands (export, plot, compare, correction); one line each, with the fix."""

from __future__ import annotations

from bodypad.errors import AnalysisError, CorrectionModelError

__all__ = ["AnalysisError", "CorrectionModelError", "MissingDependencyError", "ReferenceFormatError"]


class ReferenceFormatError(AnalysisError):
    """A reference file (joint CSV or BVH) whose layout does not match the documented one."""


class MissingDependencyError(AnalysisError):
    """An optional package the command needs (matplotlib for plots) is not installed."""
