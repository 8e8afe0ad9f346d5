"""Atomic writes leave the old file untouched when anything fails."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from virtual_borders.atomic import TEMP_SUFFIX, atomic_write, clean_stale_temps, write_text_atomic


def test_write_then_replace(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "f.txt"
    write_text_atomic(target, "one")
    write_text_atomic(target, "two")
    assert target.read_text() == "two"
    assert [p.name for p in target.parent.iterdir()] == ["f.txt"]


def test_failure_leaves_old_content_and_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "f.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_write(target) as handle:
        handle.write(b"half of the new")
        raise RuntimeError("disk on fire")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["f.txt"]


def test_symlink_is_written_through_and_kept(tmp_path: Path) -> None:
    real = tmp_path / "real" / "f.txt"
    real.parent.mkdir()
    real.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(Path("real") / "f.txt")
    write_text_atomic(link, "new")
    assert link.is_symlink() and real.read_text() == "new"
    dangling = tmp_path / "dangling.txt"
    dangling.symlink_to(tmp_path / "later.txt")
    write_text_atomic(dangling, "made")
    assert dangling.is_symlink() and (tmp_path / "later.txt").read_text() == "made"


def test_mode_is_kept(tmp_path: Path) -> None:
    target = tmp_path / "secret.txt"
    target.write_text("old")
    target.chmod(0o600)
    write_text_atomic(target, "new")
    assert target.stat().st_mode & 0o777 == 0o600
    fresh = tmp_path / "fresh.txt"
    write_text_atomic(fresh, "x")
    umask = os.umask(0)
    os.umask(umask)
    assert fresh.stat().st_mode & 0o777 == 0o666 & ~umask


def test_temporaries_of_dead_processes_are_cleaned(tmp_path: Path) -> None:
    dead_pid = 2**22 + 17  # above the kernel's largest pid_max: no such process
    stale = tmp_path / f".f.txt.{dead_pid}.0123456789abcdef{TEMP_SUFFIX}"
    stale.write_text("left by a killed writer")
    alive = tmp_path / f".f.txt.{os.getpid()}.0123456789abcdef{TEMP_SUFFIX}"
    alive.write_text("still being written")
    other = tmp_path / ".unrelated.tmp"
    other.write_text("not ours")
    write_text_atomic(tmp_path / "f.txt", "ok")
    assert not stale.exists() and alive.exists() and other.exists()
    alive.unlink()
    stale.write_text("again")
    assert clean_stale_temps(tmp_path) == [stale]


def test_directory_is_fsynced(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    synced: list[int] = []
    real_fsync = os.fsync

    def spy(fd: int) -> None:
        synced.append(os.fstat(fd).st_mode)
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", spy)
    write_text_atomic(tmp_path / "f.txt", "x")
    assert [stat.S_ISDIR(m) for m in synced] == [False, True]
