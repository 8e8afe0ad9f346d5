"""Atomic file writes: a reader sees the old file or the new one, never half of one.

How a write goes (:func:`atomic_write`):

* **Symlinks are written through**: when ``path`` is a symbolic link (to a file, or dangling),
  the link's final target is replaced and the link itself is kept, as ``cp`` or an editor would
  do; the temporary file lives beside the target so the rename stays atomic.
* **The mode is kept**: a file that exists keeps its permission bits (a 0600 file stays
  0600); a new file gets ``0o666`` minus the process umask, as ``open()`` would give it.
* **Durable**: the data is fsynced before the rename and the directory after it, so a power
  loss leaves the old file or the new one.
* **Temporary names** are ``.<name>.<pid>.<random>.vbtmp`` (``<name>`` cut to 100 characters)
  beside the target. Any failure removes the temporary file; a killed process cannot, so every
  write first removes the temporary files of the same target left by processes that no longer
  run (or older than :data:`STALE_TEMP_AGE_S`), and :func:`clean_stale_temps` does it for a
  whole folder.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import time
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

__all__ = [
    "STALE_TEMP_AGE_S",
    "TEMP_SUFFIX",
    "atomic_write",
    "clean_stale_temps",
    "resolve_target",
    "write_bytes_atomic",
    "write_text_atomic",
]

#: Suffix of every temporary file this module makes.
TEMP_SUFFIX = ".vbtmp"
#: A temporary file this old is removed even when its process id is alive (pid reuse), seconds.
STALE_TEMP_AGE_S = 3600.0
_NAME_CHARS = 100
_TEMP_RE = re.compile(r"^\.(?P<name>.*)\.(?P<pid>\d+)\.[0-9a-f]{16}" + re.escape(TEMP_SUFFIX) + "$")


def resolve_target(path: Path | str) -> Path:
    """The file a write to ``path`` replaces: ``path`` itself, or the final target of the
    symlink chain it names (relative links resolved against their own folder)."""
    target = Path(path)
    for _ in range(40):  # the kernel's own limit on nested links
        if not target.is_symlink():
            return target
        link = target.readlink()
        target = link if link.is_absolute() else target.parent / link
    raise OSError(f"too many levels of symbolic links: {path}")


def _umask() -> int:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    return 0o022


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _is_stale(entry: Path, now_s: float) -> bool:
    match = _TEMP_RE.match(entry.name)
    if match is None:
        return False
    try:
        age_s = now_s - entry.lstat().st_mtime
    except FileNotFoundError:
        return False
    pid = int(match["pid"])
    return age_s > STALE_TEMP_AGE_S or (pid != os.getpid() and not _pid_alive(pid))


def clean_stale_temps(directory: Path | str, *, name: str | None = None) -> list[Path]:
    """Remove the temporary files of :func:`atomic_write` in ``directory`` whose process no
    longer runs (or that are older than :data:`STALE_TEMP_AGE_S`); with ``name`` only those
    for that target name. Returns the paths removed."""
    folder = Path(directory)
    prefix = f".{name[:_NAME_CHARS]}." if name is not None else "."
    removed: list[Path] = []
    now_s = time.time()
    try:
        entries = [e for e in folder.iterdir() if e.name.startswith(prefix)]
    except OSError:
        return removed
    for entry in entries:
        if entry.name.endswith(TEMP_SUFFIX) and _is_stale(entry, now_s):
            with contextlib.suppress(FileNotFoundError):
                entry.unlink()
                removed.append(entry)
    return removed


def _fsync_dir(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return  # a platform or file system without directory handles
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _mode_for(target: Path) -> int:
    try:
        return target.stat().st_mode & 0o7777
    except FileNotFoundError:
        return 0o666 & ~_umask()


@contextlib.contextmanager
def atomic_write(path: Path | str) -> Iterator[BinaryIO]:
    """Open a temporary file beside ``path``'s target; rename it over the target on success.

    See the module docstring for symlinks, modes, fsync and temporary names. On any exception
    the temporary file is removed and ``path`` is left untouched.
    """
    target = resolve_target(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    clean_stale_temps(target.parent, name=target.name)
    tmp = target.parent / (
        f".{target.name[:_NAME_CHARS]}.{os.getpid()}.{secrets.token_hex(8)}{TEMP_SUFFIX}"
    )
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    try:
        with os.fdopen(fd, "wb") as handle:
            yield handle
            handle.flush()
            os.fchmod(handle.fileno(), _mode_for(target))
            os.fsync(handle.fileno())
        tmp.replace(target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    _fsync_dir(target.parent)


def write_bytes_atomic(path: Path | str, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_write(path) as handle:
        handle.write(data)


def write_text_atomic(path: Path | str, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    write_bytes_atomic(path, text.encode("utf-8"))
