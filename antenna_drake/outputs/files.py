"""Files without surprises: inputs read only when regular, outputs written atomically, links never followed.

Inputs
    :func:`open_input` and :func:`read_input_bytes` refuse a path that is not
    a regular file (a FIFO, a socket, a device, a folder) before reading it:
    the path is examined first and opened non-blocking, so a FIFO never
    blocks the reader, and the open file is checked again (``fstat``) in
    case the path changed in between. Errors are :class:`InputFileError`
    naming the field (exit status 2 on the command line).

Outputs
    :class:`AtomicFile` (and :func:`atomic_write_bytes` on top of it) writes
    through a new temporary file ``.NAME.<pid>-<hex>.tmp`` beside the target,
    created with ``O_CREAT | O_EXCL | O_NOFOLLOW`` (never an existing file,
    never through a link) and mode 0666 minus the umask. The temporary is
    reported to the output locks this process holds
    (:mod:`antenna_drake.outputs.locks`), which is how a later run recognises
    it as antenna-drake's after a SIGKILL: a file merely named like one is
    never removed. At the end the temporary is renamed over the target; the
    target must then be absent or a regular file (a symbolic link, a folder,
    a FIFO, a socket or a device there is refused, never replaced), and with
    ``replace=False`` it must be absent (the temporary is hard-linked into
    place, which fails when anything appeared there meanwhile).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import stat
from collections.abc import Callable
from pathlib import Path

from antenna_drake.outputs.errors import InputFileError, why

#: Largest input file read whole, bytes (configuration files, model files, security files).
MAX_INPUT_BYTES = 64 << 20

#: Called with the absolute path of every temporary file or folder this process creates (the locks' ledger).
temporary_hooks: list[Callable[[str, str], None]] = []


def kind_of(mode: int) -> str:
    """What a file of ``mode`` is, in words ("a regular file", "a FIFO", ...)."""
    for test, name in ((stat.S_ISREG, "a regular file"), (stat.S_ISDIR, "a folder"), (stat.S_ISLNK, "a symbolic link"),
                       (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device")):
        if test(mode):
            return name
    return "not a regular file"


def lstat_or_none(path: str | Path) -> os.stat_result | None:
    """``os.lstat(path)``, None when nothing is there (or a parent is not a folder)."""
    try:
        return os.lstat(path)
    except (FileNotFoundError, NotADirectoryError):
        return None


def tmp_name(path: str | Path, suffix: str = ".tmp") -> Path:
    """``.NAME.<pid>-<8 hex>SUFFIX`` beside ``path`` (a name no other process picks)."""
    path = Path(path)
    return path.with_name(f".{path.name}.{os.getpid()}-{os.urandom(4).hex()}{suffix}")


def note_temporary(path: str | Path, kind: str = "tmp") -> None:
    """Tell the held output locks that this process created ``path`` (``kind`` "tmp" or "dir")."""
    for hook in list(temporary_hooks):
        hook(kind, os.path.abspath(path))


# ----------------------------------------------------------------------
# Inputs
# ----------------------------------------------------------------------
def check_input(path: str | Path, field: str) -> os.stat_result:
    """Refuse ``path`` unless it is a regular file (links are followed: a link to a file is that file)."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputFileError(f"{field}: no such file {path}") from None
    except OSError as e:
        raise InputFileError(f"{field}: {path} cannot be read ({why(e)})") from None
    if not stat.S_ISREG(st.st_mode):
        raise InputFileError(f"{field}: {path} is {kind_of(st.st_mode)}, not a regular file; give a file")
    return st


def open_input(path: str | Path, field: str) -> int:
    """A file descriptor of the regular file ``path``, opened read-only without ever blocking on a FIFO."""
    check_input(path, field)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as e:
        raise InputFileError(f"{field}: {path} cannot be read ({why(e)})") from None
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode):  # the path changed between the check and the open
        os.close(fd)
        raise InputFileError(f"{field}: {path} is {kind_of(st.st_mode)}, not a regular file; give a file")
    fcntl.fcntl(fd, fcntl.F_SETFL, fcntl.fcntl(fd, fcntl.F_GETFL) & ~os.O_NONBLOCK)
    return fd


def read_input_bytes(path: str | Path, field: str, limit: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of the regular file ``path`` (at most ``limit``; a larger file is refused)."""
    fd = open_input(path, field)
    try:
        with os.fdopen(fd, "rb") as f:
            data = f.read(limit + 1)
    except OSError as e:
        raise InputFileError(f"{field}: {path} cannot be read ({why(e)})") from None
    if len(data) > limit:
        raise InputFileError(f"{field}: {path} is larger than {limit / 1e6:.0f} MB; not a file this field takes")
    return data


def read_regular_prefix(path: str | Path, n: int) -> bytes | None:
    """The first ``n`` bytes of ``path`` when it is a regular file (not followed when a link), else None."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError:
        return None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return None
        return os.pread(fd, n, 0)
    except OSError:
        return None
    finally:
        os.close(fd)


# ----------------------------------------------------------------------
# Outputs
# ----------------------------------------------------------------------
def refuse_unless_replaceable(path: Path) -> None:
    """OSError (EEXIST) unless ``path`` is absent or a regular file: links, folders, FIFOs are never replaced."""
    st = lstat_or_none(path)
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise FileExistsError(errno.EEXIST, f"{kind_of(st.st_mode)} is there (never replaced)", str(path))


def _link_into_place(tmp: Path, path: Path) -> None:
    """Put ``tmp`` at ``path`` only when nothing is there (atomic), then drop the name ``tmp``."""
    try:
        os.link(tmp, path, follow_symlinks=False)
    except FileExistsError:
        raise FileExistsError(errno.EEXIST, "a file appeared there during the run (not replaced)", str(path)) from None
    except OSError as e:
        if e.errno not in (errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EMLINK, errno.EXDEV):
            raise
        if os.path.lexists(path):  # a file system without hard links: check, then rename
            raise FileExistsError(errno.EEXIST, "a file appeared there during the run (not replaced)",
                                  str(path)) from None
        os.rename(tmp, path)
        return
    os.unlink(tmp)


class AtomicFile:
    """A file written through a new temporary beside it and put in place by :meth:`commit` (module docstring).

    Parameters
    ----------
    path : the target.
    durable : ``fsync`` before the rename (a crash of the machine leaves the old file or the whole new one).
    replace : False to refuse a target that exists at commit (the file must be new).
    error : makes the exception raised for an OSError from a message (default: the OSError itself).
    """

    def __init__(self, path: str | Path, durable: bool = True, replace: bool = True,
                 error: Callable[[str], BaseException] | None = None):
        self.path, self.durable, self.replace, self.error = Path(path), durable, replace, error
        self.tmp = tmp_name(self.path)
        self.fd = -1
        try:
            note_temporary(self.tmp)
            self.fd = os.open(self.tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC, 0o666)
        except OSError as e:
            self._fail(e)

    def _fail(self, e: OSError):
        self.abort()
        if self.error is None:
            raise e
        raise self.error(f"cannot write {self.path} ({why(e)})") from None

    def write(self, data: bytes) -> None:
        view = memoryview(data)
        try:
            while view:
                view = view[os.write(self.fd, view):]
        except OSError as e:
            self._fail(e)

    def commit(self) -> Path:
        try:
            if self.durable:
                os.fsync(self.fd)
            os.close(self.fd)
            self.fd = -1
            if self.replace:
                refuse_unless_replaceable(self.path)
                os.replace(self.tmp, self.path)
            else:
                _link_into_place(self.tmp, self.path)
        except OSError as e:
            self._fail(e)
        return self.path

    def abort(self) -> None:
        if self.fd >= 0:
            with contextlib.suppress(OSError):
                os.close(self.fd)
            self.fd = -1
        with contextlib.suppress(OSError):
            os.unlink(self.tmp)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc):
        if exc_type is None:
            self.commit()
        else:
            self.abort()


def atomic_write_bytes(path: str | Path, data: bytes, *, replace: bool = True, durable: bool = True) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder, then rename (module docstring).

    Missing parent folders are created. ``replace=False``: ``path`` must not exist (FileExistsError).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    f = AtomicFile(path, durable=durable, replace=replace)
    try:
        f.write(data)
    except BaseException:
        f.abort()
        raise
    return f.commit()


def atomic_write_text(path: str | Path, text: str, *, replace: bool = True) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"), replace=replace)


def remove_file_if(path: Path, owned: Callable[[int], bool]) -> bool:
    """Unlink ``path`` when it is a regular file (not a link) with one name that ``owned(fd)`` recognises."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError:
        return False
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_nlink != 1 or not owned(fd):
            return False
        now = lstat_or_none(path)
        if now is None or now.st_ino != st.st_ino or now.st_dev != st.st_dev:
            return False
        os.unlink(path)
        return True
    except OSError:
        return False
    finally:
        os.close(fd)
