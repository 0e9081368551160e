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

from antenna_drake.outputs import files, locks
from antenna_drake.outputs.signals import signals_held
from antenna_drake.sweep.chunks import STATUSES
from antenna_drake.sweep.errors import SweepOutputError, SweepWriteError

FORMAT = "antenna-drake sweep parts 2"
MANIFEST = "manifest.jsonl"
_CHUNK_RE = re.compile(r"chunk-(\d{5,})-([0-9a-f]{12})\.csv")
#: Bytes per CSV cell assumed when checking the free space before a run (a lower estimate).
BYTES_PER_CELL = 8


def parts_dir(out: str | Path) -> Path:
    """Folder of the per-chunk files of the sweep writing ``out``."""
    out = Path(out)
    return out.with_name(out.name + ".parts")


def lock_path(out: str | Path) -> Path:
    return locks.lock_path(out)


def _why(e: OSError) -> str:
    return e.strerror or type(e).__name__


# ----------------------------------------------------------------------
# Writing and reading files (antenna_drake.outputs: one atomic writer, one lock)
# ----------------------------------------------------------------------
def AtomicFile(path: Path, durable: bool = True, replace: bool = True) -> files.AtomicFile:  # noqa: N802
    """:class:`antenna_drake.outputs.files.AtomicFile` whose write errors are :class:`SweepWriteError`."""
    return files.AtomicFile(path, durable=durable, replace=replace, error=SweepWriteError)


def write_file(path: Path, data: bytes, durable: bool = True) -> Path:
    f = AtomicFile(path, durable)
    f.write(data)
    return f.commit()


def read_store_file(path: Path) -> bytes | None:
    """The bytes of a store file when it is a regular file (never follows a link, never blocks on a FIFO).

    None when nothing is there; :class:`NotRegular` when something else is (a folder, a FIFO, a link).
    """
    st = files.lstat_or_none(path)
    if st is None:
        return None
    if not stat.S_ISREG(st.st_mode):
        raise NotRegular(path, st.st_mode)
    fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise NotRegular(path, st.st_mode)
        chunks: list[bytes] = []
        off = 0
        while True:
            b = os.pread(fd, 1 << 20, off)
            if not b:
                return b"".join(chunks)
            chunks.append(b)
            off += len(b)
    finally:
        os.close(fd)


class NotRegular(OSError):
    """A store path that is not a regular file (never read, replaced or removed)."""

    def __init__(self, path: Path, mode: int):
        super().__init__(f"{path} is {files.kind_of(mode)}, not a file antenna-drake wrote")
        self.path, self.kind = path, files.kind_of(mode)


# ----------------------------------------------------------------------
# Ownership and checks before any work
# ----------------------------------------------------------------------
def is_sweep_csv(path: Path) -> bool:
    """True when ``path`` is a regular file whose first line is a sweep CSV header."""
    head = files.read_regular_prefix(path, 65536)
    if head is None:
        return False
    first = head.split(b"\n", 1)[0] + (b"\n" if b"\n" in head else b"")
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
    return f"{n / 1e6:.4g} MB" if n >= 1e5 else f"{n / 1e3:.4g} kB"


def stored_chunk_bytes(out: Path) -> int:
    """Bytes of the chunk files already in ``out``'s parts folder (they need no new space on a resume)."""
    total = 0
    try:
        names = os.listdir(parts_dir(out))
    except OSError:
        return 0
    for n in names:
        st = files.lstat_or_none(parts_dir(out) / n) if _CHUNK_RE.fullmatch(n) else None
        if st is not None and stat.S_ISREG(st.st_mode):
            total += st.st_size
    return total


def check_free_space(out: Path, num_samples: int, num_columns: int, field: str = "out") -> None:
    """Refuse a run whose files surely do not fit on the disk of ``out`` (file systems reporting no size skip it).

    Needed: the chunk files still to write (the estimate for all of them minus the bytes of those already
    stored, which a resume reuses) and the merged file.
    """
    merged = num_samples * num_columns * BYTES_PER_CELL
    need = merged + max(0, merged - stored_chunk_bytes(out))
    try:
        v = os.statvfs(out.parent if out.parent.exists() else Path(os.path.abspath(out)).parent)
    except OSError:
        return
    free = v.f_bavail * v.f_frsize
    if v.f_blocks and need > free:
        shown = (_size(need), _size(free))
        if shown[0] == shown[1]:  # too close to tell apart when rounded
            shown = (f"{need} bytes", f"{free} bytes")
        raise SweepOutputError(field, f" {out}: the sweep needs at least {shown[0]} more (chunk files still to "
                                      f"write and the merged file) and {shown[1]} are free on that disk")


def make_parent(out: Path, field: str = "out") -> None:
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise SweepOutputError(field, f" {out}: cannot create the folder {out.parent} ({_why(e)})") from None


def OutputLock(out: Path, field: str = "out") -> locks.OutputLock:  # noqa: N802
    """The output's lock (:class:`antenna_drake.outputs.locks.OutputLock`), refusals as SweepOutputError."""
    return locks.OutputLock(out, field, holder="another sweep",
                            refuse=lambda detail, busy: SweepOutputError(field, f" {out}: {detail}"))


# ----------------------------------------------------------------------
# The parts folder
# ----------------------------------------------------------------------
def _looks_like_chunk(data: bytes) -> bool:
    """True when ``data`` is a chunk file's content: CSV rows of an integer sample index ... a status ..."""
    if not data or not data.endswith(b"\n"):
        return False
    try:
        rows = list(csv.reader(io.StringIO(data.decode("utf-8"))))
    except (UnicodeDecodeError, csv.Error):
        return False
    return all(r and r[0].isdigit() and any(c in STATUSES for c in r) and len(r) == len(rows[0]) for r in rows)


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
    lock : the output's lock; chunk files its killed previous holder put in place without recording them are
        removed (its ledger names them), and the new ones are noted in it before they are put in place.
    """

    def __init__(self, out: Path, header: dict, force: bool, notify: Callable[[str], None], field: str = "out",
                 lock: locks.OutputLock | None = None):
        self.out, self.dir = Path(out), parts_dir(out)
        self.header = {"format": FORMAT, **header}
        self.notify, self.field, self.lock = notify, field, lock
        self.records: dict[int, dict] = {}
        self._unrecorded: dict[str, bytes] = {}  # chunk files found without a manifest line
        self._journal_fd = -1
        st = files.lstat_or_none(self.dir)
        if st is not None and stat.S_ISDIR(st.st_mode):
            self._refuse_strangers()
            problem = self._load()
            if problem is None:
                self._forget_unrecorded_of_killed_run()
            elif not self._entries():
                self._discard()  # an empty folder (killed before its manifest was written): nothing to keep
            else:
                foreign = self._unrecognised()
                if MANIFEST in self._entries() and not self._manifest_recognised():
                    foreign.append(MANIFEST)  # damaged beyond recognition: it may not be antenna-drake's
                if not force or foreign:
                    extra = (f"; it also holds files antenna-drake did not write ({', '.join(sorted(foreign)[:3])}), "
                             "so it is never removed automatically" if foreign else "; pass --force to discard it")
                    raise SweepOutputError(field, f" {out}: {self.dir} {problem}{extra}")
                self.notify(f"discarding {self.dir} ({problem})")
                self._discard()
        if files.lstat_or_none(self.dir) is None:
            try:
                files.note_temporary(self.dir, "dir")
                self.dir.mkdir()
            except OSError as e:
                raise SweepOutputError(field, f" {out}: cannot create {self.dir} ({_why(e)})") from None
            try:
                self._rewrite_manifest()
            except SweepWriteError as e:
                self._discard()
                raise SweepOutputError(field, f" {out}: {e}") from None
        try:
            self._journal_fd = os.open(self.dir / MANIFEST, os.O_WRONLY | os.O_APPEND | os.O_NOFOLLOW | os.O_CLOEXEC)
            jst = os.fstat(self._journal_fd)
            if not stat.S_ISREG(jst.st_mode) or jst.st_nlink != 1:
                raise OSError(errno.EEXIST, "not a file of this store alone")
        except OSError as e:
            self.close()
            raise SweepOutputError(field, f" {out}: cannot write {self.dir / MANIFEST} ({_why(e)})") from None

    # -- what is in the folder ------------------------------------------------
    def _entries(self, exclude_manifest: bool = False) -> list[str]:
        return [n for n in os.listdir(self.dir) if not (exclude_manifest and n == MANIFEST)]

    def _refuse_strangers(self) -> None:
        """Refuse (before any work) a manifest or chunk name taken by something other than a regular file."""
        for n in self._entries():
            if n != MANIFEST and not _CHUNK_RE.fullmatch(n):
                continue
            st = files.lstat_or_none(self.dir / n)
            if st is not None and not stat.S_ISREG(st.st_mode):
                raise SweepOutputError(self.field, f" {self.out}: {self.dir / n} is {files.kind_of(st.st_mode)}, "
                                       "not a file antenna-drake wrote; it is never read, replaced or removed: "
                                       "remove it yourself or choose another --out")

    def _unrecognised(self) -> list[str]:
        """Entries that are neither the manifest nor, by their content, chunk files (never removed)."""
        out = []
        for n in self._entries(exclude_manifest=True):
            try:
                data = read_store_file(self.dir / n) if _CHUNK_RE.fullmatch(n) else None
            except OSError:
                data = None
            if data is None or not _looks_like_chunk(data):
                out.append(n)
        return out

    def _forget_unrecorded_of_killed_run(self) -> None:
        """Remove chunk files a killed run put in place but did not record (its lock's ledger names them)."""
        if self.lock is None:
            return
        recorded = {rec["file"] for rec in self.records.values()}
        for e in self.lock.stale_entries:
            p = e.get("chunk")
            if isinstance(p, str) and Path(p).parent == self.dir.absolute() and Path(p).name not in recorded:
                if files.remove_file_if(Path(p), lambda fd: True):
                    self.notify(f"removed {p}: a killed run wrote it without recording it")

    def _manifest_recognised(self) -> bool:
        """True when the manifest's first line is a sweep manifest header (of this or another sweep)."""
        try:
            data = read_store_file(self.dir / MANIFEST) or b""
            head = json.loads(data.split(b"\n", 1)[0].decode("utf-8"))
        except (OSError, ValueError, UnicodeDecodeError):
            return False
        return isinstance(head, dict) and head.get("format") == FORMAT

    def _discard(self) -> None:
        """Remove the manifest and the chunk files (recognised by their content), then the folder if empty."""
        strangers = set(self._unrecognised())
        for n in self._entries():
            if (n == MANIFEST and self._manifest_recognised()) or (_CHUNK_RE.fullmatch(n) and n not in strangers):
                files.remove_file_if(self.dir / n, lambda fd: True)
        self.records = {}
        try:
            self.dir.rmdir()
        except OSError:
            pass

    # -- manifest ---------------------------------------------------------
    def _load(self) -> str | None:
        """Read the manifest; a reason when it is missing, unreadable or of another sweep."""
        path = self.dir / MANIFEST
        try:
            data = read_store_file(path)
        except OSError as e:
            return f"has an unreadable manifest ({_why(e)})"
        if data is None:
            return "has no manifest (it was left by an older version or an interrupted start)"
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
                data = read_store_file(self.dir / name)
            except OSError as e:
                return f"unreadable ({_why(e)})"
            if data is None:
                return "missing"
        if len(data) != rec["bytes"] or hashlib.sha256(data).hexdigest() != rec["sha256"] or data.count(b"\n") != rows:
            return "damaged (size or checksum differs from the manifest)"
        return None

    def usable(self, index: int, chunk_id: str, rows: int) -> bool:
        """True when chunk ``index`` is finished and intact; a damaged one is forgotten (recomputed).

        A file at the chunk's name that the manifest does not record is refused (SweepOutputError, nothing
        replaced) unless it is a chunk file by its content; that one is replaced only by identical bytes
        (:meth:`add`): a chunk whose manifest line a crash tore.
        """
        name = self.chunk_name(index, chunk_id)
        if index not in self.records or self.records[index].get("file") != name:
            try:
                data = read_store_file(self.dir / name)
            except OSError:
                data = b""
            if data is not None and not _looks_like_chunk(data):
                raise SweepOutputError(self.field, f" {self.out}: {self.dir / name} has the name of a chunk file "
                                       "but is not one the store recorded; antenna-drake never replaces it: move "
                                       "it away or choose another --out")
            if data is not None:  # a chunk whose manifest line was lost: replaced only by the very same bytes
                self._unrecorded[name] = data
        why = self._check(index, name, rows)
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
        if name in self._unrecorded and self._unrecorded[name] != data:
            raise SweepOutputError(self.field, f" {self.out}: {self.dir / name} has the name of chunk {index} but "
                                   "other content than this sweep computed for it, and the store's manifest does not "
                                   "record it; it is not replaced: move it away or choose another --out")
        with signals_held():
            if self.lock is not None:
                self.lock.record({"chunk": str((self.dir / name).absolute())})
            write_file(self.dir / name, data, durable=False)  # the checksum catches a file torn by a crash
            try:
                os.write(self._journal_fd, line)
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
                    data = read_store_file(self.dir / name) or b""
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
        if self._journal_fd >= 0:
            try:
                os.close(self._journal_fd)
            except OSError:
                pass
            self._journal_fd = -1

    def journal_fileno(self) -> int:
        return self._journal_fd

    def remove(self) -> None:
        """Delete this store's files (the manifest and the chunks it records) and the folder; a folder holding
        other files is kept and reported."""
        self.close()
        recorded = {rec["file"] for rec in self.records.values()}
        for name in [*recorded, MANIFEST]:
            files.remove_file_if(self.dir / name, lambda fd: True)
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
