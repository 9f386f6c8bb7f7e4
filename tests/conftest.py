"""Shared test fixtures: paths to the data shipped inside the repository."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
REALDATA = ROOT / "data" / "realdata"
OTHER = Path(__file__).resolve().parent / "data" / "realdata-other"
EXAMPLE = ROOT / "data" / "plga-dry"


@pytest.fixture
def realdata() -> Path:
    """The real vendor exports copied into data/realdata (sources in its README)."""
    return REALDATA


def _no_hypothesis_deadline() -> None:
    """Hypothesis's default deadline (200 ms an example) is a clock: every test here runs without
    it, so a busy machine cannot fail one (issue 17; tests/test_layers.py checks the rest)."""
    from hypothesis import settings

    settings.register_profile("plgafit", deadline=None)
    settings.load_profile("plgafit")


_no_hypothesis_deadline()
