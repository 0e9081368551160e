"""The sweep's result store: ownership of the outputs, a self-verifying parts folder, the merge.

Files of a sweep writing ``OUT`` (all beside it):

* ``OUT``: the merged result (CSV; written through a temporary file and renamed).
* ``.OUT.lock``: an exclusive ``flock`` held for the whole run and holding the
  holder's PID. A second sweep on the same ``OUT`` is refused naming that PID.
* ``OUT.parts/``: one file per finished chunk (``chunk-<index>-<hash>.csv``)
  and ``manifest.jsonl``: a header line (format, fingerprint of the sweep,
  columns, sample and chunk counts) and one line per finished chunk with its
  file name, row count, byte count, SHA-256 and status counts, appended
  when the chunk file is in place.

A chunk is reused only when its manifest line is intact and its file has
exactly the recorded rows, bytes and checksum; anything else (a damaged,
truncated, emptied or foreign file, an unreadable one, a torn manifest line)
is recomputed, never merged. The merge checks every chunk again while it
streams them into ``OUT``, so ``num_samples`` is the number of rows written.

Ownership: ``force`` replaces only a regular file whose first line is a
sweep header (``sample_index,...,status,reason,...``); a symbolic link, a
folder, a FIFO, a device or any other file is refused. A parts folder whose
manifest is unreadable, or that belongs to another sweep, is discarded only
with ``force`` and only when it holds nothing but files of this store.
Temporary files of a run killed by SIGKILL are removed by the next run on the
same ``OUT`` (it holds the lock, so they cannot be another run's).
"""

from __future__ import annotations

import csv
import errno
import hashlib
import io
import json
import os
import re
import stat
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from antenna_drake.signals import signals_held
from antenna_drake.sweep.errors import SweepOutputError, SweepWriteError

FORMAT = "antenna-drake sweep parts 2"
MANIFEST = "manifest.jsonl"
_CHUNK_RE = re.compile(r"chunk-(\d{5,})-([0-9a-f]{12})\.csv")
_TMP_RE = re.compile(r"\..+\.[0-9a-z_]+\.tmp")
#: Bytes per CSV cell assumed when checking the free space before a run (a lower estimate).
BYTES_PER_CELL = 8


def parts_dir(out: str | Path) -> Path:
    """Folder of the per-chunk files of the sweep writing ``out``."""
    out = Path(out)
    return out.with_name(out.name + ".parts")


def lock_path(out: str | Path) -> Path:
    out = Path(out)
    return out.with_name(f".{out.name}.lock")


def _why(e: OSError) -> str:
    return e.strerror or type(e).__name__


# ----------------------------------------------------------------------
# Writing files
# ----------------------------------------------------------------------
class AtomicFile:
    """A file written through ``.NAME.<pid>.tmp`` beside it and renamed into place by :meth:`commit`.

    Created with mode 0666 minus the umask. Write errors are
    :class:`SweepWriteError` naming the path.
    """

    def __init__(self, path: Path, durable: bool = True):
        self.path, self.durable = Path(path), durable
        self.tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}_{os.urandom(3).hex()}.tmp")
        try:
            self.fd = os.open(self.tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except OSError as e:
            raise SweepWriteError(f"cannot write {self.path} ({_why(e)})") from None

    def write(self, data: bytes) -> None:
        view = memoryview(data)
        try:
            while view:
                view = view[os.write(self.fd, view):]
        except OSError as e:
            self.abort()
            raise SweepWriteError(f"cannot write {self.path} ({_why(e)})") from None

    def commit(self) -> Path:
        try:
            if self.durable:
                os.fsync(self.fd)
            os.close(self.fd)
            self.fd = -1
            os.replace(self.tmp, self.path)
        except OSError as e:
            self.abort()
            raise SweepWriteError(f"cannot write {self.path} ({_why(e)})") from None
        return self.path

    def abort(self) -> None:
        if self.fd >= 0:
            try:
                os.close(self.fd)
            except OSError:
                pass
            self.fd = -1
        try:
            os.unlink(self.tmp)
        except OSError:
            pass


def write_file(path: Path, data: bytes, durable: bool = True) -> Path:
    f = AtomicFile(path, durable)
    f.write(data)
    return f.commit()


# ----------------------------------------------------------------------
# Ownership and checks before any work
# ----------------------------------------------------------------------
def is_sweep_csv(path: Path) -> bool:
    """True when ``path`` is a regular file whose first line is a sweep CSV header."""
    try:
        with open(path, "rb") as f:
            first = f.readline(65536)
    except OSError:
        return False
    return first.startswith(b"sample_index,") and b",status,reason" in first and first.endswith(b"\n")


def check_output(out: Path, force: bool, field: str = "out") -> None:
    """Refuse ``out`` unless it is absent, or (with ``force``) a sweep result antenna-drake wrote.

    Also refuses a parent that is not a folder and a parts path that is not a folder.
    """
    try:
        st = os.lstat(out)
    except (FileNotFoundError, NotADirectoryError):
        st = None
    except OSError as e:
        raise SweepOutputError(field, f" {out}: cannot be inspected ({_why(e)})") from None
    if st is not None:
        if stat.S_ISLNK(st.st_mode):
            raise SweepOutputError(field, f" {out}: is a symbolic link; antenna-drake replaces only regular "
                                   "files it wrote (give the link's target or another path)")
        if stat.S_ISDIR(st.st_mode):
            raise SweepOutputError(field, f" {out}: is a folder; give a file name such as {out}/sweep.csv")
        if not stat.S_ISREG(st.st_mode):
            raise SweepOutputError(field, f" {out}: is not a regular file (a FIFO, socket or device); "
                                   "antenna-drake replaces only files it wrote")
        if not force:
            raise SweepOutputError(field, f" {out}: exists; pass --force to overwrite it")
        if not is_sweep_csv(out):
            raise SweepOutputError(field, f" {out}: exists and was not written by antenna-drake sweep (its first "
                                   "line is not a sweep header); it is not replaced, even with --force")
    parent = out.parent
    while not os.path.lexists(parent) and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise SweepOutputError(field, f" {out}: {parent} is not a folder")
    pdir = parts_dir(out)
    if os.path.lexists(pdir) and (pdir.is_symlink() or not pdir.is_dir()):
        raise SweepOutputError(field, f" {out}: {pdir} exists and is not a folder of chunk files; remove it or "
                               "choose another --out")


def _size(n: float) -> str:
    return f"{n / 1e6:.1f} MB" if n >= 1e5 else f"{n / 1e3:.1f} kB"


def check_free_space(out: Path, num_samples: int, num_columns: int, field: str = "out") -> None:
    """Refuse a run whose files surely do not fit on the disk of ``out`` (file systems reporting no size skip it)."""
    need = 2 * num_samples * num_columns * BYTES_PER_CELL
    try:
        v = os.statvfs(out.parent)
    except OSError:
        return
    free = v.f_bavail * v.f_frsize
    if v.f_blocks and need > free:
        raise SweepOutputError(field, f" {out}: the sweep needs at least {_size(need)} (chunk files and the "
                                      f"merged file) and {_size(free)} are free on that disk")


def make_parent(out: Path, field: str = "out") -> None:
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise SweepOutputError(field, f" {out}: cannot create the folder {out.parent} ({_why(e)})") from None


class OutputLock:
    """An exclusive lock per output (``.OUT.lock`` beside it, holding the holder's PID).

    :attr:`stale_pid` is the PID found in a lock file left by a run that ended
    without releasing it (killed), else None.
    """

    def __init__(self, out: Path, field: str = "out"):
        import fcntl

        self.path, self.stale_pid = lock_path(out), None
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
            except OSError as e:
                raise SweepOutputError(field, f" {out}: cannot write in {out.parent} ({_why(e)})") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
                os.close(fd)
                raise SweepOutputError(field, f" {out}: another sweep (pid {holder}) is writing it; wait for it to "
                                       "finish or choose another --out") from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # the previous holder removed the file between our open and flock
        self.fd = fd
        old = os.pread(fd, 32, 0).decode(errors="replace").strip()
        self.stale_pid = int(old) if old.isdigit() and int(old) != os.getpid() else None
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        except OSError as e:
            self.release()
            raise SweepOutputError(field, f" {out}: cannot write in {out.parent} ({_why(e)})") from None

    def release(self) -> None:
        if self.fd < 0:
            return
        try:
            os.unlink(self.path)
        except OSError:
            pass
        os.close(self.fd)
        self.fd = -1


def remove_leftover_temporaries(out: Path) -> int:
    """Remove ``.OUT.*.tmp`` beside ``out`` and ``.*.tmp`` in its parts folder (call with the lock held)."""
    n = 0
    for folder, prefix in ((out.parent, f".{out.name}."), (parts_dir(out), ".chunk-"), (parts_dir(out), ".manifest")):
        try:
            names = os.listdir(folder)
        except OSError:
            continue
        for name in names:
            if name.startswith(prefix) and _TMP_RE.fullmatch(name) and name != lock_path(out).name:
                try:
                    os.unlink(folder / name)
                    n += 1
                except OSError:
                    pass
    return n


# ----------------------------------------------------------------------
# The parts folder
# ----------------------------------------------------------------------
def _own_entry(name: str) -> bool:
    return name == MANIFEST or name == "manifest.json" or bool(_CHUNK_RE.fullmatch(name)) or (
        name.startswith(".chunk-") and name.endswith(".tmp")) or (name.startswith(f".{MANIFEST}.") and
                                                                   name.endswith(".tmp"))


class PartsStore:
    """The per-chunk files of one sweep and their manifest (see the module docstring).

    Parameters
    ----------
    out : the merged result's path.
    header : what identifies the sweep: ``fingerprint``, ``columns``,
        ``num_samples``, ``chunk_size``, ``num_chunks``.
    force : discard a parts folder with an unreadable manifest, or of another
        sweep, when it holds only this store's files.
    notify : called with one-line messages (damaged chunks found ...).
    """

    def __init__(self, out: Path, header: dict, force: bool, notify: Callable[[str], None], field: str = "out"):
        self.out, self.dir = Path(out), parts_dir(out)
        self.header = {"format": FORMAT, **header}
        self.notify, self.field = notify, field
        self.records: dict[int, dict] = {}
        if self.dir.is_dir():
            problem = self._load()
            if problem is not None and not [n for n in os.listdir(self.dir) if n != MANIFEST and not n.endswith(".tmp")]:
                self._clear()  # an empty start (killed before its manifest was written): nothing to keep
                os.rmdir(self.dir)
            elif problem is not None:
                foreign = [n for n in os.listdir(self.dir) if not _own_entry(n)]
                if not force or foreign:
                    extra = (f"; it also holds files antenna-drake did not write ({', '.join(sorted(foreign)[:3])}), "
                             "so it is never removed automatically" if foreign else "; pass --force to discard it")
                    raise SweepOutputError(field, f" {out}: {self.dir} {problem}{extra}")
                self.notify(f"discarding {self.dir} ({problem})")
                self._clear()
        if not self.dir.is_dir():
            try:
                self.dir.mkdir()
            except OSError as e:
                raise SweepOutputError(field, f" {out}: cannot create {self.dir} ({_why(e)})") from None
            try:
                self._rewrite_manifest()
            except SweepWriteError as e:
                self._clear()
                os.rmdir(self.dir)
                raise SweepOutputError(field, f" {out}: {e}") from None
        try:
            self._journal = open(self.dir / MANIFEST, "ab", buffering=0)
        except OSError as e:
            raise SweepOutputError(field, f" {out}: cannot write {self.dir / MANIFEST} ({_why(e)})") from None

    # -- manifest ---------------------------------------------------------
    def _load(self) -> str | None:
        """Read the manifest; a reason when it is missing, unreadable or of another sweep."""
        path = self.dir / MANIFEST
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            return "has no manifest (it was left by an older version or an interrupted start)"
        except OSError as e:
            return f"has an unreadable manifest ({_why(e)})"
        lines = data.split(b"\n")
        try:
            head = json.loads(lines[0].decode("utf-8"))
            if not isinstance(head, dict) or head.get("format") != FORMAT:
                raise ValueError
        except (ValueError, UnicodeDecodeError):
            return "has a damaged manifest (its header line is not a sweep manifest)"
        if any(head.get(k) != self.header[k] for k in ("fingerprint", "chunk_size", "num_samples", "columns")):
            return ("holds the parts of a different sweep (other samples, scenario, metrics or chunk size)")
        torn = 0
        for line in lines[1:]:
            if not line.strip():
                continue
            try:
                rec = json.loads(line.decode("utf-8"))
                k = int(rec["chunk"])
                ok = (isinstance(rec, dict) and isinstance(rec.get("file"), str) and isinstance(rec.get("rows"), int)
                      and isinstance(rec.get("bytes"), int) and isinstance(rec.get("sha256"), str))
            except (ValueError, KeyError, TypeError, UnicodeDecodeError):
                ok = False
            if not ok:
                torn += 1
                continue
            self.records[k] = rec
        if torn or not data.endswith(b"\n"):
            self.notify(f"{path}: {torn} damaged manifest line(s) ignored; their chunks are recomputed")
            self._rewrite_manifest()
        return None

    def _manifest_text(self) -> bytes:
        lines = [json.dumps(self.header, sort_keys=True)]
        lines += [json.dumps(self.records[k], sort_keys=True) for k in sorted(self.records)]
        return ("\n".join(lines) + "\n").encode()

    def _rewrite_manifest(self) -> None:
        write_file(self.dir / MANIFEST, self._manifest_text())

    def _clear(self) -> None:
        for name in os.listdir(self.dir):
            if _own_entry(name):
                os.unlink(self.dir / name)
        self.records = {}

    # -- chunks -------------------------------------------------------------
    @staticmethod
    def chunk_name(index: int, chunk_id: str) -> str:
        return f"chunk-{index:05d}-{chunk_id.rsplit('-', 1)[1]}.csv"

    def _check(self, index: int, name: str, rows: int, data: bytes | None = None) -> str | None:
        """Why chunk ``index`` cannot be used (None when its file matches its record)."""
        rec = self.records.get(index)
        if rec is None:
            return "not finished"
        if rec["file"] != name or rec["rows"] != rows:
            return "recorded for other rows"
        if data is None:
            try:
                data = (self.dir / name).read_bytes()
            except OSError as e:
                return f"unreadable ({_why(e)})"
        if len(data) != rec["bytes"] or hashlib.sha256(data).hexdigest() != rec["sha256"] or data.count(b"\n") != rows:
            return "damaged (size or checksum differs from the manifest)"
        return None

    def usable(self, index: int, chunk_id: str, rows: int) -> bool:
        """True when chunk ``index`` is finished and intact; a damaged one is forgotten (recomputed)."""
        why = self._check(index, self.chunk_name(index, chunk_id), rows)
        if why is not None and index in self.records:
            self.notify(f"chunk {index}: {why}; it is recomputed")
            del self.records[index]
        return why is None

    def add(self, index: int, chunk_id: str, text: str, status_counts: dict) -> None:
        """Write a finished chunk's file, then append its manifest line.

        SIGINT/SIGTERM wait for the pair: an interruption between the file's rename and its manifest line leaves
        a finished chunk unrecorded, recomputed by the resumed run (one CI run of the resume test, whose SIGINT
        follows the appearance of the third chunk file, found 4 files and reused 3).
        """
        name = self.chunk_name(index, chunk_id)
        data = text.encode("utf-8")
        rec = {"chunk": int(index), "file": name, "rows": data.count(b"\n"), "bytes": len(data),
               "sha256": hashlib.sha256(data).hexdigest(), "status_counts": dict(status_counts)}
        line = (json.dumps(rec, sort_keys=True) + "\n").encode()
        with signals_held():
            write_file(self.dir / name, data, durable=False)  # the checksum catches a file torn by a crash
            try:
                self._journal.write(line)
            except OSError as e:
                raise SweepWriteError(f"cannot write {self.dir / MANIFEST} ({_why(e)})") from None
            self.records[int(index)] = rec

    def merge(self, header_line: str, chunks: Iterable[tuple[int, str, int]]) -> tuple[list[int], int, dict]:
        """Stream the chunks (index, chunk id, rows) into the output, checking each one.

        Returns (indices of chunks that failed their check and were forgotten,
        rows written, status counts). Nothing is written when a check fails.
        """
        f = AtomicFile(self.out)
        bad, rows = [], 0
        counts: dict[str, int] = {}
        try:
            f.write(header_line.encode())
            for index, chunk_id, n in chunks:
                name = self.chunk_name(index, chunk_id)
                try:
                    data = (self.dir / name).read_bytes()
                except OSError:
                    data = b""
                if self._check(index, name, n, data) is not None:
                    bad.append(index)
                    self.records.pop(index, None)
                    continue
                if not bad:
                    f.write(data)
                rows += n
                for k, v in self.records[index].get("status_counts", {}).items():
                    counts[k] = counts.get(k, 0) + int(v)
            if bad:
                f.abort()
                self.notify(f"{len(bad)} chunk file(s) changed during the run; they are recomputed")
            else:
                f.commit()
        except BaseException:
            f.abort()
            raise
        return bad, rows, counts

    def close(self) -> None:
        try:
            self._journal.close()
        except OSError:
            pass

    def remove(self) -> None:
        """Delete this store's files and the folder; a folder holding other files is kept and reported."""
        self.close()
        for name in os.listdir(self.dir):
            if _own_entry(name):
                try:
                    os.unlink(self.dir / name)
                except OSError:
                    pass
        try:
            self.dir.rmdir()
        except OSError as e:
            if e.errno in (errno.ENOTEMPTY, errno.EEXIST):
                self.notify(f"kept {self.dir}: it holds files antenna-drake did not write")


# ----------------------------------------------------------------------
# Reading results
# ----------------------------------------------------------------------
def columns_from_csv_text(text: str) -> dict[str, np.ndarray]:
    rows = list(csv.reader(io.StringIO(text)))
    header, body = rows[0], rows[1:]
    out = {}
    for j, c in enumerate(header):
        col = [r[j] for r in body]
        if c in ("status", "reason"):
            out[c] = np.array(col, dtype=str)
        elif c == "sample_index":
            out[c] = np.array(col, dtype=int)
        else:
            out[c] = np.array(col, dtype=float)
    return out


def load_sweep_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Columns of a sweep CSV: ``status`` and ``reason`` as str arrays, the rest as float (int for ``sample_index``)."""
    with open(path, newline="") as f:
        text = f.read()
    if not text.strip():
        raise ValueError(f"{path}: empty sweep file")
    return columns_from_csv_text(text)
