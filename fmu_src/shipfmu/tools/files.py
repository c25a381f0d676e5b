"""The tools' files: one bounded reader for every data file a tool reads, one rule for every file it writes.

Reading (`read_bytes`, `read_text`, `load_toml`, `load_json`): a sweep spec, a bench scenario, an earlier
--stats-json summary are data the user points at, so a read must end and its errors must be one line.
Only a regular file is read (a FIFO would hang the read, /dev/zero never end, a directory is no data),
opened without blocking and checked on the open descriptor; at most `limit` bytes; UTF-8 text; a parsed
document nested at most MAX_DEPTH deep (and the parser's own RecursionError caught). DataFileError says
why in a few words, without the path: the caller names the file and the option or key.

Writing (`check_output`): a tool replaces a file only when it is new or an earlier output of the same
kind (`Kind`), recognised by its content, never by its name: a record's header line, a summary's JSON
keys, a PNG's tEXt "Software" key (`png_metadata`), a report's title line, a sweep table's columns. An
empty file is refused too: nothing of ours is ever empty (each kind starts with its header, title or
signature), while an empty file can mean something by being there (a lock, a flag, an __init__.py).
A symbolic link at an output path is refused, dangling or not: it is never followed. An input of the run
(the FMU, the scenario, the spec) and another output of the same run are refused by name. Each refusal
is an OutputRefused naming the option and the path, raised before anything runs.
"""
from __future__ import annotations

import json
import os
import stat
import sys
from pathlib import Path
from typing import Any

from ..outputs import Kind, OutputRefused, check_output, same_file  # noqa: F401 (the output rule, re-exported)

#: the largest data file read unless the caller says otherwise (a 1000-ship scenario is about 0.3 MB)
MAX_BYTES = 4_000_000
#: the deepest nesting of lists and tables a data file may have (the tools' files need 3 or 4)
MAX_DEPTH = 32
#: what `png_metadata` writes as the PNG's "Software" text and `is_our_png` looks for
SOFTWARE = "shipfmu"


class DataFileError(ValueError):
    """A data file that cannot be read as asked; the message says why (without the path)."""





def _size(n: int) -> str:
    return f"{n / 1e6:g} MB" if n >= 1_000_000 else f"{n} bytes"


def read_bytes(path, limit: int = MAX_BYTES) -> bytes:
    """The bytes of the regular file at `path`, at most `limit` of them (DataFileError otherwise).

    Opened with O_NONBLOCK and checked with fstat on the descriptor, so that a FIFO is refused
    instead of hanging the open or the read, and a file swapped after a check is not read."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise DataFileError("no such file") from None
    except IsADirectoryError:
        raise DataFileError("not a regular file (a directory)") from None
    except OSError as e:
        raise DataFileError((e.strerror or str(e)).lower()) from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = ("a directory" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode)
                    else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else "a socket")
            raise DataFileError(f"not a regular file ({kind})")
        if st.st_size > limit:
            raise DataFileError(f"larger than {_size(limit)}")
        chunks, n = [], 0
        while n <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - n))
            if not chunk:
                break
            chunks.append(chunk)
            n += len(chunk)
    except OSError as e:
        raise DataFileError((e.strerror or str(e)).lower()) from None
    finally:
        os.close(fd)
    if n > limit:  # it grew while read
        raise DataFileError(f"larger than {_size(limit)}")
    return b"".join(chunks)


def read_text(path, limit: int = MAX_BYTES) -> str:
    """`read_bytes` decoded as UTF-8 (DataFileError "not UTF-8 text")."""
    try:
        return read_bytes(path, limit).decode("utf-8")
    except UnicodeDecodeError as e:
        raise DataFileError(f"not UTF-8 text (byte {e.start})") from None


def depth(doc: Any) -> int:
    """How deeply lists and dicts nest in `doc` (a scalar 0, [1] 1), without recursion."""
    deepest, todo = 0, [(doc, 1)]
    while todo:
        v, d = todo.pop()
        items = v.values() if isinstance(v, dict) else v if isinstance(v, list) else None
        if items is None:
            continue
        deepest = max(deepest, d)
        todo.extend((x, d + 1) for x in items)
    return deepest


def _shallow(doc: Any, max_depth: int) -> Any:
    if depth(doc) > max_depth:
        raise DataFileError(f"arrays or tables nested too deeply (more than {max_depth} levels)")
    return doc


def load_toml(path, limit: int = MAX_BYTES, max_depth: int = MAX_DEPTH) -> dict:
    """The TOML file at `path` as a dict, read by `read_text` (DataFileError for any failure)."""
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - the same parser, packaged for older Pythons
        import tomli as tomllib
    text = read_text(path, limit)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise DataFileError(f"not valid TOML: {e}") from None
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise DataFileError("not valid TOML here: arrays or tables nested too deeply") from None
    return _shallow(doc, max_depth)


def load_json(path, limit: int = MAX_BYTES, max_depth: int = MAX_DEPTH) -> Any:
    """The JSON file at `path`, read by `read_text` (DataFileError for any failure)."""
    text = read_text(path, limit)
    try:
        doc = json.loads(text)
    except ValueError as e:
        raise DataFileError(f"not valid JSON: {e}") from None
    except RecursionError:
        raise DataFileError("not valid JSON here: arrays or objects nested too deeply") from None
    return _shallow(doc, max_depth)


# --- outputs ------------------------------------------------------------------------------------




def head(path, n: int) -> bytes:
    """The first `n` bytes of the regular file at `path` (fewer if it is shorter), read without blocking."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
    fd = os.open(path, flags)
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise DataFileError("not a regular file")
        return os.read(fd, n)
    finally:
        os.close(fd)


def first_line(path, n: int = 1 << 12) -> str:
    """The file's first line (of its first `n` bytes), without the line end, as text (bad bytes replaced)."""
    return head(path, n).split(b"\n", 1)[0].rstrip(b"\r").decode("utf-8", "replace")


# --- PNGs: written with our signature, recognised by it ----------------------------------------

def png_metadata() -> dict:
    """matplotlib's savefig(metadata=...) for a PNG of ours: tEXt Software = "shipfmu VERSION" (what
    `is_our_png` recognises: a PNG without it, a photo or another program's plot, is never replaced)."""
    from .. import __version__
    return {"Software": f"{SOFTWARE} {__version__}"}


#: how far into a PNG its text chunks are looked for (matplotlib writes them before the image data)
PNG_HEAD = 1 << 16


def png_text(path) -> dict:
    """The tEXt chunks (key -> text) before the image data of the PNG at `path` ({} for no PNG)."""
    data = head(path, PNG_HEAD)
    if not data.startswith(b"\x89PNG\r\n\x1a\n"):
        return {}
    out, i = {}, 8
    while i + 8 <= len(data):
        n, typ = int.from_bytes(data[i:i + 4], "big"), data[i + 4:i + 8]
        if typ in (b"IDAT", b"IEND") or i + 12 + n > len(data):
            break
        if typ == b"tEXt":
            key, _, text = data[i + 8:i + 8 + n].partition(b"\0")
            out[key.decode("latin-1")] = text.decode("latin-1")
        i += 12 + n
    return out


def is_our_png(path) -> bool:
    """Whether the file is a PNG that one of the tools wrote (tEXt Software "shipfmu ...")."""
    return png_text(path).get("Software", "").startswith(SOFTWARE + " ")


PNG = Kind("a PNG written by shipfmu (no tEXt Software \"shipfmu ...\" in it)", is_our_png)
