"""The child process of :func:`plgafit.io._workbook.read_workbook`: calamine, capped.

Run as ``python -P _workbook_child.py MEMORY``: it caps its own address space at MEMORY bytes,
reads the workbook on stdin with calamine and writes ``pickle((status, payload))`` on stdout,
``("ok", (sheet_names, {name: rows}))`` or ``("failed", message)``. It imports nothing from
plgafit, so it starts fast. Exit status 2: out of memory in Python; a negative status (the
signal): calamine aborted, typically on an allocation the cap refused.
"""

import io
import pickle
import resource
import sys


def main(memory: int) -> int:
    """Read stdin as a workbook within ``memory`` bytes of address space."""
    resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
    raw = sys.stdin.buffer.read()
    try:
        from python_calamine import CalamineWorkbook

        book = CalamineWorkbook.from_filelike(io.BytesIO(raw))
        names = list(book.sheet_names)
        sheets = {n: book.get_sheet_by_name(n).to_python() for n in names}
        answer = ("ok", (names, sheets))
    except MemoryError:
        return 2
    except BaseException as exc:  # calamine's errors and Rust panics alike
        answer = ("failed", f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}")
    try:
        sys.stdout.buffer.write(pickle.dumps(answer, protocol=pickle.HIGHEST_PROTOCOL))
    except MemoryError:
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1])))
