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
