"""Typed errors of the `evaluation` package.

Every error a user can cause subclasses `ValueError`, so library callers can catch the built-in
and `evaluation.cli` turns each into one line on stderr and exit status 2.
"""

from __future__ import annotations


class EvaluationError(ValueError):
    """An input to an evaluation is invalid: an empty or non-finite trace, a bad grid, a bad option."""


class LimitsError(EvaluationError):
    """A limits file is unreadable or does not follow the schema (names the file and the key)."""
