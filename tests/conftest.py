"""Shared test fixtures: paths to the data shipped inside the repository."""

import os
from pathlib import Path

# `-n auto` starts one pytest-xdist worker per core. OpenBLAS would start a thread per core in
# each of them as well, and on 2 cores the suite then took 212 s of CPU instead of 151 s (the
# threads spin while they wait). One BLAS thread per worker, set before numpy loads OpenBLAS
# (no plugin of the test extra imports numpy earlier).
if os.environ.get("PYTEST_XDIST_WORKER"):
    for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_var, "1")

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


class Fitted:
    """A card fitted once per test process: :meth:`card` gives a fresh copy (a test may change
    it), :attr:`fits` the fit results (shared: read only)."""

    def __init__(self, card: dict, fits: dict):
        self._card, self.fits = card, fits

    def card(self) -> dict:
        import copy

        return copy.deepcopy(self._card)


def _characterize(paths, **kwargs) -> Fitted:
    import warnings

    from plgafit.errors import PlgafitWarning
    from plgafit.pipeline import characterize

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        return Fitted(*characterize(paths, **kwargs))


@pytest.fixture(scope="session")
def example() -> Fitted:
    """The card of the shipped example, data/plga-dry, fitted once per test process."""
    return _characterize([EXAMPLE])


@pytest.fixture(scope="session")
def annealed_example() -> Fitted:
    """The example card with the three annealed states of data/plga-annealed (0.5, 1 and 2 h at
    65 °C), fitted once per test process."""
    from plgafit.constants import ZERO_CELSIUS
    from plgafit.pipeline import Anneal

    folder = EXAMPLE.parent / "plga-annealed"
    states = [Anneal(h, ZERO_CELSIUS + 65.0, (folder / f"{h:g}h_65C",)) for h in (0.5, 1, 2)]
    return _characterize([EXAMPLE], annealed=states)


def digest(folder: Path) -> dict[str, str]:
    """SHA-256 of every file under ``folder``, by name: what "nothing lost" compares."""
    import hashlib

    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def data(tmp_path) -> Path:
    """A private copy of the example folder (the tests write into it)."""
    import shutil

    folder = tmp_path / "in"
    shutil.copytree(EXAMPLE, folder)
    return folder
