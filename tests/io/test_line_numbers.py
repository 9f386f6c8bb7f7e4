"""The file line of every parsed row, with blank lines anywhere in the block (BAD_INPUTS O1).

The loader numbers rows by one search for blank lines; the reference here walks the block line
by line and keeps the lines that hold anything but ASCII blanks, as pandas' skip_blank_lines
does.
"""

import random

import pytest

from plgafit.io._blocks import Block
from plgafit.io._text import count_lines, read_text_file

_PIECES = ["1,2", "3,4", "", "  ", "\t", " \r", "5,6"]


def _walk(text: str, first_line: int) -> list[int]:
    rows = text.split("\n")
    if text.endswith("\n"):
        rows = rows[:-1]
    return [first_line + k for k, row in enumerate(rows) if row.strip(" \t\r\f\v")]


@pytest.mark.parametrize("seed", range(4))
def test_row_lines_skip_exactly_the_blank_lines(tmp_path, seed):
    rng = random.Random(seed)
    for trial in range(250):
        body = "\n".join(rng.choice(_PIECES) for _ in range(rng.randint(1, 12)))
        body += rng.choice(["", "\n", "\n\n"])
        path = tmp_path / f"{trial}.csv"
        path.write_bytes(("a,b\n" + body).encode())
        text = read_text_file(path, eager=True)
        block = Block(text, 4, len(text.data), 2, ["a", "b"], ",")
        want = _walk(body, 2)
        got = block._line_numbers(len(want), count_lines(text.data, 4, len(text.data)))
        assert got.tolist() == want, repr(body)
