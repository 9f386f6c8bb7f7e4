"""Files in and out: every file plgafit writes appears whole or not at all, never over an input.

Writing (BAD_INPUTS.md O4-O7). The bytes of every output of a command go to temporary files
beside their targets, are flushed to disk, and are then renamed into place. Before the first
rename a journal (:data:`JOURNAL`) in each folder names the temporaries and their targets, and
it is marked committed once all of them are on disk: a run killed between two renames is
finished by the next write into that folder (the remaining renames), and one killed before the
commit is rolled back (its temporaries removed), so the outputs of one command appear together.
On any error the temporaries are removed and every target is untouched.

Inputs are protected. Inside :func:`protect_inputs` (the CLI runs every command in it, with the
files and folders it reads; :func:`add_inputs` and :func:`open_input` add what a command finds
later, such as a card's own input files) an output is refused, before anything is written, when it

* is one of the input files, or any file inside an input folder, under any name (a symlink or a
  hard link to it included: files are matched by device and inode);
* is an existing file inside an input folder that plgafit did not write (:func:`is_own_output`);
* is not a regular file (a device, a FIFO, a socket), is a folder, or lies in a folder that
  does not exist.

A symlink given as an output is written *through*: the file it points to is replaced and the
link stays a link. Every error names the path the user gave, never the temporary file.

Own outputs. Each folder plgafit writes into holds a manifest (:data:`MANIFEST`) of the files
it wrote there with their SHA-256. A file is plgafit's own when the manifest beside it lists it
with its present content, or when it is a JSON document whose top-level ``"schema"`` or
``"format"`` names a plgafit format (a card, a table, a design). A lab file that merely contains
the phrase :data:`MARKER` is still a lab file. Text outputs still carry :data:`MARKER` in their
first line, for people.

Reading (F15): :func:`open_input` opens only regular files (a FIFO is never waited on, a device
never read) and refuses one larger than the cap of what it is, before reading a byte.
"""

from __future__ import annotations

import contextlib
import contextvars
import hashlib
import json
import os
import secrets
import socket
import stat
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from plgafit.errors import OutputError, PlgafitError

__all__ = ["JOURNAL", "MANIFEST", "MARKER", "add_inputs", "check_output", "is_own_output",
           "open_input", "protect_inputs", "read_input", "write_all_atomic", "write_bytes_atomic",
           "write_text_atomic"]

#: The phrase in the first line of every text file (and PNG metadata) plgafit writes: for
#: people; plgafit itself recognises its outputs by :data:`MANIFEST`.
MARKER = "written by plgafit"
#: The manifest of plgafit's outputs in a folder: ``{"format": "plgafit.outputs", "files":
#: {name: sha256}}``.
MANIFEST = ".plgafit-outputs.json"
#: The journal of a write in progress in a folder, one per write (``{}`` is its id; removed
#: when the write is done).
JOURNAL = ".plgafit-journal.{}.json"
_OWN_FORMATS = ("plgafit.",)
#: Largest manifest, journal or own JSON document read to recognise an output, bytes.
_SMALL_CAP = 64 << 20
#: Inputs of a folder whose identities are recorded (a hard link to any of them is refused).
_FOLDER_FILES_MAX = 200_000


@dataclass
class _Guard:
    """The inputs of the running command: files as (st_dev, st_ino), folders resolved."""

    files: set = field(default_factory=set)
    folders: list = field(default_factory=list)

    def add(self, path: Path) -> None:
        if path.is_dir():
            folder = path.resolve()
            if folder not in self.folders:
                self.folders.append(folder)
            for k, f in enumerate(folder.rglob("*")):
                if k >= _FOLDER_FILES_MAX:
                    break
                ident = _identity(f)
                if ident is not None and f.is_file() and not is_own_output(f):
                    self.files.add(ident)
        else:
            ident = _identity(path)
            if ident is not None:
                self.files.add(ident)


_GUARD: contextvars.ContextVar[_Guard | None] = contextvars.ContextVar(
    "plgafit_output_guard", default=None)


def _sha256(path: Path) -> str | None:
    try:
        with open(path, "rb", opener=_nonblocking) as fh:  # a FIFO is never waited on
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
                return None
            return hashlib.file_digest(fh, "sha256").hexdigest()
    except OSError:
        return None


def _small_json(path: Path):
    """The JSON document at ``path`` if it is a regular file under the cap, else None."""
    try:
        with open(path, "rb", opener=_nonblocking) as fh:
            st = os.fstat(fh.fileno())
            if not stat.S_ISREG(st.st_mode) or st.st_size > _SMALL_CAP:
                return None
            return json.loads(fh.read())
    except (OSError, ValueError, RecursionError):
        return None


def _nonblocking(path, flags):
    return os.open(path, flags | os.O_NONBLOCK)


def _manifest(folder: Path) -> dict[str, str]:
    doc = _small_json(folder / MANIFEST)
    if isinstance(doc, dict) and doc.get("format") == "plgafit.outputs" \
            and isinstance(doc.get("files"), dict):
        return {k: v for k, v in doc["files"].items() if isinstance(v, str)}
    return {}


def is_own_output(path: str | os.PathLike) -> bool:
    """True when plgafit wrote the file at ``path`` (module docstring, "Own outputs")."""
    path = Path(path)
    listed = _manifest(path.parent).get(path.name)
    if listed is not None and listed == _sha256(path):
        return True
    if path.suffix.lower() != ".json":
        return False
    doc = _small_json(path)
    return isinstance(doc, dict) and any(
        isinstance(doc.get(key), str) and doc[key].startswith(_OWN_FORMATS)
        for key in ("schema", "format"))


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
    guard = _Guard()
    for p in paths:
        guard.add(Path(p))
    token = _GUARD.set(guard)
    try:
        yield
    finally:
        _GUARD.reset(token)


def add_inputs(paths: Iterable[str | os.PathLike]) -> None:
    """Protect ``paths`` (files or folders) too, for the rest of the running command."""
    guard = _GUARD.get()
    if guard is not None:
        for p in paths:
            guard.add(Path(p))


def open_input(path: str | os.PathLike, *, cap: int,
               fail: Callable[[str], PlgafitError]):
    """Open a file plgafit reads, as a binary file object, after checking what it is.

    Refused with ``fail(message)``: a path that is not a regular file (a FIFO is opened without
    waiting for a writer, and then refused), and a file over ``cap`` bytes (before a byte is
    read). The file is recorded as an input of the running command (:func:`protect_inputs`).
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as exc:
        raise fail(f"cannot read the file: {exc.strerror or exc}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            what = ("a folder" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(
                st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode) else "a device")
            raise fail(f"is {what}, not a regular file")
        if st.st_size > cap:
            raise fail(f"is {st.st_size / 2**20:.1f} MiB; the largest such file read is "
                       f"{cap / 2**20:.0f} MiB")
        os.set_blocking(fd, True)
        fh = os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise
    guard = _GUARD.get()
    if guard is not None:
        guard.files.add((st.st_dev, st.st_ino))
    return fh


def read_input(path: str | os.PathLike, *, cap: int,
               fail: Callable[[str], PlgafitError]) -> bytes:
    """The bytes of the file at ``path``, read through :func:`open_input`."""
    with open_input(path, cap=cap, fail=fail) as fh:
        try:
            return fh.read()
        except OSError as exc:
            raise fail(f"cannot read the file: {exc.strerror or exc}") from None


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
    try:
        mode = target.stat().st_mode
    except OSError:
        mode = None
    if mode is not None and not stat.S_ISREG(mode):
        raise OutputError(f"{given}: is not a regular file (a device, a FIFO or a socket); "
                          "plgafit writes only regular files or new paths")
    guard = _GUARD.get() or _Guard()
    ident = _identity(target)
    if ident is not None and ident in guard.files:
        raise OutputError(f"{given}: is one of this command's inputs; refusing to write over "
                          "it (choose another output name)")
    if ident is not None and any(f == target.parent or f in target.parents
                                 for f in guard.folders) and not is_own_output(target):
        raise OutputError(f"{given}: is a file in an input folder that plgafit did not write; "
                          "refusing to write over it (choose another output name)")
    return target


def _write_file(path: Path, data: bytes, mode: int | None) -> None:
    """``data`` into the new file ``path`` (exclusive create), flushed to disk."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o600)
    try:
        if mode is not None:
            os.fchmod(fd, mode)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        with contextlib.suppress(OSError):
            os.close(fd)
        raise


def _mode_for(target: Path) -> int:
    """The mode of the file ``target`` replaces, or what a plain open() would give."""
    try:
        return target.stat().st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0o022)
        os.umask(umask)
        return 0o666 & ~umask


def _journal_doc(state: str, entries: list[tuple[Path, Path, bool]],
                 journals: list[Path]) -> bytes:
    """One write's journal: every temporary and target of the write, in every folder, and the
    journals of the other folders (the write is committed once any of them says so)."""
    return json.dumps({
        "format": "plgafit.journal", "state": state, "host": socket.gethostname(),
        "pid": os.getpid(), "journals": [str(j) for j in journals],
        "entries": [{"temp": str(t), "target": str(g), "own": own} for t, g, own in entries],
    }).encode()


def _replace_file(path: Path, data: bytes) -> None:
    """Write a small bookkeeping file atomically (temp, fsync, rename)."""
    # the writer's pid in the name: the next run removes it if a kill left it (_recover)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.{secrets.token_hex(6)}.tmp")
    try:
        _write_file(tmp, data, _mode_for(path))
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _alive(doc: dict) -> bool:
    """True when the journal's writer may still be running: another host's, or a live pid."""
    if doc.get("host") != socket.gethostname():
        return True  # another machine's write on a shared folder: leave it to that machine
    pid = doc.get("pid")
    if not isinstance(pid, int) or pid <= 0 or pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True  # alive, another user's
    return True


def _record(entries: list[tuple[Path, bool]]) -> None:
    """Add each own output's name and SHA-256 to its folder's manifest."""
    by_folder: dict[Path, list[Path]] = {}
    for target, own in entries:
        by_folder.setdefault(target.parent, [])
        if own:
            by_folder[target.parent].append(target)
    for folder, targets in by_folder.items():
        files = _manifest(folder)
        changed = False
        for target in targets:
            digest = _sha256(target)
            if digest is not None and files.get(target.name) != digest:
                files[target.name], changed = digest, True
        # a name replaced by a file that is not plgafit's own leaves the manifest
        for target, own in entries:
            if not own and target.parent == folder and files.pop(target.name, None):
                changed = True
        if changed:
            _replace_file(folder / MANIFEST, json.dumps(
                {"format": "plgafit.outputs", "files": dict(sorted(files.items()))},
                indent=1).encode() + b"\n")


def _recover(folder: Path) -> None:
    """Finish or undo every write that was killed in ``folder`` (module docstring)."""
    for journal in sorted(folder.glob(JOURNAL.format("*"))):
        doc = _small_json(journal)
        if isinstance(doc, dict) and doc.get("format") == "plgafit.journal" and not _alive(doc):
            _recover_one(journal, doc)
    # a journal or manifest a kill left half written (its temporary, named by its writer's pid)
    for pattern in (JOURNAL.format("*") + ".*.tmp", MANIFEST + ".*.tmp"):
        for tmp in folder.glob(pattern):
            pid = tmp.name.split(".")[-3]
            if pid.isdigit() and not _alive({"host": socket.gethostname(), "pid": int(pid)}):
                tmp.unlink(missing_ok=True)


def _recover_one(journal: Path, doc: dict) -> None:
    journals = [journal, *(Path(j) for j in doc.get("journals", []) if isinstance(j, str)
                           and Path(j).name == journal.name)]
    docs = [d for d in map(_small_json, journals) if isinstance(d, dict)]
    committed = any(d.get("state") == "committed" for d in docs)
    entries = [(Path(e["temp"]), Path(e["target"]), bool(e.get("own", True)))
               for e in doc.get("entries", []) if isinstance(e, dict)
               and isinstance(e.get("temp"), str) and isinstance(e.get("target"), str)]
    # only the journal's own temporaries are touched: names made by write_all_atomic
    entries = [(t, g, own) for t, g, own in entries if t.name.startswith(f".{g.name}.")
               and t.name.endswith(".plgafit.tmp")]
    if committed:
        for temp, target, _ in entries:
            if temp.exists():
                os.replace(temp, target)
        _record([(g, own) for _, g, own in entries])
    else:
        for temp, _, _ in entries:
            temp.unlink(missing_ok=True)
    for j in journals:
        j.unlink(missing_ok=True)


def write_all_atomic(items: Iterable[tuple[str | os.PathLike, bytes]], *,
                     own: bool = True) -> list[Path]:
    """Write several files all or none; returns the paths as given.

    Every target is checked (:func:`check_output`), every temporary file written and flushed,
    the journal of each folder marked committed, and then all are renamed into place. ``own``
    lists the files in their folders' manifests as plgafit's outputs; ``own=False`` leaves them
    out (the generator's measurement files, inputs to the next command, and JSON documents
    that name their plgafit format).
    """
    items = list(items)
    targets = [check_output(path) for path, _ in items]
    if len(set(targets)) < len(targets):
        raise OutputError("two outputs of this command would go to the same file: "
                          + ", ".join(str(p) for p, _ in items))
    tx = secrets.token_hex(6)
    journal = JOURNAL.format(tx)
    temps = [t.with_name(f".{t.name}.{tx}.plgafit.tmp") for t in targets]
    entries = [(temp, target, own) for temp, target in zip(temps, targets, strict=True)]
    folders = list(dict.fromkeys(t.parent for t in targets))
    # a failure in a folder is named by the first output there, as the user gave it
    named = {t.parent: path for t, (path, _) in zip(reversed(targets), reversed(items),
                                                     strict=True)}
    journals = [folder / journal for folder in folders]
    done = False
    try:
        for folder in folders:
            try:
                _recover(folder)
                _replace_file(folder / journal, _journal_doc("writing", entries, journals))
            except OSError as exc:
                raise OutputError(f"{named[folder]}: cannot write: {exc.strerror or exc}") \
                    from None
        for (path, data), temp, target in zip(items, temps, targets, strict=True):
            try:
                _write_file(temp, data, _mode_for(target))
            except OSError as exc:
                raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from None
        for folder in folders:
            try:
                _replace_file(folder / journal, _journal_doc("committed", entries, journals))
            except OSError as exc:
                raise OutputError(f"{named[folder]}: cannot write: {exc.strerror or exc}") \
                    from None
        done = True  # from here on the write completes, now or at the next run's recovery
        for (path, _), temp, target in zip(items, temps, targets, strict=True):
            try:
                os.replace(temp, target)
            except OSError as exc:
                raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from None
        with contextlib.suppress(OSError):
            _record([(t, own) for t in targets])
        for folder in folders:
            (folder / journal).unlink(missing_ok=True)
    finally:
        if not done:
            for temp in temps:
                temp.unlink(missing_ok=True)
            for folder in folders:
                (folder / journal).unlink(missing_ok=True)
    return [Path(path) for path, _ in items]


def write_bytes_atomic(path: str | os.PathLike, data: bytes, *, own: bool = True) -> Path:
    """Write ``data`` to ``path`` atomically, after :func:`check_output`; returns the path."""
    return write_all_atomic([(path, data)], own=own)[0]


def write_text_atomic(path: str | os.PathLike, text: str, encoding: str = "utf-8", *,
                      own: bool = True) -> Path:
    """Write ``text`` (newlines as given) to ``path`` atomically; returns the path."""
    return write_bytes_atomic(path, text.encode(encoding), own=own)
