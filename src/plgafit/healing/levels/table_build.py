"""Building master curves: the generator of the ``table`` level (``plgafit table build``).

A grid (:class:`Grid`: a0/b0, H0/b0, healing fractions and the nonlinear level's resolution) becomes
a file in the format of the shipped ``healing/levels/data/master_curves.json``
(:class:`~plgafit.healing.levels.master_curves.MasterCurves`), which ``plgafit heal --table FILE``
reads. Every grid point is one run of the nonlinear level
(:func:`plgafit.healing.levels.film.simulate`), inside the free-slip wall at S0 = 10 a0, storing τ =
ξ/V0^(1/3) at each fraction with the depth from the initial free surface. Fresh runs at the centres
of every other cell in a0/b0 and every cell in H0/b0 then measure the interpolation; the file's
stated error is the worst of them plus the resolution's own error.

The runs are independent tasks (:mod:`plgafit.parallel`: in process, on a local Dask cluster
or an existing one). Each finished run is appended to ``FILE.partial.jsonl`` at once (one
line, flushed to disk), so an interrupted build, or one that lost a worker, resumes without
redoing a finished run; the checkpoint is removed when the file is written.
"""

from __future__ import annotations

import itertools
import json
import logging
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from plgafit.errors import HealingError, LoaderError, OutputError, UsageError

logger = logging.getLogger(__name__)

__all__ = ["FRACTIONS", "Grid", "build_table", "run_case"]

#: The healing fractions of the shipped table.
FRACTIONS = (0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7,
             0.75, 0.8, 0.85, 0.9, 0.95, 0.97, 0.99)
#: The fractions at which the off-grid checks compare the interpolant with fresh runs.
CHECKED = (0.15, 0.5, 0.85, 0.95)
#: The resolution's own error in τ at n = 16, rtol = 3e-4 (3.5e-4 for the Fig. 5a pore, 6.3e-4
#: at a0/b0 = 1, 1.6e-3 at a0/b0 = 20; benchmarks/healing_work_precision.py): about 1e-3 up
#: to a0/b0 = 10, added to the measured interpolation error.
RESOLUTION_ERROR = 1e-3
#: The a0/b0 a grid may span: from the narrowest pore the nonlinear level follows (narrower
#: ones zip shut through a cusp) to the widest its resolution error is measured at.
ASPECT_RANGE = (0.3, 20.0)
#: The H0/b0 a grid may span: a film thicker than the pore is deep, up to a half-space.
THICKNESS_RANGE = (1.0 + 1e-9, 100.0)
#: The nonlinear level's resolution a grid may ask: n nodes per unit, and its rtol.
N_RANGE = (8, 64)
RTOL_RANGE = (1e-6, 1e-2)
#: Most nonlinear runs one build takes: at 5-35 s a run, 1000 runs are 1.5-10 h on one core.
MAX_RUNS = 1000
#: Largest reduced healing time ξ/V0^(1/3) a checkpoint may hold: the shipped table's
#: slowest, 0.99 healed in the thinnest film, is about 800.
TAU_MAX = 1e4


@dataclass(frozen=True)
class Grid:
    """The nodes of a master-curve table and the resolution of its nonlinear runs."""

    aspect: tuple[float, ...]
    thickness: tuple[float, ...]
    fractions: tuple[float, ...] = FRACTIONS
    n: int = 16
    rtol: float = 3e-4

    def __post_init__(self) -> None:
        for name, (lo, hi) in (("aspect", ASPECT_RANGE), ("thickness", THICKNESS_RANGE),
                               ("fractions", (0.0, 1.0))):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.size < (1 if name == "fractions" else 2) or np.any(np.diff(v) <= 0) \
                    or not np.all(np.isfinite(v)):
                raise UsageError(f"the grid's {name} must be at least two increasing numbers")
            if name == "fractions" and not (lo < v.min() and v.max() < hi):
                raise UsageError("the grid's fractions lie in (0, 1)")
            if name != "fractions" and not (lo <= v.min() and v.max() <= hi):
                raise UsageError(
                    f"the grid's {name} ({'a0/b0' if name == 'aspect' else 'H0/b0'}) lies in "
                    f"[{lo:g}, {hi:g}], not {v.min():g}-{v.max():g}: "
                    + ("narrower pores zip shut through a cusp the nonlinear level does not "
                       "follow, and its resolution error is measured up to 20"
                       if name == "aspect" else
                       "the film must be thicker than the pore is deep; beyond 100 it is a "
                       "half-space, which the table's last column already is"))
        if not (isinstance(self.n, int) and not isinstance(self.n, bool)
                and N_RANGE[0] <= self.n <= N_RANGE[1]):
            raise UsageError(f"the grid's resolution n is an integer in {N_RANGE[0]}-"
                             f"{N_RANGE[1]}, not {self.n!r}")
        if not (RTOL_RANGE[0] <= self.rtol <= RTOL_RANGE[1]):
            raise UsageError(f"the grid's resolution rtol lies in [{RTOL_RANGE[0]:g}, "
                             f"{RTOL_RANGE[1]:g}], not {self.rtol!r}")
        runs = len(self.cases())
        if runs > MAX_RUNS:
            raise UsageError(
                f"the grid asks for {runs:,} nonlinear runs ({len(self.aspect)} x "
                f"{len(self.thickness)} nodes and the off-grid checks); a build runs at most "
                f"{MAX_RUNS:,} (5-35 s each on one core): split it into tables of fewer nodes")

    @classmethod
    def read(cls, path: str | Path) -> Grid:
        """A grid from JSON: ``{"aspect": [...], "thickness": [...], "fractions": [...],
        "resolution": {"n": 16, "rtol": 3e-4}, "about": "..."}`` (fractions, resolution and
        the free text ``about`` optional).

        Read strictly (:func:`plgafit.card.parse_strict_json`): lists of JSON numbers, an
        integer ``n``, no other key.

        Raises
        ------
        LoaderError
            For a file that is not such JSON (the error names the JSON pointer).
        """
        from plgafit.atomic import read_input
        from plgafit.card import parse_strict_json

        raw = read_input(path, cap=1 << 20, fail=lambda why: LoaderError(path, why))
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise LoaderError(path, f"not UTF-8 at byte offset {exc.start}") from None
        # the parser's messages start with the path, which LoaderError puts first itself
        doc = parse_strict_json(text, path, what="grid", error=lambda msg: LoaderError(
            path, msg[len(str(path)):].lstrip(": ")))
        if not isinstance(doc, dict) or not {"aspect", "thickness"} <= doc.keys():
            raise LoaderError(path, "a grid is a JSON object with 'aspect' and 'thickness' "
                                    "lists (and optionally 'fractions' and 'resolution')")
        _known(path, doc, ("aspect", "thickness", "fractions", "resolution", "about"), "")
        if not isinstance(doc.get("about", ""), str):
            raise LoaderError(path, "/about: a text describing the grid was expected")
        res = doc.get("resolution", {})
        if not isinstance(res, dict):
            raise LoaderError(path, f"/resolution: an object {{n, rtol}} was expected, not "
                                    f"{type(res).__name__}")
        _known(path, res, ("n", "rtol"), "/resolution")
        n = res.get("n", 16)
        if not (isinstance(n, int) and not isinstance(n, bool)):
            raise LoaderError(path, f"/resolution/n: an integer was expected, not {n!r}")
        try:
            return cls(_numbers(path, doc, "aspect"), _numbers(path, doc, "thickness"),
                       _numbers(path, doc, "fractions") if "fractions" in doc else FRACTIONS,
                       n, _number(path, res.get("rtol", 3e-4), "/resolution/rtol"))
        except UsageError as exc:
            raise LoaderError(path, str(exc)) from None

    def cases(self) -> list[tuple[float, float]]:
        """The grid points, then the off-grid centres of the interpolation check."""
        nodes = [(a, h) for a in self.aspect for h in self.thickness]
        la, lh = np.log(self.aspect), np.log(self.thickness)
        centres = [(float(np.exp(0.5 * (la[i] + la[i + 1]))),
                    float(np.exp(0.5 * (lh[j] + lh[j + 1]))))
                   for i in range(0, len(self.aspect) - 1, 2)
                   for j in range(len(self.thickness) - 1)]
        return nodes + centres


def _known(path, obj: dict, keys: tuple[str, ...], where: str) -> None:
    """Refuse a key a grid does not have, with the one meant when it is a misspelling."""
    import difflib

    for key in obj:
        if key not in keys:
            near = difflib.get_close_matches(key, keys, n=1)
            raise LoaderError(path, f"{where}/{key}: not a key of a grid"
                                    + (f" (did you mean {near[0]!r}?)" if near else "")
                                    + f"; expected {', '.join(keys)}")


def _number(path, value, pointer: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise LoaderError(path, f"{pointer}: a number was expected, not {value!r}")
    return float(value)


def _numbers(path, doc: dict, key: str) -> tuple[float, ...]:
    values = doc[key]
    if not isinstance(values, list):
        kind = "an object" if isinstance(values, dict) else f"{json.dumps(values):.60}"
        raise LoaderError(path, f"/{key}: a list of numbers was expected, not {kind}")
    return tuple(_number(path, v, f"/{key}/{i}") for i, v in enumerate(values))


def run_case(task: tuple) -> dict:
    """One nonlinear run (a task of a build): τ at the fractions, None where it stopped."""
    from plgafit.healing.levels import film

    aspect, thickness, fractions, n, rtol = task
    t0 = time.perf_counter()
    res = film.simulate(aspect, 1.0, thickness, fractions=list(fractions),
                        resolution=film.Resolution(n=n, rtol=rtol), partial=True)
    v13 = (2.0 / 3.0 * np.pi * aspect**2) ** (1.0 / 3.0)
    return {"aspect": aspect, "thickness": thickness,
            "tau": [None if not np.isfinite(x) else float(x / v13) for x in res.events],
            "stopped": res.stopped or "", "wall_s": time.perf_counter() - t0}


def _key(aspect: float, thickness: float) -> str:
    return f"{aspect:.12g},{thickness:.12g}"


def _finished(checkpoint: Path, grid: Grid) -> dict[str, dict]:
    """The runs a checkpoint holds for this grid.

    The last line may be torn by a kill (no newline after it): that run is done again. Every
    other line must be a record a build wrote, and a record of this grid must hold a case of
    the grid and a τ for each fraction that a run can give (finite, positive, rising with the
    fraction): a checkpoint is never trusted blindly (issue 18 §2).

    Raises
    ------
    LoaderError
        At the first line that is not such a record, naming it.
    """
    done: dict[str, dict] = {}
    if not checkpoint.exists():
        return done
    from plgafit.atomic import read_input

    raw = read_input(checkpoint, cap=256 << 20, fail=lambda why: LoaderError(checkpoint, why))
    text = raw.decode("utf-8", errors="replace")
    lines = text.split("\n")
    cases = {_key(a, h) for a, h in grid.cases()}
    for i, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        torn = i == len(lines)           # no newline after it: the write a kill cut short
        try:
            rec = json.loads(line)
        except (ValueError, RecursionError):
            if torn:
                continue
            rec = None
        why = _bad_record(rec, grid, cases) if rec is not None else "not JSON"
        if why is not None:
            if torn:
                continue
            raise LoaderError(checkpoint, f"{why}: not a record plgafit table build writes; "
                                          "remove the checkpoint to run every case again",
                              line=i)
        if rec.get("grid") == _grid_tag(grid):
            done[_key(rec["aspect"], rec["thickness"])] = rec
    return done


def _bad_record(rec, grid: Grid, cases: set[str]) -> str | None:
    """Why ``rec`` is not a checkpoint record a build of ``grid`` could have written."""
    if not isinstance(rec, dict) or not {"aspect", "thickness", "tau", "stopped",
                                         "grid"} <= rec.keys():
        return "not an object with aspect, thickness, tau, stopped and grid"
    if rec["grid"] != _grid_tag(grid):
        return None                       # another resolution's run: not used here
    if not all(isinstance(rec[k], int | float) and not isinstance(rec[k], bool)
               for k in ("aspect", "thickness")) or _key(rec["aspect"],
                                                         rec["thickness"]) not in cases:
        return f"a0/b0 = {rec['aspect']!r}, H0/b0 = {rec['thickness']!r} is not a case of the grid"
    tau = rec["tau"]
    if not isinstance(tau, list) or len(tau) != len(grid.fractions):
        return f"tau holds {len(tau) if isinstance(tau, list) else 'no list of'} values, not " \
               f"one for each of the {len(grid.fractions)} fractions"
    given = [t for t in tau if t is not None]
    if not all(isinstance(t, int | float) and not isinstance(t, bool) and 0.0 < t < TAU_MAX
               for t in given) or any(b <= a for a, b in itertools.pairwise(given)):
        return f"tau {tau!r:.80} is not a time of each fraction (finite, in (0, {TAU_MAX:g}), " \
               "rising with the fraction)"
    if not isinstance(rec["stopped"], str):
        return "stopped is not a text"
    return None


def _grid_tag(grid: Grid) -> list:
    return [list(grid.fractions), grid.n, grid.rtol]


def _run_all(todo, checkpoint: Path, grid: Grid, cases, done: dict, client, t0) -> None:
    """Run ``todo``, appending each finished run to the checkpoint at once (flushed)."""
    from plgafit.parallel import run_tasks

    with open(checkpoint, "a", encoding="utf-8") as fh:
        def record(task, rec):
            rec = {**rec, "grid": _grid_tag(grid)}
            fh.write(json.dumps(rec) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
            done[_key(rec["aspect"], rec["thickness"])] = rec
            n_done = len(done)
            rate = (time.perf_counter() - t0) / max(1, n_done - (len(cases) - len(todo)))
            logger.info("table build: %d/%d  a0/b0 = %g, H0/b0 = %g in %.1f s; about %.0f s "
                        "left", n_done, len(cases), rec["aspect"], rec["thickness"],
                        rec["wall_s"], rate * (len(cases) - n_done))

        run_tasks(run_case, todo, client=client, on_result=record)


def build_table(grid: Grid, out: str | Path, *, client=None) -> dict:
    """Run the grid's cases not yet in the checkpoint, then write the table to ``out``.

    Returns the table's data (as written). Progress is logged as each run finishes.
    """
    from plgafit.atomic import write_text_atomic
    from plgafit.healing.levels.master_curves import MasterCurves

    out = Path(out)
    checkpoint = out.with_name(out.name + ".partial.jsonl")
    done = _finished(checkpoint, grid)
    cases = grid.cases()
    todo = [(a, h, grid.fractions, grid.n, grid.rtol) for a, h in cases
            if _key(a, h) not in done]
    logger.info("table build: %d runs, %d already done (%s)", len(cases), len(cases) - len(todo),
                checkpoint)
    t0 = time.perf_counter()
    fresh = not checkpoint.exists()
    try:
        _run_all(todo, checkpoint, grid, cases, done, client, t0)
    except OSError as exc:
        if fresh and checkpoint.exists() and checkpoint.stat().st_size == 0:
            checkpoint.unlink()           # nothing recorded: leave no empty checkpoint
        raise OutputError(f"{checkpoint}: cannot write the checkpoint of the build: "
                          f"{exc.strerror or exc}; the runs recorded so far are kept") from None
    data = {
        "schema": "plgafit.master-curves/1",
        "generator": "plgafit table build",
        "resolution": {"n": grid.n, "rtol": grid.rtol},
        "S0_over_a0": 10.0, "fillet": 0.03, "datum": "initial",
        "datum_text": "depth on the axis from the initial free surface z = H0",
        "aspect": list(grid.aspect), "thickness": list(grid.thickness),
        "fractions": list(grid.fractions),
        "tau": [[done[_key(a, h)]["tau"] for h in grid.thickness] for a in grid.aspect],
        "stopped": {f"{a:g},{h:g}": done[_key(a, h)]["stopped"] for a in grid.aspect
                    for h in grid.thickness if done[_key(a, h)]["stopped"]},
        "interpolation_error": 0.0,
    }
    table = MasterCurves(data)
    checks = []
    nodes = len(grid.aspect) * len(grid.thickness)
    for a, h in cases[nodes:]:
        for f, fresh in zip(grid.fractions, done[_key(a, h)]["tau"], strict=True):
            if fresh is None or f not in CHECKED or not table.covers(a, h, f):
                continue
            checks.append({"aspect": a, "thickness": h, "fraction": f,
                           "rel_error": float(table.tau_at(a, h, f) / fresh - 1.0)})
    if not checks:
        raise HealingError(f"no off-grid check of the table could be made (every check run "
                           f"stopped, or none is covered): its error cannot be stated, so "
                           f"{out} was not written")
    worst = max(abs(c["rel_error"]) for c in checks)
    data["interpolation_error"] = float(worst + RESOLUTION_ERROR)
    data["checks"] = checks
    write_text_atomic(out, json.dumps(data, indent=1) + "\n")
    checkpoint.unlink(missing_ok=True)
    logger.info("table build: worst off-grid error %.3g over %d checks; wrote %s", worst,
                len(checks), out)
    return data
