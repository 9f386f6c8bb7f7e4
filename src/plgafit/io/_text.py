"""Bytes to text: encoding detection, line endings, line access by number.

Every text loader starts from a :class:`TextFile`. It holds the file as UTF-8 bytes with LF or CRLF
line endings, so that numeric blocks can go straight to pandas' C parser without a Python-level
copy of each line, and so that any byte offset maps back to a 1-based line number for errors.
"""

from __future__ import annotations

import codecs
import hashlib
import logging
import mmap
import re
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from plgafit.atomic import open_input
from plgafit.errors import LoaderError

logger = logging.getLogger(__name__)

__all__ = ["LazyDigest", "NotUTF8", "TextFile", "bracket_lines", "count_lines",
           "in_background", "read_text_file"]

_BOMS = (
    (codecs.BOM_UTF8, "utf-8-sig"),
    (codecs.BOM_UTF16_LE, "utf-16-le"),
    (codecs.BOM_UTF16_BE, "utf-16-be"),
)
_CHUNK = 1 << 20
_HEAD = 1 << 16  # the head of a large file, checked at once
_LAZY_SIZE = 1 << 22  # files larger than this finish their checks in the background
# Control bytes that never occur in a text export (TAB, LF, CR and FF excepted).
_BINARY = re.compile(rb"[\x00-\x08\x0b\x0e-\x1a\x1c-\x1f]")
_UTF8_MULTIBYTE = re.compile(rb"[\xc2-\xf4][\x80-\xbf]+")
_BACKGROUND = ThreadPoolExecutor(max_workers=1, thread_name_prefix="plgafit-loader")
_HASH_AT_ONCE = 1 << 22  # files up to 4 MiB are hashed while their bytes are at hand


class LazyDigest:
    """SHA-256 of a large file, computed from the file on first request.

    A large file is not hashed while it is loaded: a notebook that only wants the arrays does
    not pay for it, while a material card or ``inspect`` asks for it. The file's size and
    modification time are recorded when it is read, and the digest is refused if either has
    changed since, so that it always describes the bytes that were parsed.
    """

    def __init__(self, path: Path, size: int, mtime_ns: int) -> None:
        self._path = path
        self._stamp = (size, mtime_ns)
        self._value: str | None = None

    def _check(self) -> None:
        st = self._path.stat()
        if (st.st_size, st.st_mtime_ns) != self._stamp:
            raise LoaderError(self._path, "the file changed after it was read; load it again",
                              expected="an unchanged file")

    def result(self) -> str:
        """The hex digest (hashing the file the first time)."""
        if self._value is None:
            self._check()
            with self._path.open("rb") as fh:
                value = hashlib.file_digest(fh, "sha256").hexdigest()
            self._check()
            self._value = value
        return self._value

    def __repr__(self) -> str:
        return f"LazyDigest({str(self._path)!r})"


def digest_of(path: Path, raw: bytes):
    """The hex SHA-256 of ``raw`` now for a small file, a :class:`LazyDigest` for a large one."""
    if len(raw) <= _HASH_AT_ONCE:
        return hashlib.sha256(raw).hexdigest()
    try:
        st = path.stat()
    except OSError:
        return hashlib.sha256(raw).hexdigest()
    if st.st_size != len(raw):
        return hashlib.sha256(raw).hexdigest()
    return LazyDigest(path, st.st_size, st.st_mtime_ns)


def in_background(fn, *args) -> Future:
    """Run ``fn(*args)`` on the loader's background thread (it overlaps pandas' parsing)."""
    return _BACKGROUND.submit(fn, *args)


@dataclass(frozen=True)
class TextFile:
    """A decoded text file.

    Attributes
    ----------
    path
        The file.
    data
        UTF-8 bytes without BOM, line endings LF or CRLF (CR-only files are converted).
    encoding
        The encoding the file was written in.
    digest
        The hex SHA-256 of the original bytes, or a :class:`LazyDigest` of a large file.
    size
        Size of the original file, bytes.
    verbatim
        True when :attr:`data` is the file's own bytes (after an optional UTF-8 BOM), so a reader
        may read the file directly with the same line numbering.
    pending
        For a large file, the UTF-8 and NUL checks of everything past the first 64 KiB, run in
        the background while the data are parsed; :meth:`verify` collects them.
    """

    path: Path
    data: bytes
    encoding: str
    digest: object
    size: int
    verbatim: bool = False
    pending: Future | None = None

    def verify(self) -> None:
        """Wait for the background checks of a large file; raise what they found."""
        if self.pending is not None:
            self.pending.result()

    @property
    def sha256(self) -> str:
        """Hex SHA-256 of the original bytes."""
        return self.digest if isinstance(self.digest, str) else self.digest.result()

    def line_number(self, offset: int) -> int:
        """1-based line number of a byte offset in :attr:`data`."""
        return newlines(self.data, 0, offset) + 1

    def iter_lines(self, start: int = 0, stop: int | None = None):
        """Yield ``(line_number, start_offset, text)`` for each line from byte ``start``.

        Lines are decoded one at a time, so walking a header costs nothing for a large file.
        """
        data = self.data
        end = len(data) if stop is None else stop
        pos = start
        lineno = self.line_number(start)
        while pos < end:
            nl = data.find(b"\n", pos, end)
            nxt = end if nl < 0 else nl + 1
            raw = data[pos : nl if nl >= 0 else end]
            yield lineno, pos, raw.rstrip(b"\r").decode("utf-8")
            pos = nxt
            lineno += 1

    def error(self, message: str, **kw) -> LoaderError:
        """A :class:`LoaderError` located in this file."""
        return LoaderError(self.path, message, **kw)


def release(data, start: int, stop: int) -> None:
    """Give back the pages of ``data[start:stop]`` if ``data`` is a memory map of the file.

    Every page a scan touches stays in the process's resident memory for as long as the map
    lives, so a file scanned whole would add its own size to the peak of a load (BAD_INPUTS.md
    F10). Dropped pages (``MADV_DONTNEED``, whole pages inside the range only) are read again
    from the page cache if touched again: the contents never change.
    """
    if not isinstance(data, mmap.mmap) or not hasattr(mmap, "MADV_DONTNEED"):
        return
    first = -(-start // mmap.PAGESIZE) * mmap.PAGESIZE
    last = min(stop, len(data)) // mmap.PAGESIZE * mmap.PAGESIZE
    if last > first:
        data.madvise(mmap.MADV_DONTNEED, first, last - first)


def windows(data, start: int, stop: int, size: int = 1 << 22):
    """Yield ``(a, b)``: consecutive ranges of about ``size`` bytes covering ``[start, stop)``,
    each ending after a newline (so no line spans two), releasing each range once the caller
    has moved on to the next (:func:`release`)."""
    a = start
    while a < stop:
        b = data.find(b"\n", min(a + size, stop), stop) + 1 or stop
        yield a, b
        release(data, a, b)
        a = b


def newlines(data, start: int, stop: int) -> int:
    """Number of LF bytes in ``data[start:stop]`` (bytes or a memory map).

    ``bytes.count`` does not use memchr and runs at a fraction of memory speed; numpy's
    comparison, 4 MiB at a time, is several times faster for large blocks.
    """
    if stop - start < (1 << 16):
        return data[start:stop].count(b"\n")
    view = np.frombuffer(data, dtype=np.uint8, count=stop - start, offset=start)
    return sum(int(np.count_nonzero(view[a - start : b - start] == 10))
               for a, b in windows(data, start, stop))


def offset_after_lines(data, start: int, k: int) -> int:
    """Byte offset just after the ``k``-th LF from ``start`` (``start`` itself for k = 0), or
    ``len(data)`` when there are fewer; counted a window at a time, as :func:`newlines`."""
    if k <= 0:
        return start
    for a, b in windows(data, start, len(data)):
        view = np.frombuffer(data, dtype=np.uint8, count=b - a, offset=a)
        found = np.flatnonzero(view == 10)
        if found.size >= k:
            return a + int(found[k - 1]) + 1
        k -= found.size
    return len(data)


def bracket_lines(data, pattern: re.Pattern) -> list[int]:
    """Offsets of the lines that ``pattern`` (anchored at a line start, such as the
    ``[step]`` lines of TRIOS exports) matches, where each such line begins with ``[``.

    Only a ``[`` at the start of a line can begin one, and numeric data rows hold none, so
    the candidates are found by ``bytes.find`` and each checked by the pattern: a multiline,
    case-blind scan of a 15 MB export took 0.11 s, this takes under 1 ms.
    """
    out, i = [], data.find(b"[")
    while i >= 0:
        if (i == 0 or data[i - 1] == 0x0A) and pattern.match(data, i):
            out.append(i)
        i = data.find(b"[", i + 1)
    return out


def count_lines(data, start: int, stop: int) -> int:
    """Number of lines in ``data[start:stop]`` (a last line without newline counts)."""
    n = newlines(data, start, stop)
    return n + (0 if stop == start or data[stop - 1 : stop] == b"\n" else 1)


def _find_nul(path: Path, raw: bytes) -> None:
    i = raw.find(b"\x00")
    if i >= 0:
        line = newlines(raw, 0, i) + 1
        raise LoaderError(
            path,
            f"NUL byte at byte offset {i}: this is not a text export (or it is UTF-16 without a BOM"
            " and damaged)",
            line=line,
            expected="a text file (UTF-8, UTF-16 with BOM, or an 8-bit Windows code page)",
        )


def _looks_utf16(raw: bytes) -> str | None:
    """Detect BOM-less UTF-16 from the pattern of zero bytes in the first KiB."""
    head = raw[:1024]
    if len(head) < 8:
        return None
    even = head[0::2].count(0)
    odd = head[1::2].count(0)
    half = len(head) // 2
    if odd > 0.4 * half and even < 0.05 * half:
        return "utf-16-le"
    if even > 0.4 * half and odd < 0.05 * half:
        return "utf-16-be"
    return None


def _check_utf8(raw, start: int, final: bool = True) -> int | None:
    """Return the byte offset of the first invalid UTF-8 sequence, or None if valid.

    ``final=False`` accepts a multi-byte sequence cut off at the end (a head of a file).
    """
    if isinstance(raw, bytes) and raw.isascii():
        return None
    dec = codecs.getincrementaldecoder("utf-8")()
    for pos in range(start, len(raw), _CHUNK):
        try:
            dec.decode(raw[pos : pos + _CHUNK], final=final and pos + _CHUNK >= len(raw))
        except UnicodeDecodeError as exc:
            return pos + exc.start
    return None


class NotUTF8(Exception):
    """A large file whose head is UTF-8 holds other bytes further on: read it again eagerly."""


def _validate_utf8_tail(path: Path, raw) -> None:
    """Background half of the checks of :func:`read_text_file` for a large UTF-8 file.

    The file is read in 1 MiB chunks rather than through the memory map, so that the check
    does not add the whole file to the process's resident memory.
    """
    dec = codecs.getincrementaldecoder("utf-8")()
    with path.open("rb") as fh:
        while chunk := fh.read(_CHUNK):
            if chunk.find(b"\x00") >= 0:
                _find_nul(path, raw)  # raises with the line of the first NUL
            try:
                dec.decode(chunk)
            except UnicodeDecodeError:
                raise NotUTF8(str(path)) from None
    try:
        dec.decode(b"", final=True)
    except UnicodeDecodeError:
        raise NotUTF8(str(path)) from None


def _decode_8bit(raw: bytes) -> str:
    """cp1252; Latin-1 if the file holds one of the five bytes cp1252 leaves undefined."""
    try:
        return raw.decode("cp1252")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


#: Largest instrument export read, bytes (a 10^7-row relaxation file is about 0.4 GiB).
INPUT_CAP = 4 << 30
#: Largest small table read (a temperature history, a population, observed healing times).
SMALL_CAP = 64 << 20


def read_text_file(path: str | Path, raw=None, eager: bool = False,
                   cap: int = INPUT_CAP) -> TextFile:
    """Read and decode a text export.

    Encoding: a BOM decides (UTF-8, UTF-16 LE/BE); without one, BOM-less UTF-16 is recognised by
    its zero bytes, then strict UTF-8 is tried, then the Windows code page cp1252 (which also
    holds the OEM and NETZSCH degree-sign bytes that :mod:`plgafit.units` maps back to °).

    ``raw`` may be the file's bytes or a read-only memory map of it; without it the file is read
    through :func:`plgafit.atomic.open_input` (a regular file of at most ``cap`` bytes). A file
    over 4 MiB whose first 64 KiB are UTF-8 (and which holds no CR) is taken as UTF-8 at once,
    and the rest is checked in the background (``eager=False``); :meth:`TextFile.verify` raises
    :class:`NotUTF8` if it is not, and the caller reads the file again with ``eager=True``.

    Raises
    ------
    LoaderError
        For an empty file, a binary file, a NUL byte, or a file that mixes valid UTF-8 with
        invalid bytes (a damaged UTF-8 file: the byte offset is named).
    """
    path = Path(path)
    if raw is None:
        with open_input(path, cap=cap, fail=lambda why: LoaderError(path, why)) as fh:
            try:
                raw = fh.read()
            except OSError as exc:
                raise LoaderError(path, f"cannot read the file: {exc.strerror or exc}") from None
    sha = digest_of(path, raw)
    size = len(raw)
    pending = None
    head = raw[:4096]
    if re.search(rb"\S", raw) is None:
        raise LoaderError(path, "no data rows: the file is empty", expected="a text export")

    encoding = None
    for bom, name in _BOMS:
        if head.startswith(bom):
            encoding = name
            break
    if encoding is None:
        encoding = _looks_utf16(head)
    if not isinstance(raw, bytes) and (eager or encoding is not None):
        raw = raw[:]  # a memory map, but this file needs the whole-file decoding path

    if encoding in ("utf-16-le", "utf-16-be"):
        try:
            text = raw.decode(encoding, errors="strict" if len(raw) % 2 == 0 else "replace")
        except UnicodeDecodeError as exc:  # a lone surrogate: damaged UTF-16
            good = raw[: exc.start - exc.start % 2].decode(encoding, errors="replace")
            raise LoaderError(
                path, f"invalid {encoding.upper()} at byte offset {exc.start} ({exc.reason})",
                line=good.count("\n") + 1, found=raw[exc.start : exc.end],
                expected=f"valid {encoding.upper()} text") from None
        if text.startswith("\ufeff"):
            text = text[1:]
        if "\x00" in text:
            i = text.index("\x00")
            raise LoaderError(path, "NUL character in UTF-16 text", line=text.count("\n", 0, i) + 1)
        data = text.encode("utf-8")
    elif encoding == "utf-8-sig":
        bad = _check_utf8(raw, 3)
        if bad is not None:
            raise LoaderError(
                path, f"invalid UTF-8 at byte offset {bad} in a file with a UTF-8 BOM",
                line=raw.count(b"\n", 0, bad) + 1, found=raw[bad : bad + 4],
                expected="valid UTF-8",
            )
        _find_nul(path, raw)
        data = raw[3:]
    elif not eager and len(raw) > _LAZY_SIZE and _check_utf8(raw[:_HEAD], 0, final=False) is None:
        # A large file whose head is UTF-8: assume UTF-8 and check the rest in the background.
        m = _BINARY.search(raw, 0, _HEAD)
        if m or raw.find(b"\x00", 0, _HEAD) >= 0 or any(
                raw.find(b"\r", a, b) >= 0 for a, b in windows(raw, 0, len(raw))):
            # binary bytes, NUL or CR (line endings to check): the whole-file path decides
            return read_text_file(path, raw[:], eager=True)
        encoding, data = "utf-8", raw
        pending = in_background(_validate_utf8_tail, path, raw)
    else:
        if not isinstance(raw, bytes):
            raw = raw[:]
        _find_nul(path, raw)
        m = _BINARY.search(raw, 0, min(len(raw), 1 << 16))
        if m:
            raise LoaderError(
                path,
                f"binary content at byte offset {m.start()}: this is not a text export",
                line=raw.count(b"\n", 0, m.start()) + 1,
                found=raw[m.start() : m.start() + 8],
                expected="a text file",
            )
        bad = _check_utf8(raw, 0)
        if bad is None:
            encoding, data = "utf-8", raw
        elif _UTF8_MULTIBYTE.search(raw, 0, bad):
            # Valid multi-byte UTF-8 before the bad byte: a damaged UTF-8 file, not a code page.
            raise LoaderError(
                path,
                f"invalid UTF-8 at byte offset {bad} after valid UTF-8 text",
                line=raw.count(b"\n", 0, bad) + 1,
                found=raw[bad : bad + 4],
                expected="one consistent encoding",
            )
        else:
            encoding, data = "cp1252", _decode_8bit(raw).encode("utf-8")

    verbatim = encoding in ("utf-8", "utf-8-sig")
    if pending is None and data.find(b"\r") >= 0 and data.count(b"\r") != data.count(b"\r\n"):
        # CRLF is fine for the C parser and for line counting; lone CRs are not.
        data = data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
        verbatim = False
    logger.debug("read %s: %d bytes, %s", path, size, encoding)
    return TextFile(path=path, data=data, encoding=encoding, digest=sha, size=size,
                    verbatim=verbatim, pending=pending)
