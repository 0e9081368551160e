"""One lock per output, which also records the temporaries of its holder (standard library only).

Every output (a folder of ``simulate`` or ``reproduce``, a single ``--out``
file, a sweep's CSV and its parts folder) has a lock file ``.NAME.lock``
beside it. The lock file is antenna-drake's own, recognised by its content:

    antenna-drake output lock 1
    {"pid": 12345}
    {"tmp": "/abs/path/.NAME.12345-89abcdef.tmp"}
    {"dir": "/abs/path/.NAME.12345-0123abcd.staging"}
    {"old": "/abs/path/.NAME.old.12345-456789ab", "target": "/abs/path/NAME"}

* It is created with ``O_CREAT | O_EXCL | O_NOFOLLOW`` or, when it exists,
  opened with ``O_NOFOLLOW`` and used only when it is a regular file with a
  single name whose content is such a lock (or the bare PID line older
  versions wrote). A symbolic link, a FIFO, a hard link or a user's file
  that merely has the lock's name is refused (exit status 2) and left as it is.
* An exclusive ``flock`` is held for the whole run: a second run on the same
  output is refused naming the holder's PID. A lock file whose ``flock`` is
  free was left by a run that was killed (SIGKILL); its PID is
  :attr:`OutputLock.stale_pid`.
* While the lock is held, every temporary file and folder this process
  creates is appended to it *before* it is created
  (:func:`antenna_drake.outputs.files.note_temporary`). The next run on the
  same output removes exactly those (:meth:`OutputLock.remove_stale`) when
  they are still real files and folders: what antenna-drake removes after a
  crash is what its ledger says it created, never a file found by its name.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import re
import shutil
import stat
import time
from collections.abc import Callable
from pathlib import Path

from antenna_drake.outputs import files
from antenna_drake.outputs.errors import OutputBusyError, OutputExistsError, why

LOCK_HEADER = "antenna-drake output lock 1"
_MAX_LOCK_BYTES = 16 << 20
#: Locks this process holds (newest last); each receives the temporaries noted while it is held.
HELD: list[OutputLock] = []


def lock_path(path: str | Path) -> Path:
    """``.NAME.lock`` beside ``path``."""
    path = Path(os.path.abspath(path))
    return path.with_name(f".{path.name}.lock")


def parse_lock(data: bytes) -> tuple[int | None, list[dict]] | None:
    """(holder PID, ledger entries) of lock-file content, None when it is not an antenna-drake lock."""
    if re.fullmatch(rb"\d{1,12}\n", data):  # the lock of versions before the ledger
        return int(data), []
    text = data.decode("utf-8", errors="replace")
    lines = text.split("\n")
    if lines[0] != LOCK_HEADER:
        return None
    pid, entries = None, []
    for line in lines[1:]:
        try:
            d = json.loads(line)
        except ValueError:
            continue  # a line torn by a kill
        if isinstance(d, dict) and isinstance(d.get("pid"), int):
            pid = d["pid"]
        elif isinstance(d, dict):
            entries.append(d)
    return pid, entries


def _default_refusal(field: str, path: str | Path) -> Callable[[str, bool], BaseException]:
    def refuse(detail: str, busy: bool) -> BaseException:
        cls = OutputBusyError if busy else OutputExistsError
        return cls(f"{field} {path}: {detail}")

    return refuse


class OutputLock:
    """An exclusive lock on one output path, held until :meth:`release` (module docstring).

    Parameters
    ----------
    path : the output (file or folder); its folder must exist.
    field : the option named in messages.
    holder : who holds a busy lock, in words ("another antenna-drake run", "another sweep").
    refuse : makes the exception for a refusal from (detail, busy); default :class:`OutputBusyError`
        when busy, else :class:`OutputExistsError`, both "FIELD PATH: detail".
    """

    def __init__(self, path: str | Path, field: str = "--out", *, holder: str = "another antenna-drake run",
                 refuse: Callable[[str, bool], BaseException] | None = None):
        refuse = refuse or _default_refusal(field, path)
        self.path = lock_path(path)
        self.stale_pid: int | None = None
        self.stale_entries: list[dict] = []
        self.fd = -1
        empty_seen = 0
        for _ in range(100):
            created = True
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC, 0o666)
            except FileExistsError:
                created = False
                try:
                    fd = os.open(self.path, os.O_RDWR | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
                except FileNotFoundError:
                    continue  # its holder just removed it
                except OSError as e:
                    if e.errno == errno.ELOOP:
                        raise refuse(f"its lock file {self.path} is a symbolic link; antenna-drake never writes "
                                     "through links: remove it", False) from None
                    st = files.lstat_or_none(self.path)
                    if st is not None and not stat.S_ISREG(st.st_mode):
                        raise refuse(f"{self.path} (the name of its lock file) is {files.kind_of(st.st_mode)}; it "
                                     "is never written or removed: remove it yourself or choose another path",
                                     False) from None
                    raise refuse(f"cannot open its lock file {self.path} ({why(e)})", False) from None
            except OSError as e:
                raise refuse(f"cannot create its lock file {self.path} ({why(e)})", False) from None
            st = os.fstat(fd)
            if not stat.S_ISREG(st.st_mode) or st.st_nlink != 1:
                os.close(fd)
                what = files.kind_of(st.st_mode) if not stat.S_ISREG(st.st_mode) else "a file with another name too"
                raise refuse(f"{self.path} (the name of its lock file) is {what}; it is never written or removed: "
                             "remove it yourself or choose another path", False)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                if created:  # another run opened the file we just made before we could lock it: start again
                    _unlink_if_same(self.path, st)
                    os.close(fd)
                    continue
                parsed = parse_lock(os.pread(fd, 4096, 0))
                os.close(fd)
                who = parsed[0] if parsed is not None and parsed[0] is not None else "unknown"
                raise refuse(f"{holder} (pid {who}) is writing it; wait until it ends or choose another path",
                             True) from None
            if not created:
                data = os.pread(fd, _MAX_LOCK_BYTES, 0)
                parsed = parse_lock(data)
                if not data and empty_seen < 25:  # another run created it a moment ago and writes it now
                    empty_seen += 1
                    os.close(fd)
                    time.sleep(0.02)
                    continue
                if parsed is None:
                    os.close(fd)
                    raise refuse(f"{self.path} has the name of its lock file but antenna-drake did not write it; it "
                                 "is never written or removed: remove it yourself or choose another path", False)
                self.stale_pid = parsed[0] if parsed[0] != os.getpid() else None
                self.stale_entries = parsed[1]
            now = files.lstat_or_none(self.path)
            if now is not None and now.st_ino == st.st_ino and now.st_dev == st.st_dev:
                break
            os.close(fd)  # the holder removed the file between our open and flock: take the new one
        else:  # pragma: no cover - would need 100 lost races in a row
            raise refuse(f"its lock file {self.path} keeps changing", True)
        self.fd = fd
        try:
            os.ftruncate(fd, 0)
            text = f"{LOCK_HEADER}\n{json.dumps({'pid': os.getpid()})}\n"
            os.pwrite(fd, text.encode(), 0)
        except OSError as e:
            self.release()
            raise refuse(f"cannot write its lock file {self.path} ({why(e)})", False) from None
        self._end = len(text.encode())
        HELD.append(self)

    # -- the ledger ---------------------------------------------------------
    def record(self, entry: dict) -> None:
        """Append one ledger line (written before the thing it names exists)."""
        if self.fd < 0:
            return
        line = (json.dumps(entry) + "\n").encode()
        try:
            os.pwrite(self.fd, line, self._end)
            self._end += len(line)
        except OSError:
            pass  # a full disk: the temporary is then merely not cleaned after a crash

    def remove_stale(self) -> list[str]:
        """Clean what the killed previous holder recorded; one line per action.

        A previous result caught between the two renames of a replacement (its
        target missing) is renamed back first; temporary files are removed
        when they still are regular files with one name, temporary folders
        when they still are folders (not links).
        """
        notes: list[str] = []
        for e in self.stale_entries:
            old, target = e.get("old"), e.get("target")
            if isinstance(old, str) and isinstance(target, str):
                st = files.lstat_or_none(old)
                if st is not None and stat.S_ISDIR(st.st_mode) and not os.path.lexists(target):
                    try:
                        os.rename(old, target)
                        notes.append(f"restored the previous {target} from {old} (a run was killed while "
                                     "replacing it)")
                    except OSError as err:
                        notes.append(f"could not restore {target} from {old} ({why(err)})")
                elif st is not None and stat.S_ISDIR(st.st_mode):
                    notes += _remove_dir(Path(old))
        for e in self.stale_entries:
            if isinstance(e.get("dir"), str):
                st = files.lstat_or_none(e["dir"])
                if st is not None and stat.S_ISDIR(st.st_mode):
                    notes += _remove_dir(Path(e["dir"]))
            elif isinstance(e.get("tmp"), str):
                p = Path(e["tmp"])
                if files.remove_file_if(p, lambda fd: True):
                    notes.append(f"removed {p}, left by an earlier run that was killed")
        self.stale_entries = []
        return notes

    def release(self) -> None:
        """Remove the lock file (when it still is ours) and unlock (idempotent)."""
        if self.fd < 0:
            return
        with contextlib.suppress(OSError):
            st, now = os.fstat(self.fd), os.lstat(self.path)
            if st.st_ino == now.st_ino and st.st_dev == now.st_dev:
                os.unlink(self.path)
        with contextlib.suppress(OSError):
            os.close(self.fd)
        self.fd = -1
        with contextlib.suppress(ValueError):
            HELD.remove(self)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


def _unlink_if_same(path: Path, st: os.stat_result) -> None:
    now = files.lstat_or_none(path)
    if now is not None and now.st_ino == st.st_ino and now.st_dev == st.st_dev:
        with contextlib.suppress(OSError):
            os.unlink(path)


def _remove_dir(p: Path) -> list[str]:
    try:
        shutil.rmtree(p)
        return [f"removed {p}, left by an earlier run that was killed"]
    except OSError as e:
        return [f"could not remove {p}, left by an earlier run that was killed ({why(e)})"]


def _note_in_held_locks(kind: str, path: str) -> None:
    for lock in HELD:
        lock.record({kind: path})


def note_old_folder(old: str | Path, target: str | Path) -> None:
    """Record in the held locks that ``target``'s previous folder is about to be parked at ``old``."""
    for lock in HELD:
        lock.record({"old": os.path.abspath(old), "target": os.path.abspath(target)})


files.temporary_hooks.append(_note_in_held_locks)
