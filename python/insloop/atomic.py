"""Atomic file writes: a reader sees the old file or the whole new one, never
a part (a full disk, a kill, two runs writing the same path).

The data go to a temporary file in the target's folder (same file system, so
``os.replace`` is an atomic rename, POSIX rename(2)), are fsynced, then
replace the target; the folder is fsynced so the rename survives a crash.
"""

from __future__ import annotations

import contextlib
import os
import signal
import tempfile
import threading
from collections.abc import Callable, Iterator
from pathlib import Path

from .errors import InsloopError


def _read_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _read_umask()


class OutputError(InsloopError, OSError):
    """An output could not be written (read-only folder, full disk, …)."""


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. a platform without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def sigint_deferred() -> Iterator[None]:
    """Hold Ctrl-C back until the block ends (main thread only), then raise
    KeyboardInterrupt. A KeyboardInterrupt inside a NetCDF write can leave
    xarray's file lock held and the process hung; a write of a result takes
    well under a second, so it finishes first."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    try:
        old = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    except ValueError:  # pragma: no cover - not the main interpreter
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
    if caught:
        raise KeyboardInterrupt


def describe_os_error(path: Path | str, exc: OSError) -> str:
    """One line for an OSError while writing `path`."""
    import errno

    why = {
        errno.ENOSPC: "no space left on the device",
        errno.EDQUOT: "disk quota exceeded",
        errno.EACCES: "permission denied (read-only folder?)",
        errno.EROFS: "read-only file system",
        errno.EISDIR: "it is a directory",
        errno.ENOTDIR: "a parent path is a file, not a folder",
    }.get(exc.errno or 0, exc.strerror or str(exc))
    return f"{path}: cannot write: {why}"


def write_with(path: str | os.PathLike, writer: Callable[[Path], object]) -> Path:
    """Write `path` atomically: ``writer(tmp)`` writes the temporary file
    (closing it), then it is fsynced and renamed over `path`. On any error
    the temporary file is removed and the target left as it was; OS errors
    become an :class:`OutputError` naming the path."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise OutputError(describe_os_error(path, exc)) from None
    os.close(fd)
    tmp = Path(name)
    try:
        with sigint_deferred():
            writer(tmp)
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
            # mkstemp makes the file 0600; give it the mode open() would.
            os.chmod(tmp, 0o666 & ~_UMASK)
            os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, InsloopError):
            raise
        raise OutputError(describe_os_error(path, exc)) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)
    return path


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write bytes atomically."""
    return write_with(path, lambda tmp: tmp.write_bytes(data))


def write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> Path:
    """Write text atomically."""
    return write_with(path, lambda tmp: tmp.write_text(text, encoding=encoding))


def check_writable(folder: str | os.PathLike) -> Path:
    """Make `folder` (and parents) and prove a file can be created in it, so a
    long run does not find out at the end; OutputError otherwise."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{folder}: is a file; an output folder is expected")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=".insloop-write-test.", dir=folder)
        os.close(fd)
        os.unlink(name)
    except OSError as exc:
        raise OutputError(describe_os_error(folder, exc)) from None
    return folder
