"""Atomic file writes: every file acs writes goes through here.

A file is written to a temporary file in the same folder (``.<name>.tmp-XXXXXX``), flushed,
``fsync``-ed and renamed over the target: a reader sees either the old file or the complete
new one, never a truncated one. The rename replaces the entry at the path itself: a symbolic link
found there is replaced, never followed. On any failure (a full disk, an unwritable folder, a target that
is a folder) the temporary file is removed, the target is left as it was, and an
`OutputError` names the file and the cause (the command line prints it as one line and
exits with code 2).

>>> from acs.io import atomic_write_text
>>> atomic_write_text("out/notes.txt", "hello\\n")  # doctest: +SKIP

Figures and arrays are rendered into memory first (`save_figure`, `savez`), so a
failure while rendering never touches the disk either.
"""
from __future__ import annotations

import contextlib
import errno
import io
import os
import stat
import tempfile
from pathlib import Path
from typing import IO, Any, Iterator

import numpy as np

from .errors import AcsError

__all__ = ["OutputError", "atomic_write_bytes", "atomic_write_text", "atomic_open", "ensure_dir",
           "save_figure", "savez", "describe_os_error", "check_out_dir", "make_temp_dir"]


class OutputError(AcsError, OSError):
    """A file or folder acs was asked to write cannot be written (full disk, no permission, ...)."""


def describe_os_error(exc: OSError) -> str:
    """A short cause for ``exc``: ``no space left on device``, ``permission denied``, ..."""
    if exc.errno == errno.ENOSPC:
        return "no space left on device"
    if exc.errno == errno.EDQUOT:
        return "disk quota exceeded"
    if isinstance(exc, (FileExistsError, NotADirectoryError)):
        return "a file is in the way where a folder should be"
    if isinstance(exc, IsADirectoryError):
        return "it is a folder"
    return (exc.strerror or str(exc) or type(exc).__name__).lower()


def ensure_dir(folder: str | os.PathLike[str], what: str = "output") -> Path:
    """Create ``folder`` (and its parents) or raise `OutputError` naming it."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the {what} folder {folder}: {describe_os_error(exc)}") from None
    if not folder.is_dir():
        raise OutputError(f"cannot create the {what} folder {folder}: it exists and is not a folder")
    return folder


def check_out_dir(folder: str | os.PathLike[str], name: str = "--out") -> Path:
    """Refuse an output folder that is an existing file (``/dev/full``, ``README.md``) or lies under one."""
    folder = Path(folder)
    for p in (folder, *folder.parents):
        if p.exists():
            if not p.is_dir():
                what = "it" if p == folder else f"{p}"
                raise OutputError(f"{name} {folder}: {what} exists and is not a folder")
            break
    return folder


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w", *, encoding: str | None = "utf-8",
                newline: str | None = None) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path``; on a clean exit it is fsync-ed and renamed onto ``path``.

    The rename replaces whatever entry ``path`` is: a symbolic link there is replaced by the new
    file, and the file it pointed to is never written (a link in an output folder cannot redirect
    a write elsewhere).

    Parameters
    ----------
    path : path-like
        The file to (re)write; its folder is created.
    mode : {"w", "wb"}
        Text or binary.
    encoding, newline : str, optional
        As `open` (text mode only).

    Raises
    ------
    OutputError
        The folder or the file cannot be written; nothing is left behind and ``path`` is unchanged.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode: expected 'w' or 'wb', got {mode!r}")
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {describe_os_error(exc)}") from None
    try:
        st: os.stat_result | None = os.lstat(path)  # the entry itself: a symbolic link is never followed
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {describe_os_error(exc)}") from None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise OutputError(f"cannot write {path}: it is a folder")
    if st is not None and not (stat.S_ISREG(st.st_mode) or stat.S_ISLNK(st.st_mode)):
        raise OutputError(f"cannot write {path}: it is not a regular file")  # /dev/full, a FIFO: never renamed over
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.tmp-", dir=path.parent)
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {describe_os_error(exc)}") from None
    ok = False
    try:
        try:
            kwargs: dict[str, Any] = {} if "b" in mode else {"encoding": encoding, "newline": newline}
            with _open_temp(fd, mode, **kwargs) as fh:
                yield fh
                fh.flush()
                os.fsync(fh.fileno())
            _keep_mode(tmp)
            os.replace(tmp, path)
            ok = True
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {describe_os_error(exc)}") from None
    finally:
        if not ok:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    _fsync_dir(path.parent)


def _open_temp(fd: int, mode: str, **kwargs: Any) -> IO[Any]:
    """The file object over the temporary file's descriptor (a seam for the full-disk tests)."""
    return os.fdopen(fd, mode, **kwargs)


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


def _keep_mode(tmp: str) -> None:
    """mkstemp makes 0600 files; give the file the usual 0666 & ~umask."""
    os.chmod(tmp, 0o666 & ~_umask())


def make_temp_dir(parent: str | os.PathLike[str], prefix: str) -> Path:
    """A new folder ``<parent>/<prefix>XXXXXX`` with the mode of any new folder (0777 & ~umask).

    `tempfile.mkdtemp` makes it 0700; a folder that later takes the place of an output folder
    is given the mode `os.mkdir` would have given it.
    """
    folder = Path(tempfile.mkdtemp(prefix=prefix, dir=parent))
    try:
        os.chmod(folder, 0o777 & ~_umask())
    except OSError:
        os.rmdir(folder)
        raise
    return folder


def _fsync_dir(folder: Path) -> None:
    """Make the rename durable (best effort: not every file system lets a folder be fsync-ed)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temp + fsync + rename); returns the path."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def atomic_write_text(path: str | os.PathLike[str], text: str, *, encoding: str = "utf-8",
                      newline: str | None = None) -> Path:
    """Write ``text`` to ``path`` atomically (temp + fsync + rename); returns the path."""
    with atomic_open(path, "w", encoding=encoding, newline=newline) as fh:
        fh.write(text)
    return Path(path)


def save_figure(fig: Any, path: str | os.PathLike[str], **savefig_kwargs: Any) -> Path:
    """Render a matplotlib figure into memory (``fig.savefig``) and write it atomically."""
    buf = io.BytesIO()
    fmt = savefig_kwargs.pop("format", None) or (Path(path).suffix.lstrip(".").lower() or "png")
    fig.savefig(buf, format=fmt, **savefig_kwargs)
    return atomic_write_bytes(path, buf.getvalue())


def savez(path: str | os.PathLike[str], *, compressed: bool = True, **arrays: Any) -> Path:
    """``np.savez[_compressed]`` into memory, then an atomic write to ``path`` (``.npz`` kept as given)."""
    buf = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(buf, **arrays)
    return atomic_write_bytes(path, buf.getvalue())


def jsonable(x: Any) -> Any:
    """``x`` with numpy scalars/arrays, paths and other objects made JSON-serialisable (non-finite → str)."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        f = float(x)
        return f if np.isfinite(f) else str(f)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, (str, int, bool)) or x is None:
        return x
    return str(x)
