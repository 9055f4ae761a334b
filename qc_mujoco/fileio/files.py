"""Files read and written so that nothing is damaged: inputs only from regular files (a FIFO
would block forever), write targets checked (a link is never replaced nor written through),
atomic writes under a hidden ``.NAME.<pid>-<hex>.part`` renamed into place when complete (a
failure, Ctrl-C or SIGTERM leaves the old file and no temporary), SIGTERM raised as
KeyboardInterrupt. Every problem a user can fix is a QcError naming the path and the reason."""

from __future__ import annotations

import contextlib
import errno
import os
import signal
import stat
import threading
import uuid
from pathlib import Path

from qc_mujoco.errors import QcError

__all__ = ["FILE_MODE", "read_input", "input_size", "FOLDER_MODE", "Terminated", "atomic_file", "atomic_path",
           "check_file_target", "folder_mode", "os_reason", "probe_folder", "raise_terminated",
           "temp_name", "terminate_as_interrupt"]

FILE_MODE = 0o666  # regular files, before the umask (as open() and shell redirection create them)
FOLDER_MODE = 0o777  # folders, before the umask (as mkdir creates them)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where it arrives (see :func:`terminate_as_interrupt`)."""


def folder_mode() -> int:
    """The mode ``mkdir`` gives a new folder here (0o777 less the umask, 0o755 usually)."""
    mask = os.umask(0)
    os.umask(mask)
    return FOLDER_MODE & ~mask


def raise_terminated(signum, frame):
    """A SIGTERM handler: :class:`Terminated` where the signal arrives."""
    raise Terminated()


@contextlib.contextmanager
def terminate_as_interrupt():
    """While active, SIGTERM raises :class:`Terminated` in the main thread (Python installs
    handlers nowhere else); the previous handler is restored after. Nests."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _describe(mode: int) -> str | None:
    """What kind of non-regular file ``mode`` is, or None for a regular file."""
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISLNK, "a symbolic link"), (stat.S_ISFIFO, "a FIFO"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return None if stat.S_ISREG(mode) else "not a regular file"


def _input_reason(exc: OSError) -> str:
    reason = {errno.ENOENT: "no such file", errno.EISDIR: "it is a folder, not a file"}.get(exc.errno)
    return reason or os_reason(exc)


def input_size(path: str | os.PathLike, *, what: str) -> int:
    """The size [bytes] of the regular input file ``path`` (links followed), else QcError
    "cannot read WHAT 'PATH': it is a FIFO; give a regular file" (or why)."""
    name = os.fspath(path)
    if name == "":
        raise QcError(f"the {what} name is empty; give a file")
    try:
        st = os.stat(name)
    except OSError as exc:
        raise QcError(f"cannot read {what} {name!r}: {_input_reason(exc)}") from None
    kind = _describe(st.st_mode)
    if kind is not None:
        raise QcError(f"cannot read {what} {name!r}: it is {kind}; give a regular file")
    return st.st_size


def read_input(path: str | os.PathLike, *, what: str, size: int = -1) -> bytes:
    """The first ``size`` bytes (all for -1) of the regular file ``path``; QcError when it cannot."""
    name = os.fspath(path)
    input_size(name, what=what)
    try:
        # O_NONBLOCK: should the path have become a FIFO since the check, the open does not wait.
        fd = os.open(name, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
        with os.fdopen(fd, "rb") as f:
            if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                raise QcError(f"cannot read {what} {name!r}: it is not a regular file; give a regular file")
            return f.read(size)
    except OSError as exc:
        raise QcError(f"cannot read {what} {name!r}: {_input_reason(exc)}") from None


def check_file_target(path: str | os.PathLike, *, what: str) -> Path:
    """``path`` where a file may be (re)written: nothing there or a regular file, in a folder made
    and probed."""
    path = Path(path)
    if not str(path) or path.name in ("", ".", ".."):
        raise QcError(f"cannot write {what} {str(path)!r}: give a file name")
    try:
        kind = _describe(os.lstat(path).st_mode)
    except FileNotFoundError:
        kind = None
    except NotADirectoryError:
        raise QcError(f"cannot write {what} {str(path)!r}: {str(_file_above(path))!r} is a file, not a folder") from None
    except OSError as exc:
        raise QcError(f"cannot write {what} {str(path)!r}: {exc.strerror or exc}") from None
    if kind is not None:
        hint = "; give a file name" if kind == "a folder" else "; it is never replaced, give another path"
        raise QcError(f"cannot write {what} {str(path)!r}: it is {kind}{hint}")
    probe_folder(path.parent, what=f"{what} {str(path)!r}")
    return path


def probe_folder(folder: str | os.PathLike, *, what: str, create: bool = True) -> Path:
    """``folder`` (made when ``create``), probed by creating a file: ``os.access`` says yes to
    root where nothing can be written (/proc, a read-only mount)."""
    folder = Path(folder)
    try:
        if create:
            folder.mkdir(parents=True, exist_ok=True)
        probe = folder / temp_name("probe", ".probe")
        os.close(os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
        os.unlink(probe)
    except (FileExistsError, NotADirectoryError):
        raise QcError(f"cannot write {what}: {str(_file_above(folder / 'x'))!r} is a file, not a folder") from None
    except OSError as exc:
        raise QcError(f"cannot write {what}: {exc.strerror or exc}") from None
    return folder


def _file_above(path: Path) -> Path:
    """The nearest folder of ``path`` (from its parent up) that exists and is not a folder."""
    return next((p for p in path.parents if os.path.lexists(p) and not p.is_dir()), path.parent)


def temp_name(name: str, suffix: str = ".part") -> str:
    """``.NAME.<pid>-<hex><suffix>``: hidden, unique to this process and call."""
    return f".{name}.{os.getpid()}-{uuid.uuid4().hex[:8]}{suffix}"


def os_reason(exc: OSError) -> str:
    """The one-line reason of a failed write or file operation."""
    if exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return "no space left on the device"
    if exc.errno == errno.ENAMETOOLONG:
        return "the file name is too long"
    return exc.strerror or str(exc)


def _write_all(fd: int, data) -> None:
    view = memoryview(data)
    while view:  # os.write may write less than asked
        view = view[os.write(fd, view):]


MAX_ALTERNATIVES = 10_000


def _link_new(tmp: Path, path: Path, alternatives) -> Path:
    """Give ``tmp`` the first free name of ``path``, ``alternatives(2)``, ...; return it."""
    for k in range(1, MAX_ALTERNATIVES + 1):
        name = path if k == 1 else Path(alternatives(k))
        try:
            os.link(tmp, name)
            return name
        except FileExistsError:
            if alternatives is None:
                raise
    raise FileExistsError(errno.EEXIST, f"{MAX_ALTERNATIVES} names taken", str(path))


class _AtomicFile:
    """The temporary ``path`` of :func:`atomic_file`: ``write(bytes)``; ``final`` the path written."""

    def __init__(self, path: Path):
        self.path, self.final, self._fd = path, None, None

    def write(self, data) -> None:
        if data:
            _write_all(self._fd, data)


@contextlib.contextmanager
def atomic_file(path: str | os.PathLike, *, what: str, exclusive: bool = False, alternatives=None,
                open_fd: bool = True, durable: bool = True):
    """Write ``path`` atomically through the yielded ``write(bytes)`` (``final``: the path
    written); ``exclusive``: never replace an existing file (the name is taken with a hard link;
    where it exists, ``alternatives(k)``, k = 2, 3, ..., names the next to try, else
    FileExistsError); ``open_fd`` False: the body creates the temporary ``.path`` itself. It is
    fsynced (``durable`` False: not, for a file whose reader checks it and can do without it: after
    a power cut it may be empty) and moved into place after the body; any failure removes it, an
    OSError is QcError "cannot write WHAT PATH: why"."""
    path = Path(path)
    out = _AtomicFile(path.with_name(temp_name(path.name)))
    with terminate_as_interrupt():
        try:
            try:
                if open_fd:
                    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
                    out._fd = os.open(out.path, flags, FILE_MODE)
                yield out
                fd = out._fd if open_fd else os.open(out.path, os.O_RDONLY) if durable else None
                out._fd = None  # closed below
                if fd is not None:
                    try:
                        if durable:
                            os.fsync(fd)
                    finally:
                        os.close(fd)
                out.final = _link_new(out.path, path, alternatives) if exclusive else path
                if not exclusive:
                    os.replace(out.path, path)
            except FileExistsError:
                raise
            except OSError as exc:
                raise QcError(f"cannot write {what} {str(path)!r}: {os_reason(exc)}") from None
        finally:
            if out._fd is not None:
                with contextlib.suppress(OSError):
                    os.close(out._fd)
            with contextlib.suppress(FileNotFoundError):
                os.unlink(out.path)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, what: str):
    """:func:`atomic_file` for a writer that takes a file name (pyarrow, matplotlib): yields the
    temporary's path (not yet created), renamed to ``path`` after the body."""
    with atomic_file(path, what=what, open_fd=False) as out:
        yield out.path
