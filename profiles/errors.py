"""Typed errors of the `profiles` package.

Every error a user can cause subclasses `ValueError`, so library callers can catch the built-in
and the command-line tools can turn each into one line on stderr and exit status 2.
"""

from __future__ import annotations

import math
from typing import Any


class ProfileError(ValueError):
    """A profile request or a profile file is invalid (names the parameter or file and range)."""


class InfeasibleProfileError(ProfileError):
    """The requested motion cannot be realised under the given limits."""


def positive_number(name: str, value: Any, unit: str) -> float:
    """`value` as a float if it is finite and > 0, else a ProfileError naming `name` and `unit`."""
    try:
        val = float(value)
    except (TypeError, ValueError):
        raise ProfileError(f"{name}: must be a finite number > 0 {unit}, got {value!r}") from None
    if not math.isfinite(val) or val <= 0:
        raise ProfileError(f"{name}: must be a finite number > 0 {unit}, got {val:g}")
    return val
