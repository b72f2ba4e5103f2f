"""Paths in and out: names checked at the door, and atomic, safe output.

Every public reader and writer takes a path as str, bytes or os.PathLike
through :func:`checked_path` (a NUL byte is a ValueError naming the
argument; a name that is not UTF-8 works, as surrogate escapes), and every
reader checks its file with :func:`checked_input` (missing, a directory, a
FIFO or device: said so).  Every file the package writes goes through
:func:`atomic_output`:

* the data go to a temporary file with a short, unique name in the
  destination's directory, flushed to disk and then renamed over the
  destination (:func:`os.replace`), so a reader sees the old file or the new
  one, never half of one, and any name the file system allows works;
* a failed or interrupted write (an exception, Ctrl-C, SIGTERM under the
  command line) removes the temporary and leaves the destination as it was;
  a process killed outright may leave a temporary behind, which nothing
  ever reuses or trips over;
* a symbolic link is written through (the file it points to is replaced,
  the link kept); a directory, FIFO, device or socket is refused;
* the input (``source=``) is never overwritten, by any name.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

from geoml_math._typing import PathArg

__all__ = [
    "atomic_output",
    "check_not_source",
    "checked_input",
    "checked_path",
    "file_kind",
    "named_os_error",
    "os_reason",
    "output_target",
]


def checked_path(path: PathArg, name: str = "path") -> Path:
    """``path`` as a :class:`pathlib.Path`, refused early if no file can have it.

    Parameters
    ----------
    path : str, bytes or os.PathLike
        A file name.  Bytes are decoded as the operating system decodes file
        names (:func:`os.fsdecode`): bytes that are not UTF-8 become
        surrogate escapes, which encode back to the same bytes, so any name
        the file system holds can be given and is opened as itself.
    name : str
        The argument's name, for the messages.

    Returns
    -------
    path : pathlib.Path

    Raises
    ------
    TypeError
        If ``path`` is not a str, bytes or os.PathLike.
    ValueError
        If ``path`` is empty or holds a NUL byte (no file name can).

    Examples
    --------
    >>> checked_path(b"pit/gruvomr\\xe5de.stl").name
    'gruvomr\\udce5de.stl'
    >>> checked_path("shell\\x00.stl", "output")
    Traceback (most recent call last):
    ...
    ValueError: output holds a NUL byte, which no file name can: 'shell\\x00.stl'
    """
    try:
        text = os.fsdecode(path)
    except TypeError:
        raise TypeError(
            f"{name} must be a file path (str, bytes or os.PathLike), "
            f"got {type(path).__name__}"
        ) from None
    if "\0" in text:
        raise ValueError(f"{name} holds a NUL byte, which no file name can: {text!r}")
    if not text:
        raise ValueError(f"{name} is empty; give a file path")
    return Path(text)


def checked_input(path: PathArg, name: str = "path") -> Path:
    """``path`` as a :class:`pathlib.Path` naming an existing regular file.

    Parameters
    ----------
    path : str, bytes or os.PathLike
        The file to read (see :func:`checked_path`).
    name : str
        The argument's name, for the messages.

    Returns
    -------
    path : pathlib.Path
        As given, not resolved: a symbolic link to a file is read through.

    Raises
    ------
    FileNotFoundError
        If there is no such file (a dangling symbolic link included).
    ValueError
        If ``path`` holds a NUL byte, or is a directory, FIFO, device or
        other file that is not a regular file, a symbolic link loop
        included; the message says which.
    OSError
        If it cannot be examined (e.g. PermissionError on its directory),
        naming the path.
    """
    path = checked_path(path, name)
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such file") from None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise ValueError(f"{path}: is a symbolic link loop") from None
        raise named_os_error(exc, f"{path}: cannot be read ({os_reason(exc)})") from exc
    if not stat.S_ISREG(mode):
        raise ValueError(f"{path}: is {file_kind(mode)}, not a file to read")
    return path


def file_kind(mode: int) -> str:
    """What a :func:`os.stat` ``st_mode`` is, as a phrase ("a directory", ...)."""
    kinds = (
        (stat.S_ISREG, "a regular file"),
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    )
    return next((phrase for test, phrase in kinds if test(mode)), "a special file")


def os_reason(exc: OSError) -> str:
    """The operating system's words for ``exc`` ("No space left on device")."""
    return exc.strerror or str(exc) or type(exc).__name__


def named_os_error(exc: OSError, message: str) -> OSError:
    """An OSError of ``exc``'s kind (same errno) whose text is ``message``."""
    cls = type(OSError(exc.errno, "")) if exc.errno is not None else type(exc)
    try:
        error = cls(message)
    except TypeError:  # a subclass with its own signature: keep the base kind
        error = OSError(message)
    error.errno = exc.errno
    return error


def output_target(path: PathArg) -> Path:
    """The file a write to ``path`` replaces: ``path``, or what its link names.

    A symbolic link (or a chain of them) is followed to its end, so the link
    is kept and the file it points to is replaced; a dangling link's target
    is created, as :func:`open` would create it.

    Parameters
    ----------
    path : str, bytes or os.PathLike
        The destination.

    Returns
    -------
    target : pathlib.Path
        ``path`` itself unless it is a symbolic link, else the absolute path
        the link leads to.  It is a regular file or does not exist yet.

    Raises
    ------
    ValueError
        If ``path`` (or what it links to) exists and is not a regular file
        (a directory, FIFO, character or block device such as ``/dev/null``,
        socket), or is a symbolic link loop; the message names the path and
        what it is.
    """
    path = checked_path(path, "path")
    target = path
    if os.path.islink(path):
        target = Path(os.path.realpath(path))
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        return target
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise ValueError(
                f"{path}: is a symbolic link loop (it never reaches a file)"
            ) from None
        raise named_os_error(
            exc, f"{path}: cannot be examined ({os_reason(exc)})"
        ) from exc
    if not stat.S_ISREG(mode):
        via = f" (a symbolic link to {target})" if target != path else ""
        raise ValueError(
            f"{path}{via}: is {file_kind(mode)}, not a regular file; refusing "
            "to write to it (give the path of a file)"
        )
    return target


def check_not_source(path: PathArg, source: PathArg | None) -> None:
    """Refuse to write ``path`` when it is the file ``source`` was read from.

    The same file is the same path after resolving symbolic links and ``.``
    or ``..``, or, when both exist, the same inode (a hard link to the
    input, or a symbolic link to it by any route).

    Parameters
    ----------
    path : str, bytes or os.PathLike
        The destination.
    source : str, bytes or os.PathLike or None
        The input; None checks nothing.

    Raises
    ------
    ValueError
        If they are the same file, or either path holds a NUL byte.
    """
    if source is None:
        return
    out, src = checked_path(path, "path"), checked_path(source, "source")
    same = os.path.realpath(out) == os.path.realpath(src)
    if not same:
        try:
            same = os.path.samefile(out, src)
        except OSError:  # either missing: not the same file
            same = False
    if same:
        other = "" if out == src else f" {src} by another name"
        raise ValueError(
            f"{out}: is the input file{other}; refusing to overwrite the input, "
            "write to another path"
        )


def _new_file_mode(target: Path) -> int:
    """The permissions a plain open() would give: those of the file it
    replaces, else those the umask leaves."""
    try:
        return target.stat().st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def _flush_to_disk(tmp: Path) -> None:
    """fsync ``tmp``: a late write error (a full disk seen only when the data
    reach it) is raised here, before the file replaces anything."""
    fd = os.open(tmp, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """SIGINT and SIGTERM held back while the block runs.

    A Ctrl-C landing after mkstemp made the temporary but before its name
    was bound would leave it behind (the cleanup knows no name).  Python's
    handlers run in the main thread whichever thread the signal reached (a
    BLAS thread may take it: blocking it in the main thread alone, as
    pthread_sigmask does, is not enough), so for the block they are
    replaced by one that records the signal; the handlers are put back
    after, and what arrived is raised again then, once the name is bound.
    """
    import signal

    if threading.current_thread() is not threading.main_thread():
        yield  # handlers can only be changed from the main thread
        return
    arrived: list[int] = []
    saved = {}
    for sig in (signal.SIGINT, getattr(signal, "SIGTERM", None)):
        if sig is None or signal.getsignal(sig) is None:
            continue  # a handler installed outside Python: left alone
        saved[sig] = signal.signal(sig, lambda signum, _frame: arrived.append(signum))
    try:
        yield
    finally:
        for sig, handler in saved.items():
            signal.signal(sig, handler)
        for sig in dict.fromkeys(arrived):
            signal.raise_signal(sig)


@contextlib.contextmanager
def atomic_output(path: PathArg, *, source: PathArg | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it over ``path`` on success.

    Every file the package writes (meshes, DXF, pictures) goes through here.

    Parameters
    ----------
    path : str, bytes or os.PathLike
        The destination.  A symbolic link is written through: the file it
        points to is replaced (in that file's directory) and the link is
        kept; a dangling link's target is created.  Any name the file system
        allows works (up to 255 bytes): the temporary's name is short.
    source : str, bytes or os.PathLike, optional
        The file the data was read from, which must not be overwritten, by
        any name (a symbolic or hard link to it included).

    Yields
    ------
    tmp : pathlib.Path
        Write here: a new, empty file with a unique name
        (``.<first 40 characters of the name>.<random>.part``) in the
        destination's directory, with the permissions the destination has
        (else those :func:`open` would give).  If the block raises, it is
        removed and the destination is untouched.  If not, it is flushed to
        disk and renamed to the destination (:func:`os.replace`, atomic), so
        a reader sees the old file or the new one, never half of one.

    Raises
    ------
    ValueError
        If ``path`` is the input (``source``), exists and is not a regular
        file (a directory, FIFO, device such as ``/dev/null``, socket), is a
        symbolic link loop, or ``path`` or ``source`` holds a NUL byte.
    FileNotFoundError
        If the destination's directory does not exist.
    OSError
        If the write fails (permission denied, disk full, ...): the message
        names ``path`` and the reason, the errno and kind (PermissionError,
        ...) are the operating system's, the temporary is removed and the
        destination is left as it was.

    Notes
    -----
    Ctrl-C (KeyboardInterrupt) or any exception in the block removes the
    temporary; so does SIGTERM under the ``geoml-math`` command, which turns
    it into an exception.  A process killed outright (SIGKILL, power loss)
    may leave its temporary behind; it is never reused or opened again, so a
    later write is not disturbed, and it may be deleted.

    The destination is replaced, not written into: a hard link to the old
    file elsewhere keeps the old data, and the new file has the old one's
    permission bits but the writer's owner and group.  The destination's
    directory must let the writer create files in it.  The checks (link,
    kind of file, input) are made when the block starts.
    """
    path = checked_path(path, "path")
    check_not_source(path, source)
    target = output_target(path)
    directory = target.parent
    if not directory.is_dir():
        raise FileNotFoundError(f"{path}: the directory {directory} does not exist")
    mode = _new_file_mode(target)
    tmp = None
    try:
        with _signals_deferred():  # no Ctrl-C between the file and its name
            fd, name = tempfile.mkstemp(
                prefix=f".{target.name[:40]}.", suffix=".part", dir=directory
            )
            tmp = Path(name)
            os.close(fd)
        os.chmod(tmp, mode)
        yield tmp
        _flush_to_disk(tmp)
        os.replace(tmp, target)
        tmp = None
    except OSError as exc:
        if exc.errno is None:  # not the operating system's: as it is
            raise
        raise _write_error(path, target, tmp, exc) from exc
    finally:
        if tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)


def _write_error(path: Path, target: Path, tmp, exc: OSError) -> OSError:
    """The OSError a failed write raises: the path, the reason, what is left."""
    left = "the file there is unchanged" if target.exists() else "no file was made"
    if tmp is None:  # mkstemp failed: nothing was written at all
        return named_os_error(
            exc,
            f"{path}: cannot create a file in {target.parent} "
            f"({os_reason(exc)}); {left}",
        )
    return named_os_error(exc, f"{path}: writing failed ({os_reason(exc)}); {left}")
