"""Typed errors of the `profiles` package.

Every error a user can cause subclasses `ValueError`, so library callers can catch the built-in
and the command-line tools can turn each into one line on stderr and exit status 2.
"""

from __future__ import annotations


class ProfileError(ValueError):
    """A profile request or a profile file is invalid (names the parameter or file and range)."""


class InfeasibleProfileError(ProfileError):
    """The requested motion cannot be realised under the given limits."""
