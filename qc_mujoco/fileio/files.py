"""Files written so that nothing is ever damaged: checked targets, atomic writes, SIGTERM.

- :func:`read_input`: the bytes of a file the user gave as input (a road, parameter or
  sweep-spec file), refused unless it is a regular file (a FIFO would block forever, a
  device never ends), and refused before reading when it is larger than a caller's limit.
- :func:`check_file_target`: a path where a file may be written; an existing device,
  FIFO, socket, folder or symbolic link there is refused (a link is never replaced, nor
  written through), as is a parent that is not a folder.
- :func:`atomic_file`: a file written under a hidden temporary name in its folder
  (``.NAME.<pid>-<random>.part``, created with O_EXCL, mode 0666 under the umask),
  flushed to disk and renamed into place only when complete; a failure (a full disk
  included), Ctrl-C or SIGTERM leaves no temporary behind and the old file untouched.
  ``exclusive=True`` never replaces an existing file: the name is taken with a hard link,
  which fails where the name exists.
- :func:`atomic_path`: the same for a library that writes a file by name (pyarrow,
  matplotlib): it is given the temporary's path.
- :func:`terminate_as_interrupt`: while it is active, SIGTERM raises KeyboardInterrupt in
  the main thread, so that the clean-up that Ctrl-C runs (``finally`` blocks, context
  managers) also runs when a job is terminated.

Every problem a user can fix (a full disk, a read-only folder, a bad target) is a
:class:`~qc_mujoco.errors.QcError` naming the path and the reason.
"""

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

__all__ = ["FILE_MODE", "read_input", "input_size", "FOLDER_MODE", "Terminated", "atomic_file", "atomic_path", "check_file_target", "folder_mode",
           "probe_folder", "temp_name", "terminate_as_interrupt"]

FILE_MODE = 0o666  # regular files, before the umask (as open() and shell redirection create them)
FOLDER_MODE = 0o777  # folders, before the umask (as mkdir creates them)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where it arrives (see :func:`terminate_as_interrupt`): a
    KeyboardInterrupt, so that code that cleans up after Ctrl-C cleans up after it too."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def folder_mode() -> int:
    """The mode ``mkdir`` gives a new folder here (0o777 less the umask, 0o755 usually)."""
    return FOLDER_MODE & ~_umask()


def _raise_terminated(signum, frame):
    raise Terminated()


@contextlib.contextmanager
def terminate_as_interrupt():
    """While active, SIGTERM raises :class:`Terminated` (a KeyboardInterrupt) in the main
    thread; the previous handler is restored on exit. Outside the main thread (where
    Python cannot install handlers) it does nothing. Nests."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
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
    if exc.errno == errno.ENOENT:
        return "no such file"
    if exc.errno == errno.EISDIR:
        return "it is a folder, not a file"
    if exc.errno == errno.ENAMETOOLONG:
        return "the file name is too long"
    return exc.strerror or str(exc)


def input_size(path: str | os.PathLike, *, what: str) -> int:
    """The size in bytes of the input file ``path``, checked to be a regular file (links
    are followed): a folder, FIFO, device or socket raises QcError "cannot read WHAT
    'PATH': it is a FIFO; give a regular file", as does a missing or unreadable path."""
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


def read_input(path: str | os.PathLike, *, what: str, max_bytes: int | None = None, size: int = -1) -> bytes:
    """The first ``size`` bytes (all for -1) of the input file ``path``, a regular file
    (see :func:`input_size`); QcError when it cannot be read, or when it is larger than
    ``max_bytes`` (checked from its size before anything is read)."""
    name = os.fspath(path)
    total = input_size(name, what=what)
    if max_bytes is not None and total > max_bytes:
        raise QcError(f"{what} {name!r} is {total / 1e6:.4g} MB, over the {max_bytes / 1e6:.4g} MB that can be "
                      f"read (raise --max-memory, or give a shorter file)")
    try:
        # O_NONBLOCK: should the path become a FIFO between the check and the open, the open
        # does not wait for a writer.
        fd = os.open(name, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
        with os.fdopen(fd, "rb") as f:
            if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                raise QcError(f"cannot read {what} {name!r}: it is not a regular file; give a regular file")
            return f.read(size)
    except OSError as exc:
        raise QcError(f"cannot read {what} {name!r}: {_input_reason(exc)}") from None


def check_file_target(path: str | os.PathLike, *, what: str, create_parent: bool = True) -> Path:
    """``path`` as a Path where a file may be (re)written: nothing there, or a regular
    file (never a link, device, FIFO, socket or folder), in a folder that is created
    (``create_parent``) and probed by creating a file in it. Raises QcError naming
    ``what`` ("recording"), the path and the reason."""
    path = Path(path)
    if not str(path) or path.name in ("", ".", ".."):
        raise QcError(f"cannot write {what} {str(path)!r}: give a file name")
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        mode = None
    except NotADirectoryError:
        raise QcError(f"cannot write {what} {str(path)!r}: {str(_file_above(path))!r} is a file, not a folder") from None
    except OSError as exc:
        raise QcError(f"cannot write {what} {str(path)!r}: {exc.strerror or exc}") from None
    if mode is not None:
        kind = _describe(mode)
        if kind is not None:
            hint = "; give a file name" if kind == "a folder" else "; it is never replaced, give another path"
            raise QcError(f"cannot write {what} {str(path)!r}: it is {kind}{hint}")
    probe_folder(path.parent, what=f"{what} {str(path)!r}", create=create_parent)
    return path


def probe_folder(folder: str | os.PathLike, *, what: str, create: bool = True) -> Path:
    """Make sure files can be created in ``folder`` (creating it when ``create``), by
    creating and removing one: ``os.access`` says yes to root even where nothing can be
    written (/proc, a read-only mount). Raises QcError "cannot write WHAT: why"."""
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
    for parent in path.parents:
        if os.path.lexists(parent) and not parent.is_dir():
            return parent
    return path.parent


def temp_name(name: str, suffix: str = ".part") -> str:
    """A hidden name beside ``name`` unique to this process and call: ``.NAME.<pid>-<hex><suffix>``."""
    return f".{name}.{os.getpid()}-{uuid.uuid4().hex[:8]}{suffix}"


def _reason(exc: OSError) -> str:
    """The one-line reason of a failed write."""
    if exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return "no space left on the device"
    return exc.strerror or str(exc)


def _write_all(fd: int, data) -> None:
    """Write every byte of ``data`` to ``fd`` (os.write may write less than asked)."""
    view = memoryview(data)
    while view:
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
    """The open temporary file of :func:`atomic_file`: ``write(bytes)``, ``path`` (its name)."""

    def __init__(self, fd: int, path: Path):
        self._fd, self.path, self.size, self.final = fd, path, 0, None

    def write(self, data) -> None:
        if data:
            _write_all(self._fd, data)
            self.size += len(data)


@contextlib.contextmanager
def atomic_file(path: str | os.PathLike, *, what: str, exclusive: bool = False, alternatives=None):
    """Write the file ``path`` atomically: yields an object with ``write(bytes)``; on a
    normal exit the data is flushed to disk (fsync) and the file renamed into place, and
    the object's ``final`` is the path written.

    A failure to write (full disk, quota, I/O error) raises QcError "cannot write WHAT
    PATH: why"; any failure, Ctrl-C or SIGTERM (see :func:`terminate_as_interrupt`,
    active for the duration) removes the temporary and leaves ``path`` as it was.
    ``exclusive``: never replace an existing file: the name is taken with a hard link,
    atomic against another writer; where it exists, ``alternatives(k)`` for k = 2, 3, ...
    (up to MAX_ALTERNATIVES) gives the next name to try, and without ``alternatives``
    FileExistsError is raised, leaving everything as it was.
    """
    path = Path(path)
    tmp = path.with_name(temp_name(path.name))
    with terminate_as_interrupt():
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), FILE_MODE)
        except OSError as exc:
            raise QcError(f"cannot write {what} {str(path)!r}: {exc.strerror or exc}") from None
        closed = False
        try:
            try:
                out = _AtomicFile(fd, tmp)
                yield out
                os.fsync(fd)
                closed = True
                os.close(fd)
                out.final = _link_new(tmp, path, alternatives) if exclusive else path
                if not exclusive:
                    os.replace(tmp, path)
            except FileExistsError:
                raise
            except OSError as exc:
                raise QcError(f"cannot write {what} {str(path)!r}: {_reason(exc)}") from None
        finally:
            if not closed:
                with contextlib.suppress(OSError):
                    os.close(fd)
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, what: str):
    """Like :func:`atomic_file` for a writer that takes a file name: yields the path of a
    hidden temporary beside ``path`` (not yet created); once the body has written it, it is
    flushed to disk and renamed to ``path``. A failure to write raises QcError "cannot
    write WHAT PATH: why"; any failure, Ctrl-C or SIGTERM removes the temporary."""
    path = Path(path)
    tmp = path.with_name(temp_name(path.name))
    with terminate_as_interrupt():
        try:
            try:
                yield tmp
                fd = os.open(tmp, os.O_RDONLY)
                try:
                    os.fsync(fd)
                finally:
                    os.close(fd)
                os.replace(tmp, path)
            except OSError as exc:
                raise QcError(f"cannot write {what} {str(path)!r}: {_reason(exc)}") from None
        finally:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
