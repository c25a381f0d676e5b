"""The output rule every tool and builder follows (one place, below the layers: shipfmu.fmu may import it,
shipfmu.tools.files re-exports it): a tool overwrites only an earlier output of its own kind, never an input, a
link, a directory or an empty file."""
from __future__ import annotations

import os
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable


class OutputRefused(ValueError):
    """An output path a tool may not write: one line naming the option, the path and why."""


@dataclass(frozen=True)
class Kind:
    """A kind of output: `name` says in a refusal what the file is not ("a bench record (its first line is
    not the record header)"); `earlier(path)` tells by the file's content whether it is one (it may raise
    DataFileError or OSError, which count as no)."""

    name: str
    earlier: Callable[[Path], bool]


def same_file(a, b) -> bool:
    """Whether paths `a` and `b` name one file (also by another name: a/../b, a hard link)."""
    a, b = Path(a), Path(b)
    try:
        return a.resolve() == b.resolve() or a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def check_output(path, option: str, kind: Kind, inputs: Iterable = (), others: Iterable = (),
                 devices: bool = False) -> None:
    """Refuse (OutputRefused "OPTION PATH: why") an output path the run may not write: a symbolic link, a
    directory, anything but a regular file (unless `devices`: a FIFO or a character device such as
    /dev/null, where nothing is replaced), an input of the run (`inputs`: (path, "the FMU")), another output
    of it (`others`: (path, "the --record file")), an empty file or a file that `kind` does not recognise as
    an earlier output of its own kind. A new path, or an earlier output of the kind, passes."""
    path = Path(path)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        st = None
    except OSError as e:
        raise OutputRefused(f"{option} {path}: {e.strerror or e}") from None
    if st is not None and stat.S_ISLNK(st.st_mode):
        target = os.readlink(path)
        raise OutputRefused(f"{option} {path}: is a symbolic link (to {target}{'' if path.exists() else ', dangling'}); "
                            "an output is never written through one: give the real path")
    if st is not None and devices and (stat.S_ISFIFO(st.st_mode) or stat.S_ISCHR(st.st_mode)):
        return  # /dev/null, a pipe: nothing is replaced (and several outputs may share it)
    for other, what in (*inputs, *others):
        if other is not None and same_file(path, other):
            raise OutputRefused(f"{option} {path}: is {what}; refusing to overwrite it")
    if st is None:
        return
    if stat.S_ISDIR(st.st_mode):
        raise OutputRefused(f"{option} {path}: is a directory, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise OutputRefused(f"{option} {path}: exists and is not a regular file; refusing to replace it")
    if st.st_size == 0:
        raise OutputRefused(f"{option} {path}: exists and is empty, not {kind.name.split(' (')[0]} (an output of "
                            "ours is never empty); refusing to overwrite it (remove it or choose another path)")
    try:
        ok = kind.earlier(path)
    except (OSError, ValueError):  # a DataFileError is a ValueError
        ok = False
    if not ok:
        raise OutputRefused(f"{option} {path}: exists and is not {kind.name}; refusing to overwrite it "
                            "(remove it or choose another path)")
