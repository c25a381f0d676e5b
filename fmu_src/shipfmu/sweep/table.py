"""The sweep's tidy table: one row per run (run, run_id, [sample,] parameters, metrics, status,
error, wall_time_s, worker), written as CSV while the sweep runs (so an interrupted sweep can resume)
and, at the end, rewritten in run order and converted to Parquet when pyarrow is installed.

Cells are text: floats as Python's shortest round-trip repr, so a row read back and written
again is byte-identical, and a resumed table equals one computed in a single go.

A file is only ever replaced when it is an earlier file of the same kind (shipfmu.tools.files.check_output):
the table when its header says so, the .parquet twin when its columns do, the lock when it starts
"shipfmu sweep"; any other file (an empty one, a symbolic link) at any of those paths is refused. One sweep at a time writes a table: it
holds an exclusive lock on `<table>.lock` (fcntl.flock; the kernel drops it when the process
ends, even killed), and a second writer is refused while the first runs.
"""
from __future__ import annotations

import csv
import json
import math
import numbers
import os
import socket
import tempfile
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Sequence

from .spec import SpecError

STATUSES = ("ok", "failed")
_TEXT_COLUMNS = ("run_id", "status", "error", "worker")  # never let Parquet guess a type for these
_HEAD, _TAIL = ["run", "run_id"], ["status", "error", "wall_time_s", "worker"]
_UMASK = os.umask(0o022)
os.umask(_UMASK)


class OutputBusy(SpecError):
    """Another sweep is writing the same table."""


def is_sweep_header(header: Sequence[str]) -> bool:
    """Whether `header` is the header of a sweep table (see `columns`)."""
    return list(header[:2]) == _HEAD and list(header[-4:]) == _TAIL and len(header) >= 6


def _is_table(path: Path) -> bool:
    """The file's first line is a sweep table's header (see `columns`)."""
    from ..tools.files import head
    text = head(path, 1 << 16).split(b"\n", 1)[0].decode("utf-8")
    return is_sweep_header(next(csv.reader([text]), []))


def _is_table_parquet(path: Path) -> bool:
    """A Parquet file whose columns are a sweep table's."""
    from ..tools.files import head
    if head(path, 4) != b"PAR1":
        return False
    import pyarrow.parquet as pq
    return is_sweep_header(pq.read_schema(path).names)


def _is_lock(path: Path) -> bool:
    from ..tools.files import head
    return head(path, len(LOCK_TEXT)) == LOCK_TEXT.encode()


#: what a sweep writes, each recognised by its content (shipfmu.tools.files.check_output): the table (CSV),
#: its Parquet twin and its lock; a file of one kind never replaces a file of another
TABLE_KIND = "a sweep table (its first line is not a sweep table's header)"
PARQUET_KIND = "a sweep table's Parquet (pass --no-parquet to write the CSV only)"
LOCK_KIND = "a sweep lock (it does not start 'shipfmu sweep')"
LOCK_TEXT = "shipfmu sweep"


def _refuse(path: Path, option: str, name: str, earlier, inputs=()) -> None:
    from ..tools.files import Kind, OutputRefused, check_output as check
    try:
        check(path, option, Kind(name, earlier), inputs=inputs)
    except OutputRefused as e:
        raise SpecError(str(e)) from None


def check_output(path: Path, inputs=()) -> None:
    """Refuse (SpecError) an output path that holds something other than a sweep table: a
    directory, a symbolic link, an empty file, a CSV of other columns, any other file (or one of
    `inputs`: (path, "the FMU")). A .parquet path is refused too: the table is CSV and its Parquet
    twin is written beside it, at that very name. Missing: fine."""
    path = Path(path)
    if path.suffix.lower() == ".parquet":
        raise SpecError(f"-o {path}: the table is CSV, with its Parquet twin written beside it as "
                        f"{path.with_suffix('.parquet').name}; give -o {path.with_suffix('.csv')}")
    _refuse(path, "-o", TABLE_KIND, _is_table, inputs)


def check_parquet_twin(path: Path, inputs=()) -> None:
    """Refuse a .parquet twin path that holds something other than a sweep table's Parquet."""
    _refuse(Path(path), "-o's Parquet twin", PARQUET_KIND, _is_table_parquet, inputs)


def check_lock(path: Path) -> None:
    """Refuse a lock path that holds something other than a sweep's lock (an empty file too)."""
    _refuse(Path(path), "-o's lock file", LOCK_KIND, _is_lock)


class TableLock:
    """Exclusive lock of one table for the life of a sweep: `<table>.lock`, holding the holder's
    host and pid (for the message a second writer gets), removed when released."""

    def __init__(self, table: Path):
        self.table = Path(table)
        self.path = self.table.with_name(self.table.name + ".lock")
        self._fd: Optional[int] = None

    def acquire(self) -> "TableLock":
        check_lock(self.path)  # a file of ours, or none: a symlink or anyone else's file is never used
        self.path.parent.mkdir(parents=True, exist_ok=True)
        flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0)
        while True:
            try:
                fd = os.open(self.path, flags, 0o644)
            except OSError as e:
                raise SpecError(f"cannot create the lock file {self.path} ({e.strerror or e})") from e
            try:
                _lock(fd)
            except OSError:
                holder = os.read(fd, 200).decode("utf-8", "replace").strip() or "another process"
                os.close(fd)
                raise OutputBusy(f"{self.table} is being written by another sweep ({holder}, lock {self.path}); "
                                 "wait for it to end or choose another output (-o)") from None
            # the previous holder may have removed the file between our open and our lock: retry on the new one
            try:
                same = os.stat(self.path, follow_symlinks=False).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if not same:
                os.close(fd)
                continue
            text = os.read(fd, 200).decode("utf-8", "replace")
            # (empty: just created, here or by a sweep that has not locked it yet; check_lock refused
            # an empty file that was there before)
            if text and not text.startswith(LOCK_TEXT):
                os.close(fd)
                raise SpecError(f"{self.path} exists and is not a sweep lock; refusing to use it (move it)")
            os.lseek(fd, 0, os.SEEK_SET)
            os.ftruncate(fd, 0)
            os.write(fd, f"{LOCK_TEXT}, pid {os.getpid()} on {socket.gethostname()}".encode())
            self._fd = fd
            return self

    def release(self) -> None:
        if self._fd is None:
            return
        try:
            os.unlink(self.path)  # while still locked: a waiting writer re-opens the path, not this inode
        except OSError:
            pass
        os.close(self._fd)
        self._fd = None

    def __enter__(self) -> "TableLock":
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


def _lock(fd: int) -> None:
    """Non-blocking exclusive lock on an open file (OSError when another process holds it)."""
    try:
        import fcntl
    except ImportError:  # Windows
        import msvcrt
        msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        return
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)


def _temp_beside(path: Path):
    """A new, private temporary file next to `path` (never a predictable name that could be a
    symlink planted there): (file object, its path)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    if hasattr(os, "fchmod"):
        os.fchmod(fd, 0o666 & ~_UMASK)  # the table gets the permissions of any new file, not mkstemp's 0600
    return os.fdopen(fd, "w", newline="", encoding="utf-8"), Path(tmp)


def columns(parameters: Sequence[str], metrics: Sequence[str], sampled: bool = False) -> list:
    """Table columns; `sample` (the random draw's index) only in sweeps with random parameters."""
    return ["run", "run_id", *(["sample"] if sampled else []), *parameters, *metrics,
            "status", "error", "wall_time_s", "worker"]


def to_python(v: Any) -> Any:
    """A metric or parameter value as a plain Python scalar (numpy scalars too); lists and
    dicts as JSON text, so that every cell of the table is a scalar."""
    if v is None or isinstance(v, (str, bool)):
        return v
    if hasattr(v, "item") and not hasattr(v, "__len__"):  # numpy scalar
        v = v.item()
    if isinstance(v, bool):
        return v
    if isinstance(v, numbers.Integral):
        return int(v)
    if isinstance(v, numbers.Real):
        return float(v)
    if hasattr(v, "tolist"):
        v = v.tolist()
    return json.dumps(v, default=lambda o: o.item() if hasattr(o, "item") else str(o))


def cell(v: Any) -> str:
    """Text of one cell: '' for missing, repr for floats (exact round trip)."""
    v = to_python(v)
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def parse(text: str) -> Any:
    """Inverse of `cell` for reading a table: '' -> None, True/False, numbers -> int/float, else the text."""
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return text


def read_rows(path: Path) -> tuple:
    """Complete rows of an existing table: ({run_id: row dict of text}, header, dropped count).

    A row cut short by an interrupted write, or with an unknown status, is dropped (it reruns).
    """
    rows, dropped = {}, 0
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            return rows, [], 0
        for values in reader:
            if len(values) != len(header):
                dropped += 1
                continue
            row = dict(zip(header, values))
            if row.get("status") not in STATUSES or not row.get("run_id"):
                dropped += 1
                continue
            rows[row["run_id"]] = row
    return rows, header, dropped


class TableWriter:
    """Appends rows to the CSV as runs finish (flushed each time, so an interrupted sweep keeps
    them); `finish` rewrites the file in run order and writes the Parquet twin."""

    def __init__(self, path: Path, cols: Sequence[str], keep: Iterable[Mapping[str, str]] = ()):
        self.path, self.cols = Path(path), list(cols)
        self.rows = {r["run_id"]: dict(r) for r in keep}
        self._f = None  # the file is rewritten at the first row (or at finish): a sweep that fails to start
        #                 (its cluster, its scheduler) leaves the table as it was, also under --fresh

    @property
    def opened(self) -> bool:
        return self._f is not None

    def _open(self) -> None:
        if self._f is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._rewrite(self.rows.values())
            self._f = open(self.path, "a", newline="", encoding="utf-8")
            self._w = csv.writer(self._f)

    def _rewrite(self, rows: Iterable[Mapping[str, str]]) -> None:
        f, tmp = _temp_beside(self.path)
        try:
            with f:
                w = csv.writer(f)
                w.writerow(self.cols)
                for r in sorted(rows, key=lambda r: int(r["run"])):
                    w.writerow([r.get(c, "") for c in self.cols])
            os.replace(tmp, self.path)  # atomic: a crash leaves the old table or the new one, never half
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise

    def add(self, row: Mapping[str, Any]) -> None:
        self._open()
        text = {c: cell(row.get(c)) for c in self.cols}
        self.rows[text["run_id"]] = text
        self._w.writerow([text[c] for c in self.cols])
        self._f.flush()

    def finish(self, parquet: Optional[bool] = None) -> Optional[Path]:
        """Rewrite the CSV sorted by run; write <name>.parquet if pyarrow is there (or when
        parquet is True, which then requires it). Returns the Parquet path or None."""
        self._open()
        self.close()
        self._rewrite(self.rows.values())
        if parquet is False:
            return None
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            if parquet:
                raise
            return None
        return write_parquet(self.path, self.path.with_suffix(".parquet"))

    def close(self) -> None:
        if self._f is not None and not self._f.closed:
            self._f.close()


def write_parquet(csv_path: Path, out: Path) -> Path:
    """The CSV table as Parquet (types inferred by pyarrow; id, status, error, worker as text)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq
    with open(csv_path, newline="", encoding="utf-8") as f:
        header = next(csv.reader(f))
    text = {c: pa.string() for c in header if c in _TEXT_COLUMNS}
    # only '' is missing: 'nan' stays a float NaN and a text cell 'NA' stays text
    opts = pacsv.ConvertOptions(column_types=text, null_values=[""], strings_can_be_null=True)
    table = pacsv.read_csv(csv_path, convert_options=opts)
    f, tmp = _temp_beside(out)
    f.close()
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return out


def read_table(path) -> list:
    """A sweep table (CSV) as a list of dicts with numbers parsed (missing cells None)."""
    with open(path, newline="", encoding="utf-8") as f:
        return [{k: (v or None) if k in _TEXT_COLUMNS else parse(v) for k, v in r.items()} for r in csv.DictReader(f)]


def finite(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
