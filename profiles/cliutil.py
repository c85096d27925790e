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


def integer(low: int = 1, high: int | None = None) -> Callable[[str], int]:
    """An argparse type: an integer in [low, high]."""
    rng = f">= {low}" + (f" and <= {high}" if high is not None else "")

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer {rng}, got {text!r}") from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"must be an integer {rng}, got {value}")
        return value

    parse.__name__ = "integer"
    return parse


#: argparse type of the common case.
positive_int = integer(1)


def console_entry(main: Callable[[Sequence[str] | None], int]) -> Callable[[Sequence[str] | None], int]:
    """Wrap a console-script `main` so that a closed stdout (``... | head``) ends it quietly, exit 0.

    Python raises BrokenPipeError on the next write, and again when it flushes stdout at exit; the
    second is avoided by pointing stdout at /dev/null. The reader asked for no more output: that
    is not an error of the command, so the status is 0 (commands' own OSError handlers re-raise
    BrokenPipeError to reach this one: `reraise_broken_pipe`).
    """

    @functools.wraps(main)
    def wrapper(argv: Sequence[str] | None = None) -> int:
        try:
            return main(argv)
        except BrokenPipeError:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return 0

    return wrapper


def add_version(parser: argparse.ArgumentParser) -> None:
    """``--version``: the toolkit's version (`profiles.__version__`, one source for all three commands)."""
    from ._version import __version__

    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}",
                        help="print the version and exit")


def add_verbosity(parser: argparse.ArgumentParser) -> None:
    """``--quiet`` and ``--verbose``, the same two flags on every command (`Reporter` reads them)."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("-q", "--quiet", action="store_true",
                       help="nothing on stderr but errors (no progress, no notes)")
    group.add_argument("-v", "--verbose", action="store_true",
                       help="progress on stderr even when it is not a terminal, and the details of each step")


class Reporter:
    """What a command tells its user on stderr besides errors; stdout holds only its result.

    Three kinds of message, after one rule for every command:

    ``progress``
        Where a long run stands ("[3/10] simulating fig09"). Shown when stderr is a terminal,
        as git does, or with ``--verbose``; never with ``--quiet``: a log or a test capturing
        stderr is not filled with it.
    ``note``
        What the user should know about the result: a file written, a limit that binds. Shown
        unless ``--quiet``.
    ``detail``
        Solver statistics, timings: ``--verbose`` only.
    """

    def __init__(self, prog: str, quiet: bool = False, verbose: bool = False, stream: Any = None):
        self.prog = prog
        self.quiet = bool(quiet)
        self.verbose = bool(verbose) and not self.quiet
        self.stream = sys.stderr if stream is None else stream
        tty = getattr(self.stream, "isatty", None)
        self.show_progress = self.verbose or (not self.quiet and bool(tty and tty()))

    @classmethod
    def from_args(cls, prog: str, args: argparse.Namespace) -> "Reporter":
        return cls(prog, getattr(args, "quiet", False), getattr(args, "verbose", False))

    def _say(self, msg: str) -> None:
        self.stream.write(f"{self.prog}: {msg}\n")
        self.stream.flush()

    def progress(self, msg: str) -> None:
        if self.show_progress:
            self._say(msg)

    def note(self, msg: str) -> None:
        if not self.quiet:
            self._say(msg)

    def detail(self, msg: str) -> None:
        if self.verbose:
            self._say(msg)


def in_range(rng: "Any", none: str | None = None) -> Callable[[str], float | None]:
    """An argparse type: a number in the `profiles.ranges.Range` `rng` (the library's own message).

    With ``none="none"`` the word parses as None. An error reads
    ``argument --vmax: must be a finite number in (0, 1000] m/s, got '1e308'``, the same text as
    the library function's after the parameter name.
    """
    alt = f" (or {none})" if none else ""

    def parse(text: str) -> float | None:
        if none is not None and text.strip().lower() == none:
            return None
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not rng.contains(value):
            raise argparse.ArgumentTypeError(f"must be a finite number in {rng.text()}{alt}, got {text!r}")
        return value

    parse.__name__ = "number"
    return parse


def ranged(name: str, none: str | None = None) -> Callable[[str], float | None]:
    """`in_range` of the library parameter `name` (`profiles.ranges.RANGES`)."""
    from .ranges import RANGES

    return in_range(RANGES[name], none)


def budget(name: str) -> Callable[[str], int]:
    """An argparse type: an integer within the budget `name` of `profiles.ranges.BUDGETS` (says why)."""
    from .ranges import BUDGETS

    low, high, why = BUDGETS[name]
    return bounded_integer(low, high, why)


def bounded_integer(low: int, high: int, why: str) -> Callable[[str], int]:
    """`integer(low, high)` whose message over `high` says `why` the budget exists."""
    base = integer(low, high)

    def parse(text: str) -> int:
        try:
            return base(text)
        except argparse.ArgumentTypeError as exc:
            try:
                over = int(text) > high
            except ValueError:
                over = False
            raise argparse.ArgumentTypeError(f"{exc} ({why})" if over else str(exc)) from None

    parse.__name__ = "integer"
    return parse
