"""Output paths, checked before any work: the one check behind every file and folder a command
writes (``run --out`` and ``--nesc-csv``, ``batch --out``, a campaign's folder, ``turbulence
--out``, ``export-fmu -o``, ``takeoff-study --out``; ``serve --socket``'s folder has its own,
stricter rule in :mod:`bmfcp.boundary.server`).

:func:`check_writable` refuses, as an :class:`~bmfcp.params.errors.InputError` naming the
option, the path and what is allowed, a path that

* is empty, holds a NUL byte, has a name longer than the file system takes (``NAME_MAX``, 255
  bytes on Linux) or is longer than ``PATH_MAX`` (4096 bytes);
* lies in ``/proc`` or ``/sys`` (the kernel's interfaces, not storage: a write there fails or,
  worse, changes a kernel setting; refused whatever symbolic links lead there);
* is a folder where a file is asked for (or a file where a folder is), or an existing file that
  is not a regular file (a FIFO would block the writer, a device would take the bytes),
  ``/dev/null`` excepted;
* lies under a regular file (``afile/x.csv``: ``NotADirectoryError`` at the end otherwise);
* cannot be written: the nearest folder that exists (the file's own, or the one in which the
  missing folders would be created) is proved writable by creating and removing a temporary
  file in it.

It creates nothing (the missing folders are made when the output is written, or by
:func:`bmfcp.boundary.runner.prepare_out_dir`, which uses this check first).
"""
from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from bmfcp.params.errors import InputError

#: the kernel's pseudo file systems: never an output place
FORBIDDEN_ROOTS = ("/proc", "/sys")
#: Linux's limits (limits.h), used where the file system cannot be asked
NAME_MAX, PATH_MAX = 255, 4096


def _under(p: str, roots) -> str | None:
    for r in roots:
        if p == r or p.startswith(r + os.sep):
            return r
    return None


def _nearest_existing(p: Path) -> Path:
    while not os.path.lexists(p) and p != p.parent:
        p = p.parent
    return p


def check_writable(path, *, field: str, kind: str = "file", what: str | None = None) -> Path:
    """Check that ``path`` can be written as a ``kind`` (``"file"`` or ``"folder"``) before any
    work (module doc); returns it as a :class:`~pathlib.Path`. ``field``: the option or argument
    to name; ``what``: the output's name in the message (default "the output file/folder")."""
    what = what or f"the output {kind}"
    allowed = (f"a path where {what} can be written: in a folder that exists (or can be created in a "
               "writable folder), not in /proc or /sys, not under a file")
    text = os.fspath(path) if isinstance(path, (str, os.PathLike)) else None
    if not isinstance(text, str) or not text.strip():
        raise InputError(f"empty: no path for {what}", field=field, value=text if text is not None else path,
                         allowed=allowed)
    if "\0" in text:
        raise InputError("the path holds a NUL byte", field=field, value=text, allowed=allowed)
    p = Path(text)
    absolute = os.path.abspath(text)
    for form in (absolute, os.path.realpath(text)):
        root = _under(form, FORBIDDEN_ROOTS)
        if root is not None:
            raise InputError(f"{root} is the kernel's interface, not a place for {what}", field=field, value=text,
                             allowed=allowed)
    if len(os.fsencode(absolute)) >= PATH_MAX:
        raise InputError("the path is too long", field=field, value=text, allowed=f"{allowed}; under {PATH_MAX} bytes")
    base = _nearest_existing(Path(absolute))
    try:
        name_max = os.pathconf(base if base.is_dir() else base.parent, "PC_NAME_MAX") or NAME_MAX
    except (OSError, ValueError):
        name_max = NAME_MAX
    for part in Path(absolute).parts:
        if len(os.fsencode(part)) > name_max:
            raise InputError(f"a name in the path is longer than the file system takes ({name_max} bytes)",
                             field=field, value=text, allowed=allowed)
    if os.path.lexists(p):
        try:
            st = os.stat(p)
        except OSError as e:                    # a dangling link, a loop
            raise InputError(f"cannot use the path: {e.strerror or e}", field=field, value=text,
                             allowed=allowed) from None
        if kind == "file":
            if stat.S_ISDIR(st.st_mode):
                raise InputError(f"is a folder, not a file (for {what})", field=field, value=text, allowed=allowed)
            if not stat.S_ISREG(st.st_mode) and absolute != os.devnull:
                raise InputError(f"exists and is not a regular file (for {what})", field=field, value=text,
                                 allowed=allowed)
            if not os.access(p, os.W_OK):
                raise InputError("the file exists and cannot be written", field=field, value=text, allowed=allowed)
        elif not stat.S_ISDIR(st.st_mode):
            raise InputError(f"exists and is not a folder (for {what})", field=field, value=text, allowed=allowed)
    folder = Path(absolute) if kind == "folder" else Path(absolute).parent
    base = _nearest_existing(folder)
    if not base.is_dir():
        raise InputError(f"lies under {base}, which is not a folder", field=field, value=text,
                         allowed=allowed)
    if absolute == os.devnull:
        return p
    try:
        fd, tmp = tempfile.mkstemp(prefix=".bmfcp-write-test-", dir=base)
        os.close(fd)
        os.remove(tmp)
    except OSError as e:
        where = "its folder" if base == folder else f"{base} (where its folders would be created)"
        raise InputError(f"cannot write in {where}: {e.strerror or e}", field=field, value=text,
                         allowed=allowed) from None
    return p


__all__ = ["check_writable", "FORBIDDEN_ROOTS"]
