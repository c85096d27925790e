"""Atomic output: files and folders appear whole or not at all."""

import os
import stat

import pytest

from profiles.fileio import atomic_dir, atomic_write_text


def test_atomic_dir_replaces_and_cleans(tmp_path):
    dest = tmp_path / "d"
    with atomic_dir(dest) as tmp:
        (tmp / "f").write_text("1")
    with atomic_dir(dest) as tmp:
        (tmp / "g").write_text("2")
    assert sorted(p.name for p in dest.iterdir()) == ["g"]
    with pytest.raises(KeyboardInterrupt):
        with atomic_dir(dest) as tmp:
            (tmp / "h").write_text("3")
            raise KeyboardInterrupt
    assert sorted(p.name for p in dest.iterdir()) == ["g"]
    assert [p.name for p in tmp_path.iterdir()] == ["d"]


def test_atomic_write_text_gives_an_ordinary_file(tmp_path):
    path = tmp_path / "sub" / "a.txt"
    atomic_write_text(path, "x")
    assert path.read_text() == "x"
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask
    assert [p.name for p in path.parent.iterdir()] == ["a.txt"]


def test_remove_stale_temporaries_takes_only_old_temporary_files(tmp_path):
    """What a writer killed mid-write leaves (`atomic_write`'s .NAME.*.tmp) goes once older than
    STALE_SECONDS; a fresh one (a live writer's), other files and folders stay."""
    import os

    from profiles import fileio

    old_tmp, fresh_tmp = tmp_path / ".results.parquet.a1.tmp", tmp_path / ".results.parquet.a2.tmp"
    other, folder = tmp_path / "results.parquet", tmp_path / ".out.b1.tmp"
    for f in (old_tmp, fresh_tmp, other):
        f.write_bytes(b"x")
    folder.mkdir()
    past = os.path.getmtime(old_tmp) - fileio.STALE_SECONDS - 5
    for p in (old_tmp, other, folder):
        os.utime(p, (past, past))
    assert fileio.remove_stale_temporaries(tmp_path) == 1
    assert not old_tmp.exists() and fresh_tmp.exists() and other.exists() and folder.is_dir()
    assert fileio.remove_stale_temporaries(tmp_path / "missing") == 0
