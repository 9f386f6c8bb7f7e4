"""Building master curves: the generator of the ``table`` level (``plgafit table build``).

A grid (:class:`Grid`: a0/b0, H0/b0, healing fractions and the nonlinear level's resolution)
becomes a file in the format of the shipped ``healing/data/master_curves.json``
(:class:`~plgafit.healing.table.MasterCurves`), which ``plgafit heal --table FILE`` reads.
Every grid point is one run of the nonlinear level (:func:`plgafit.healing.film.simulate`),
inside the free-slip wall at S0 = 10 a0, storing τ = ξ/V0^(1/3) at each fraction with the depth
from the initial free surface. Fresh runs at the centres of every other cell in a0/b0 and every
cell in H0/b0 then measure the interpolation; the file's stated error is the worst of them
plus the resolution's own error.

The runs are independent tasks (:mod:`plgafit.parallel`: in process, on a local Dask cluster
or an existing one). Each finished run is appended to ``FILE.partial.jsonl`` at once (one
line, flushed to disk), so an interrupted build, or one that lost a worker, resumes without
redoing a finished run; the checkpoint is removed when the file is written.
"""

from __future__ import annotations

import json
import logging
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from plgafit.errors import LoaderError, UsageError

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


@dataclass(frozen=True)
class Grid:
    """The nodes of a master-curve table and the resolution of its nonlinear runs."""

    aspect: tuple[float, ...]
    thickness: tuple[float, ...]
    fractions: tuple[float, ...] = FRACTIONS
    n: int = 16
    rtol: float = 3e-4

    def __post_init__(self) -> None:
        for name in ("aspect", "thickness", "fractions"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.size < (1 if name == "fractions" else 2) or np.any(np.diff(v) <= 0) \
                    or not np.all(np.isfinite(v)):
                raise UsageError(f"the grid's {name} must be at least two increasing numbers")
        if min(self.aspect) < 0.3:
            raise UsageError("the grid's a0/b0 starts at 0.3 at the least: narrower pores zip "
                             "shut through a cusp the nonlinear level does not follow")
        if not (min(self.thickness) > 1.0 and 0 < min(self.fractions)
                and max(self.fractions) < 1):
            raise UsageError("the grid needs H0/b0 > 1 and fractions in (0, 1)")

    @classmethod
    def read(cls, path: str | Path) -> Grid:
        """A grid from JSON: ``{"aspect": [...], "thickness": [...], "fractions": [...],
        "resolution": {"n": 16, "rtol": 3e-4}}`` (fractions and resolution optional).

        Raises
        ------
        LoaderError
            For a file that is not such JSON (the error names the key).
        """
        from plgafit.atomic import read_input

        raw = read_input(path, cap=1 << 20, fail=lambda why: LoaderError(path, why))
        try:
            doc = json.loads(raw.decode("utf-8"))
        except (ValueError, RecursionError) as exc:
            raise LoaderError(path, f"not a JSON grid: {exc}") from None
        if not isinstance(doc, dict) or not {"aspect", "thickness"} <= doc.keys():
            raise LoaderError(path, "a grid is a JSON object with 'aspect' and 'thickness' "
                                    "lists (and optionally 'fractions' and 'resolution')")
        res = doc.get("resolution", {})
        try:
            return cls(tuple(map(float, doc["aspect"])), tuple(map(float, doc["thickness"])),
                       tuple(map(float, doc.get("fractions", FRACTIONS))),
                       int(res.get("n", 16)), float(res.get("rtol", 3e-4)))
        except (TypeError, ValueError) as exc:
            raise LoaderError(path, f"/{'resolution' if res else 'aspect'}: {exc}") from None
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


def run_case(task: tuple) -> dict:
    """One nonlinear run (a task of a build): τ at the fractions, None where it stopped."""
    from plgafit.healing import film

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
    """The runs a checkpoint holds for this grid (a torn last line is ignored)."""
    done: dict[str, dict] = {}
    if not checkpoint.exists():
        return done
    from plgafit.atomic import read_input

    raw = read_input(checkpoint, cap=256 << 20, fail=lambda why: LoaderError(checkpoint, why))
    for line in raw.decode("utf-8", errors="replace").splitlines():
        try:
            rec = json.loads(line)
        except (ValueError, RecursionError):
            continue   # the line a kill cut short: that run is done again
        if not isinstance(rec, dict):
            continue   # not a record of a run: done again
        if rec.get("grid") == _grid_tag(grid):
            done[_key(rec["aspect"], rec["thickness"])] = rec
    return done


def _grid_tag(grid: Grid) -> list:
    return [list(grid.fractions), grid.n, grid.rtol]


def build_table(grid: Grid, out: str | Path, *, client=None) -> dict:
    """Run the grid's cases not yet in the checkpoint, then write the table to ``out``.

    Returns the table's data (as written). Progress is logged as each run finishes.
    """
    from plgafit.atomic import write_text_atomic
    from plgafit.healing.table import MasterCurves
    from plgafit.parallel import run_tasks

    out = Path(out)
    checkpoint = out.with_name(out.name + ".partial.jsonl")
    done = _finished(checkpoint, grid)
    cases = grid.cases()
    todo = [(a, h, grid.fractions, grid.n, grid.rtol) for a, h in cases
            if _key(a, h) not in done]
    logger.info("table build: %d runs, %d already done (%s)", len(cases), len(cases) - len(todo),
                checkpoint)
    t0 = time.perf_counter()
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
    worst = max((abs(c["rel_error"]) for c in checks), default=float("nan"))
    data["interpolation_error"] = float(worst + RESOLUTION_ERROR)
    data["checks"] = checks
    write_text_atomic(out, json.dumps(data, indent=1) + "\n")
    checkpoint.unlink(missing_ok=True)
    logger.info("table build: worst off-grid error %.3g over %d checks; wrote %s", worst,
                len(checks), out)
    return data
