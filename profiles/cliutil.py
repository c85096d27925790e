"""Pieces shared by the three command-line tools (`profiles`, `platoon`, `evaluation`).

They live in `profiles` because the other two packages depend on it (never the reverse).
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import sys
from typing import Any, Callable, Sequence


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit status 2.

    argparse's default prints the whole usage first; a user who mistyped one flag needs the line
    that names it.
    """

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def positive(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {value}")
    return value


def fmt(value: Any, spec: str) -> str:
    """A number for a table: ``n/a`` for None, ``inf`` for an unbounded measure, else `format`."""
    if value is None:
        return "n/a"
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    return format(value, spec)


def console_entry(main: Callable[[Sequence[str] | None], int]) -> Callable[[Sequence[str] | None], int]:
    """Wrap a console-script `main` so that a closed stdout (``... | head``) ends it quietly.

    Python raises BrokenPipeError on the next write, and again when it flushes stdout at exit; the
    second is avoided by pointing stdout at /dev/null. Exit status 141 is the shell's 128 + SIGPIPE.
    """

    @functools.wraps(main)
    def wrapper(argv: Sequence[str] | None = None) -> int:
        try:
            return main(argv)
        except BrokenPipeError:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return 141

    return wrapper
