"""Atomic output: a file or a whole folder appears complete, or not at all.

Used by every command that writes (`profiles`, `platoon`, `evaluation`): a reader never sees a
half-written file, and an interrupted run (an error, Ctrl-C) leaves the previous output, if any,
untouched and nothing half-made behind.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path
from typing import BinaryIO, Callable, Iterator


def atomic_write(path: str | os.PathLike, write: Callable[[BinaryIO], None]) -> None:
    """Call write(file) on a temporary binary file beside path, then rename it to path."""
    path = Path(path)
    fd, tmp = _temp(path, tempfile.mkstemp, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private; the result is an ordinary file
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write text (UTF-8) to path via a temporary file in the same folder and a rename."""
    atomic_write(path, lambda fh: fh.write(text.encode("utf-8")))


@contextlib.contextmanager
def atomic_dir(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a fresh temporary folder beside `path`; on success it replaces `path` by renames.

    Raises `NotADirectoryError` (an `OSError`) if `path` exists and is not a folder. If the body
    raises, the temporary folder is removed and `path` keeps its previous content.
    """
    dest = Path(path)
    if dest.exists() and not dest.is_dir():
        raise NotADirectoryError(f"{dest}: exists and is not a folder")
    tmp = Path(_temp(dest, tempfile.mkdtemp, suffix=".tmp"))
    old = None
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_umask())
        if dest.exists():
            old = Path(tempfile.mkdtemp(dir=dest.parent, prefix=f".{dest.name}.", suffix=".old"))
            os.rmdir(old)
            os.replace(dest, old)
        os.replace(tmp, dest)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        if old is not None and not dest.exists():
            os.replace(old, dest)
            old = None
        raise
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


#: Age [s] after which a temporary file beside an output belongs to a writer killed between
#: creating and renaming it (a write takes milliseconds to seconds; a live writer's file is never
#: this old).
STALE_SECONDS = 600.0


def remove_stale_temporaries(folder: str | os.PathLike, pattern: str = ".*.tmp",
                             older_than: float = STALE_SECONDS) -> int:
    """Remove the files of `folder` matching the glob `pattern` (default: the temporary files of
    `atomic_write`) last modified more than `older_than` seconds ago: what writers killed
    mid-write (SIGKILL, a power cut) left behind. Best effort: another process may remove them
    at the same time, and a file that cannot be removed stays. Returns how many were removed."""
    import time

    now = time.time()
    removed = 0
    for tmp in Path(folder).glob(pattern):
        try:
            if tmp.is_file() and now - tmp.stat().st_mtime > older_than:
                tmp.unlink()
                removed += 1
        except OSError:
            pass
    return removed


def read_text_file(path: str | os.PathLike, max_bytes: int, what: str = "file") -> str:
    """The UTF-8 text of a file (a leading BOM dropped), or `ProfileError` naming the file.

    Refused before reading: a missing file, a folder, a file larger than `max_bytes` (the budget of
    that kind of file, named in the message). Refused after: bytes that are not UTF-8 (the first
    bad byte and its offset are named), and an empty file.
    """
    from .errors import ProfileError

    if not isinstance(path, (str, os.PathLike)):
        raise ProfileError(f"{what}: must be a file path, got {type(path).__name__}")
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise ProfileError(f"{p}: no such file") from None
    except OSError as exc:
        raise ProfileError(f"{p}: cannot read ({exc.strerror or exc})") from None
    if p.is_dir():
        raise ProfileError(f"{p}: is a folder, expected a {what}")
    if not p.is_file():
        raise ProfileError(f"{p}: not a regular file, expected a {what}")
    if st.st_size > max_bytes:
        raise ProfileError(f"{p}: {st.st_size:,} bytes, over the {max_bytes:,}-byte budget of a {what}; "
                           "split or shorten it")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise ProfileError(f"{p}: cannot read ({exc.strerror or exc})") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ProfileError(f"{p}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})") from None
    if "\x00" in text:
        raise ProfileError(f"{p}: not text (NUL byte at offset {text.index(chr(0))})")
    if not text.strip():
        raise ProfileError(f"{p}: empty file (expected a {what})")
    return text


def _temp(dest: Path, make, suffix: str):
    """A temporary file or folder beside dest; an error names dest, not the temporary name."""
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        return make(dir=dest.parent, prefix=f".{dest.name}.", suffix=suffix)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(dest)) from None


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


__all__ = ["atomic_write", "atomic_write_text", "atomic_dir", "read_text_file"]
