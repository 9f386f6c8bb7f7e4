"""File output: every file plgafit writes appears whole or not at all, and never over an input.

The bytes go to a temporary file in the target's own folder (so the final rename stays on one
file system), are flushed to disk, and the file is then renamed over the target with
:func:`os.replace`. On any error the temporary file is removed and the target is untouched.

Inputs are protected (BAD_INPUTS.md O4, O5). Inside :func:`protect_inputs` (the CLI runs every
command in it, with the files and folders it reads) an output is refused, before anything is
written, when it

* is one of the input files, under any name (a symlink or a hard link to it included);
* is an existing file inside an input folder that plgafit did not write (:func:`is_own_output`):
  a measurement, or any other file of the user's;
* is a folder, or lies in a folder that does not exist.

A symlink given as an output is written *through*: the file it points to is replaced and the
link stays a link. Every error names the path the user gave, never the temporary file.

Each text file plgafit writes carries :data:`MARKER` in its first lines (JSON documents carry
a ``"schema"`` or ``"format"`` of ``"plgafit...."`` instead, PNG figures the marker in their
metadata), so that a re-run over a folder that holds its own earlier outputs recognises and
skips them.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from plgafit.errors import OutputError

__all__ = ["MARKER", "check_output", "is_own_output", "protect_inputs", "write_all_atomic",
           "write_bytes_atomic", "write_text_atomic"]

#: The phrase in the first lines of every text file (and PNG metadata) plgafit writes.
MARKER = "written by plgafit"
_HEAD = 4096
_OWN_JSON = (b'"schema": "plgafit.', b'"schema":"plgafit.', b'"format": "plgafit.',
             b'"format":"plgafit.')

#: (protected files as (st_dev, st_ino), protected folders resolved) of the running command.
_GUARD: contextvars.ContextVar[tuple[frozenset, tuple[Path, ...]]] = contextvars.ContextVar(
    "plgafit_output_guard", default=(frozenset(), ()))


def is_own_output(path: str | os.PathLike) -> bool:
    """True when the file at ``path`` was written by plgafit (its marker or its JSON schema)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(_HEAD)
    except OSError:
        return False
    return MARKER.encode() in head or any(tag in head for tag in _OWN_JSON)


def _identity(path: Path) -> tuple[int, int] | None:
    try:
        st = path.stat()
    except OSError:
        return None
    return st.st_dev, st.st_ino


@contextlib.contextmanager
def protect_inputs(paths: Iterable[str | os.PathLike]) -> Iterator[None]:
    """Within the block, refuse outputs that would replace one of ``paths`` (module docstring).

    ``paths`` are the files and folders a command reads.
    """
    files, folders = set(), []
    for p in paths:
        p = Path(p)
        if p.is_dir():
            folders.append(p.resolve())
        else:
            ident = _identity(p)
            if ident is not None:
                files.add(ident)
    token = _GUARD.set((frozenset(files), tuple(folders)))
    try:
        yield
    finally:
        _GUARD.reset(token)


def check_output(path: str | os.PathLike) -> Path:
    """The file an output to ``path`` will replace or create, or :class:`OutputError`.

    Symlinks are followed (the output is written through them).
    """
    given = Path(path)
    target = given.resolve()
    if target.is_dir():
        raise OutputError(f"{given}: is a folder; an output file name was expected")
    if not target.parent.is_dir():
        raise OutputError(f"{given}: the folder {target.parent} does not exist")
    files, folders = _GUARD.get()
    ident = _identity(target)
    if ident is not None and ident in files:
        raise OutputError(f"{given}: is one of this command's inputs; refusing to write over "
                          "it (choose another output name)")
    if ident is not None and any(f == target.parent or f in target.parents for f in folders) \
            and not is_own_output(target):
        raise OutputError(f"{given}: is a file in an input folder that plgafit did not write; "
                          "refusing to write over it (choose another output name)")
    return target


def write_all_atomic(items: Iterable[tuple[str | os.PathLike, bytes]]) -> list[Path]:
    """Write several files all or none: every target is checked, then every temporary file
    written, then all are renamed into place. Returns the paths as given."""
    items = list(items)
    targets = [check_output(path) for path, _ in items]
    if len({t for t in targets}) < len(targets):
        raise OutputError("two outputs of this command would go to the same file: "
                          + ", ".join(str(p) for p, _ in items))
    temps: list[tuple[str, Path, str | os.PathLike]] = []
    try:
        for (path, data), target in zip(items, targets, strict=True):
            try:
                fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.",
                                           suffix=".tmp")
            except OSError as exc:
                raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from None
            temps.append((tmp, target, path))
            try:
                # mkstemp makes the file private (0600): give it the mode a plain open()
                # would, or keep the mode of the file it replaces
                try:
                    mode = target.stat().st_mode & 0o7777
                except FileNotFoundError:
                    umask = os.umask(0o022)
                    os.umask(umask)
                    mode = 0o666 & ~umask
                os.fchmod(fd, mode)
                with os.fdopen(fd, "wb") as fh:
                    fh.write(data)
                    fh.flush()
                    os.fsync(fh.fileno())
            except OSError as exc:
                raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from None
        for tmp, target, path in temps:
            try:
                os.replace(tmp, target)
            except OSError as exc:
                raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from None
    finally:
        for tmp, _, _ in temps:
            Path(tmp).unlink(missing_ok=True)
    return [Path(path) for path, _ in items]


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically, after :func:`check_output`; returns the path."""
    return write_all_atomic([(path, data)])[0]


def write_text_atomic(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` (newlines as given) to ``path`` atomically; returns the path."""
    return write_bytes_atomic(path, text.encode(encoding))
