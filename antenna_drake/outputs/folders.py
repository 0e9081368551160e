"""Output folders antenna-drake owns: checks before any work, one lock per output, staged writing.

Every command that writes a folder (``simulate``, ``reproduce``) goes through
:func:`staged_output_dir`; the single files of the other commands use
:class:`~antenna_drake.outputs.locks.OutputLock` too
(``antenna_drake.cli.outputs``).

    * Ownership: every folder antenna-drake writes holds the hidden marker
      :data:`MARKER` (JSON: who wrote it, when, the folder's own inode and,
      for every entry, its inode, size and modification time). ``force``
      replaces a non-empty folder only when its marker is intact, describes
      this very folder (a marker copied into another folder names another
      inode) and every entry is one antenna-drake wrote and nobody changed
      since; anything else is refused, and a folder without the marker is
      never replaced, whatever files it holds (a copied ``metadata.json``
      proves nothing).
    * A symbolic link, a FIFO, a device or a file at the path, a parent that
      is a file, an unwritable folder, a mount point and a full disk (where
      the file system reports its size) are refused before any work.
    * One lock per output (:mod:`antenna_drake.outputs.locks`): a second run
      on the same output is refused naming that PID.
    * The folder is written as ``.NAME.<pid>-<hex>.staging`` (mode 0777 minus
      the umask) and put in place at the end by an atomic exchange of the two
      folders where the kernel offers it (``renameat2(RENAME_EXCHANGE)``),
      else by two renames with SIGINT/SIGTERM held back. After any failure the
      staging folder, the lock and the parent folders the run created are
      removed. What a run killed by SIGKILL left (its staging folder, the
      previous folder parked as ``.NAME.old.*``, temporary files) is what its
      lock's ledger lists; the next run on the same output removes exactly
      those, putting a previous result caught between the two renames back
      first, and says so on stderr. Files merely named like them are never
      touched.
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import datetime
import errno
import hashlib
import json
import os
import shutil
import stat
import sys
from collections.abc import Callable
from pathlib import Path

from antenna_drake import __version__
from antenna_drake.outputs import files
from antenna_drake.outputs.errors import OutputExistsError, OutputWriteError
from antenna_drake.outputs.files import atomic_write_text, tmp_name
from antenna_drake.outputs.locks import HELD, OutputLock, lock_path, note_old_folder
from antenna_drake.outputs.signals import signals_held

__all__ = ["MARKER", "MARKER_FORMAT", "MIN_FREE_BYTES", "OutputLock", "StagedOutput", "check_output_dir",
           "check_output_parent", "dir_has_content", "foreign_entries", "free_sibling", "lock_path",
           "make_parents", "remove_empty_folders", "remove_leftovers", "staged_output_dir"]

#: Hidden file that marks a folder as written by antenna-drake.
MARKER = ".antenna-drake-output.json"
MARKER_FORMAT = "antenna-drake output folder 2"
#: Free space an output folder needs at least before a run starts, bytes.
MIN_FREE_BYTES = 1 << 20
_MAX_MARKER_BYTES = 4 << 20


# ----------------------------------------------------------------------
# Checks before any work
# ----------------------------------------------------------------------
def _why(e: OSError) -> str:
    return e.strerror or type(e).__name__


def _lstat(path: Path, field: str):
    try:
        return os.lstat(path)
    except FileNotFoundError:
        return None
    except NotADirectoryError:
        return "notdir"
    except OSError as e:
        raise OutputExistsError(f"{field} {path}: cannot be examined ({_why(e)})") from None


def _nearest_existing(path: Path) -> Path:
    p = path
    while not os.path.lexists(p) and p != p.parent:
        p = p.parent
    return p


def check_output_parent(path: str | Path, field: str = "--out", need_bytes: int = 0) -> None:
    """Refuse ``path`` when no file or folder can be created there (nothing is touched).

    The nearest existing ancestor of its folder must be a folder (not a file)
    that this process may write, on a disk with at least ``need_bytes`` free
    (skipped where the file system reports no size).
    """
    path = Path(os.path.abspath(path))
    anc = _nearest_existing(path.parent)
    if not anc.is_dir():
        raise OutputExistsError(f"{field} {path}: {anc} is not a folder")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise OutputExistsError(f"{field} {path}: cannot create anything in {anc} (not a writable folder)")
    if need_bytes > 0:
        try:
            v = os.statvfs(anc)
        except OSError:
            return
        free = v.f_bavail * v.f_frsize
        if v.f_blocks and free < need_bytes:
            raise OutputExistsError(f"{field} {path}: only {free / 1e6:.2f} MB free on the disk of {anc}; at least "
                                    f"{need_bytes / 1e6:.2f} MB are needed")


def _signature(path: Path) -> list | None:
    """What identifies an entry as written and left unchanged: type, inode, size, mtime (a folder: of all inside)."""
    st = files.lstat_or_none(path)
    if st is None:
        return None
    if stat.S_ISREG(st.st_mode):
        return ["file", st.st_ino, st.st_size, st.st_mtime_ns]
    if stat.S_ISDIR(st.st_mode):
        h = hashlib.sha256()
        for root, dirs, names in os.walk(path):
            dirs.sort()
            for n in sorted(dirs + names):
                q = os.path.join(root, n)
                try:
                    s = os.lstat(q)
                except OSError:
                    continue
                h.update(f"{os.path.relpath(q, path)}\0{s.st_mode}\0{s.st_ino}\0{s.st_size}\0{s.st_mtime_ns}\n"
                         .encode("utf-8", "surrogateescape"))
        return ["folder", st.st_ino, h.hexdigest()]
    return [files.kind_of(st.st_mode), st.st_ino]


def _read_marker(folder: Path) -> dict | None:
    """The marker of ``folder`` when it is a regular file antenna-drake wrote for this very folder."""
    data = files.read_regular_prefix(folder / MARKER, _MAX_MARKER_BYTES + 1)
    if data is None or len(data) > _MAX_MARKER_BYTES:
        return None
    try:
        d = json.loads(data.decode("utf-8"))
        folder_inode = os.lstat(folder).st_ino
    except (OSError, ValueError):
        return None
    if not isinstance(d, dict) or d.get("format") != MARKER_FORMAT or d.get("folder_inode") != folder_inode:
        return None
    return d


def foreign_entries(folder: str | Path) -> list[str] | None:
    """Entries of ``folder`` antenna-drake did not write or that changed since: [] when it owns them all,
    None when the folder has no intact marker of its own (module docstring)."""
    folder = Path(folder)
    names = sorted(os.listdir(folder))
    marker = _read_marker(folder)
    if marker is None:
        return None
    entries = marker.get("entries")
    if not isinstance(entries, dict):
        return None
    return [n if n not in entries else f"{n} (changed since)" for n in names
            if n != MARKER and (n not in entries or _signature(folder / n) != entries[n])]


def check_output_dir(path: str | Path, force: bool = False, *, field: str = "--out",
                     need_bytes: int = MIN_FREE_BYTES) -> Path:
    """Refuse ``path`` as an output folder (:class:`OutputExistsError`) without touching anything.

    Accepted: an absent path, an empty folder, and with ``force`` a folder
    antenna-drake wrote (see the module docstring). Refused always: a
    symbolic link, anything that is not a folder, a mount point, a path
    under a file, an unwritable folder, a full disk.
    """
    if str(path) == "":
        raise OutputExistsError(f"{field}: must name a folder (got an empty string)")
    path = Path(path)
    a = Path(os.path.abspath(path))
    if a.parent == a:
        raise OutputExistsError(f"{field} {path}: is the root folder; give a folder below it")
    st = _lstat(a, field)
    if st == "notdir":
        raise OutputExistsError(f"{field} {path}: {_nearest_existing(a.parent)} is not a folder")
    if st is not None:
        if stat.S_ISLNK(st.st_mode):
            raise OutputExistsError(f"{field} {path}: is a symbolic link; antenna-drake writes only real folders "
                                    f"(give the link's target, or another path)")
        if not stat.S_ISDIR(st.st_mode):
            raise OutputExistsError(f"{field} {path}: exists and is not a folder (a file, FIFO, socket or device "
                                    f"is never replaced, even with --force)")
        if os.path.ismount(a):
            raise OutputExistsError(f"{field} {path}: is a mount point; give a folder inside it")
        try:
            cwd = Path(os.getcwd()).resolve()
        except OSError:  # the current folder itself was removed: nothing to protect
            cwd = None
        if cwd is not None and (cwd == a.resolve() or a.resolve() in cwd.parents):
            raise OutputExistsError(
                f"{field} {path}: is the current folder or holds it; results are swapped in as a whole folder, "
                f"which would leave this shell in a removed folder: give a folder below it, e.g. {field} run1")
        try:
            names = os.listdir(a)
        except OSError as e:
            raise OutputExistsError(f"{field} {path}: cannot be read ({_why(e)})") from None
        if names and not force:
            raise OutputExistsError(
                f"{field} {path}: folder is not empty; choose another folder or pass --force to overwrite")
        if names:
            foreign = foreign_entries(a)
            if foreign is None:
                raise OutputExistsError(
                    f"{field} {path}: was not written by antenna-drake (it has no {MARKER} marker of its own; "
                    f"copied files such as metadata.json do not count); --force replaces only folders "
                    f"antenna-drake wrote: remove it yourself or choose another folder")
            if foreign:
                shown = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
                raise OutputExistsError(
                    f"{field} {path}: holds files antenna-drake did not write ({shown}); --force does not delete "
                    f"them: move them away or choose another folder")
    check_output_parent(a, field, need_bytes)
    return path


def dir_has_content(path: str | Path) -> bool:
    """True when ``path`` is a folder (not a symbolic link) holding at least one entry."""
    path = Path(path)
    return path.is_dir() and not path.is_symlink() and any(path.iterdir())


def free_sibling(path: str | Path, suffix: str) -> Path:
    """The first of ``<path><suffix>``, ``<path><suffix>.2``, ... that does not exist."""
    path = Path(path)
    cand, k = path.with_name(path.name + suffix), 2
    while os.path.lexists(cand):
        cand, k = path.with_name(f"{path.name}{suffix}.{k}"), k + 1
    return cand


# ----------------------------------------------------------------------
# Leftovers of killed runs
# ----------------------------------------------------------------------
def remove_leftovers(path: str | Path) -> list[str]:
    """Clean what runs killed while writing ``path`` left (their lock's ledger); returns one line per action.

    Call with the output's :class:`OutputLock` held; without it nothing is
    removed (nothing else identifies a leftover as antenna-drake's).
    """
    want = lock_path(path)
    for lock in HELD:
        if lock.path == want:
            return lock.remove_stale()
    return []


def make_parents(folder: str | Path, field: str = "--out", path: str | Path = "") -> list[Path]:
    """Create ``folder`` and its missing parents (mode 0777 minus the umask); returns those created."""
    folder = Path(os.path.abspath(folder))
    missing = []
    p = folder
    while not os.path.lexists(p) and p != p.parent:
        missing.append(p)
        p = p.parent
    created: list[Path] = []
    for p in reversed(missing):
        try:
            os.mkdir(p, 0o777)
        except FileExistsError:
            continue
        except OSError as e:
            remove_empty_folders(created)
            raise OutputExistsError(f"{field} {path or folder}: cannot create the folder {p} ({_why(e)})") from None
        created.append(p)
    return created


def remove_empty_folders(created: list[Path]) -> None:
    """Remove the folders of :func:`make_parents`, deepest first, where still empty."""
    for p in reversed(created):
        with contextlib.suppress(OSError):
            os.rmdir(p)


def _rename_exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux ``renameat2``); False where the kernel or file system cannot."""
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    at_fdcwd, rename_exchange = -100, 2
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _replace_dir(src: Path, dst: Path) -> None:
    """Put folder ``src`` at ``dst`` (call with signals held); an old ``dst`` goes only once ``src`` is there."""
    if not os.path.lexists(dst):
        os.rename(src, dst)
        return
    if _rename_exchange(src, dst):
        shutil.rmtree(src, ignore_errors=True)  # src now holds the old folder
        return
    old = dst.with_name(f".{dst.name}.old.{os.getpid()}-{os.urandom(4).hex()}")
    note_old_folder(old, dst)
    os.rename(dst, old)
    os.rename(src, dst)
    shutil.rmtree(old, ignore_errors=True)


def _marker_text(folder: Path, command: str | None, complete: bool, names: list[str] | None) -> str:
    d = {"format": MARKER_FORMAT, "written_by": "antenna-drake", "version": __version__,
         "command": command or "antenna-drake", "pid": os.getpid(),
         "created_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
         "complete": complete, "folder_inode": os.lstat(folder).st_ino}
    if names is not None:
        d["files"] = names
        d["entries"] = {n: _signature(folder / n) for n in names}
    return json.dumps(d, indent=1) + "\n"


@dataclasses.dataclass
class StagedOutput:
    """The folder to write into (``path``) and where it is put at the end (``target``)."""

    path: Path  # hidden staging folder beside the target
    target: Path  # destination; may be changed inside the ``with`` block
    committed: bool = False  # True once the folder is in place


#: Errors of a write that mean the disk, not the program, refused it.
_WRITE_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EROFS}


def _is_write_error(e: BaseException, staging: Path) -> bool:
    """An OSError of writing the output (a full disk, or any error on a file in the staging folder)."""
    if not isinstance(e, OSError) or isinstance(e, (OutputExistsError, OutputWriteError)):
        return False
    return e.errno in _WRITE_ERRNOS or str(e.filename or "").startswith(str(staging))


def _note(msg: str) -> None:
    print(f"antenna-drake: note: {msg}", file=sys.stderr, flush=True)


@contextlib.contextmanager
def staged_output_dir(path: str | Path, force: bool = False, *, command: str | None = None,
                      notify: Callable[[str], None] | None = None, field: str = "--out",
                      need_bytes: int = MIN_FREE_BYTES):
    """Write a whole output folder elsewhere and put it in place only when done.

    Refuses ``path`` first (:func:`check_output_dir`, before any work), takes
    its :class:`OutputLock` (a second run is refused with
    :class:`OutputBusyError`), removes the leftovers of killed runs
    (:func:`remove_leftovers`, each action passed to ``notify``, by default a
    note on stderr), then yields a :class:`StagedOutput` whose ``path`` is a
    fresh hidden folder ``.<name>.<pid>-<hex>.staging`` beside ``path``
    holding the ownership marker. When the block ends normally the staged
    folder replaces ``stage.target`` (``path`` unless changed; an old folder
    there is removed only after the new one is in place). When the block
    raises (including KeyboardInterrupt), the staged folder, the lock and the
    parent folders created for ``path`` are removed and ``path`` is
    untouched; an OSError of writing becomes :class:`OutputWriteError`. A
    process killed by SIGKILL may leave the hidden staging folder and the
    lock file behind (cleaned by the next run), never a half-written ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with staged_output_dir(d / "run") as stage:
    ...     _ = atomic_write_text(stage.path / "a.txt", "done")
    >>> (d / "run" / "a.txt").read_text()
    'done'
    >>> sorted(p.name for p in d.iterdir())  # no lock file or staging folder left
    ['run']
    """
    notify = notify or _note
    path = check_output_dir(path, force, field=field, need_bytes=need_bytes)
    a = Path(os.path.abspath(path))
    created = make_parents(a.parent, field, path)
    lock, stage = None, None
    try:
        lock = OutputLock(a, field)
        for msg in remove_leftovers(a):
            notify(msg)
        check_output_dir(path, force, field=field, need_bytes=need_bytes)  # again, under the lock
        stage = StagedOutput(tmp_name(a, ".staging"), path)
        files.note_temporary(stage.path, "dir")
        os.mkdir(stage.path, 0o777)
        atomic_write_text(stage.path / MARKER, _marker_text(stage.path, command, False, None))
    except BaseException as e:
        with signals_held():
            if stage is not None:
                shutil.rmtree(stage.path, ignore_errors=True)
            if lock is not None:
                lock.release()
            remove_empty_folders(created)
        if isinstance(e, OSError) and not isinstance(e, OutputExistsError):
            raise OutputExistsError(f"{field} {path}: cannot be written ({_why(e)})") from None
        raise
    try:
        yield stage
        with signals_held():
            names = sorted(n for n in os.listdir(stage.path) if n != MARKER)
            atomic_write_text(stage.path / MARKER, _marker_text(stage.path, command, True, names))
            _replace_dir(stage.path, Path(os.path.abspath(stage.target)))
            stage.committed = True
    except BaseException as e:
        with signals_held():
            if not stage.committed:
                shutil.rmtree(stage.path, ignore_errors=True)
                lock.release()
                remove_empty_folders(created)
        if isinstance(e, OSError) and _is_write_error(e, stage.path):
            where = e.filename or stage.path
            raise OutputWriteError(f"{field} {path}: could not write {where} ({_why(e)}); nothing was replaced",
                                   e.errno) from None
        raise
    finally:
        lock.release()
