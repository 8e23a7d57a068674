"""Friction in every direction: (mu_s)_M and (mu_d)_M against the sliding angle theta, with errors.

A polar scan runs one ensemble of R realisations per sliding angle theta
(``Parameters.sliding_angle``: the direction of the slider velocity v (cos theta, sin theta),
in degrees from the x axis of the mesh; the pattern is never rotated), all under the same base
seed, so that every angle sees the same R sets of random thresholds; per-block maps
(:class:`~springblock.model.maps.Maps`: a composite or graded surface) are the same at every
angle, fixed to the mesh as the pattern is. The runs go through
:func:`~springblock.studies.ensemble.run_ensembles` on any executor and, with a ``cache``,
through a :class:`~springblock.studies.cache.RealisationCache`: a scan that was stopped resumes
run by run, and a larger R or more angles rerun only the new runs. It costs R x (number of
angles) runs.

The anisotropy of static friction is ``A = max_theta (mu_s)_M / min_theta (mu_s)_M`` over the
angles that define (mu_s)_M (:func:`anisotropy`). Files: :meth:`PolarResult.write` (``polar.csv``,
``polar.nc``, ``polar.png``, ``summary.txt``), each written atomically.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from springblock import surface as _surface
from springblock.engine.budget import check as check_budget
from springblock.errors import ConfigError
from springblock.io import write_text_atomic
from springblock.model.map_values import check_maps
from springblock.model.maps import Maps
from springblock.model.params import Parameters
from springblock.observe.result import write_netcdf
from springblock.provenance import source_commit, stamp, version
from springblock.studies.angles import ANGLE_LIMIT, DEFAULT_ANGLES, MAX_ANGLES, parse_angles
from springblock.studies.cache import RealisationCache
from springblock.studies.ensemble import EnsembleResult, RealisationStore, run_ensembles
from springblock.studies.stats import Stat, ratio
from springblock.studies.tasks import RunSpec

__all__ = [
    "ANGLE_LIMIT",
    "CSV_COLUMNS",
    "DEFAULT_ANGLES",
    "MAX_ANGLES",
    "Anisotropy",
    "PolarResult",
    "anisotropy",
    "parse_angles",
    "polar_scan",
    "polar_specs",
]

# The columns of polar.csv, in order.
CSV_COLUMNS = ("angle_deg", "mu_s", "mu_s_sem", "mu_d", "mu_d_sem", "realisations")


@dataclass(frozen=True)
class Anisotropy:
    """The anisotropy of static friction ``value ± sem`` (see :func:`anisotropy`): the largest
    (mu_s)_M, at ``angle_max`` [deg], over the smallest, at ``angle_min`` [deg]; NaN where fewer
    than two angles define (mu_s)_M."""

    value: float
    sem: float
    angle_max: float
    angle_min: float

    def format(self, digits: int = 4) -> str:
        """``1.0312 ± 0.0140 (max at 90 deg, min at 0 deg)``."""
        if math.isnan(self.value):
            return "undefined (fewer than two angles define (mu_s)_M)"
        err = "n/a" if math.isnan(self.sem) else f"{self.sem:.{digits}f}"
        return (
            f"{self.value:.{digits}f} ± {err} (max at {self.angle_max:g} deg, min at {self.angle_min:g} deg)"
        )

    def __str__(self) -> str:
        return self.format()


def anisotropy(angles: Sequence[float], stats: Sequence[Stat]) -> Anisotropy:
    """The anisotropy ``A = m_max / m_min`` of the means ``stats`` at ``angles`` [deg], and its error.

    ``m_max`` (error ``s_max``) is the largest mean, ``m_min`` (``s_min``) the smallest, over the
    angles whose mean is defined (the first such angle on a tie). The standard error is
    propagated to first order with the two means taken as independent::

        sem_A = A * sqrt((s_max / m_max)^2 + (s_min / m_min)^2)

    (:func:`springblock.studies.stats.ratio`). Two caveats: every angle of a scan uses the same
    seeds, so the two means are positively correlated and this error is, if anything, an
    over-estimate; and the largest and smallest of noisy means are biased apart, so an isotropic
    surface gives ``A > 1`` by about the relative error: compare ``A - 1`` with ``sem_A``.
    """
    good = [(float(a), s) for a, s in zip(angles, stats) if s.n > 0 and math.isfinite(s.mean)]
    if len(good) < 2:
        return Anisotropy(math.nan, math.nan, math.nan, math.nan)
    hi = max(good, key=lambda g: g[1].mean)
    lo = min(good, key=lambda g: g[1].mean)
    r = ratio(hi[1], lo[1])
    return Anisotropy(r.value, r.sem, hi[0], lo[0])


@dataclass
class PolarResult:
    """The ensembles of a polar scan, one per sliding angle, and their files.

    ``angles`` [deg] are in the order asked for; ``ensembles[k]`` holds the R realisations at
    ``angles[k]``; ``surface`` is the canonical ``[surface]`` table, ``maps`` the per-block maps
    of every run (empty: none) and ``params`` the parameters of the scan (their
    ``sliding_angle`` is that of the first angle); ``attrs`` are extra
    attributes kept in ``polar.nc`` (the command line, for instance). ``runs_computed`` and
    ``runs_reused`` say how many runs the scan computed and how many it found in its cache.
    """

    surface: dict[str, Any]
    params: Parameters
    angles: tuple[float, ...]
    ensembles: list[EnsembleResult]
    base_seed: int
    attrs: dict[str, Any] = field(default_factory=dict)
    maps: Maps = field(default_factory=Maps)
    runs_computed: int = 0
    runs_reused: int = 0

    @property
    def realisations(self) -> int:
        """R, the number of realisations at every angle."""
        return self.ensembles[0].R if self.ensembles else 0

    @property
    def mu_s(self) -> list[Stat]:
        """(mu_s)_M at every angle: mean and standard error over the realisations."""
        return [e.mu_s for e in self.ensembles]

    @property
    def mu_d(self) -> list[Stat]:
        """(mu_d)_M at every angle: mean and standard error over the realisations."""
        return [e.mu_d for e in self.ensembles]

    @property
    def anisotropy(self) -> Anisotropy:
        """Largest over smallest (mu_s)_M, with its propagated error (:func:`anisotropy`)."""
        return anisotropy(self.angles, self.mu_s)

    @property
    def failures(self) -> int:
        """Realisations whose run failed for a reason outside the model (not cached: a rerun retries them)."""
        return sum(r.is_failure for e in self.ensembles for r in e.realisations)

    @property
    def description(self) -> str:
        """The surface in words (:func:`springblock.surface.describe`), and "with maps of ..."
        naming the mapped parameters of a composite surface."""
        text = _surface.describe(self.surface)
        if self.maps:
            text += " with maps of " + ", ".join(self.maps.given())
        return text

    # ----- tables -----
    def rows(self) -> list[dict[str, float | int]]:
        """One row per angle with the columns of :data:`CSV_COLUMNS` (NaN where undefined);
        ``realisations`` is R, the number run at that angle (exclusions: :meth:`summary`)."""
        return [
            {
                "angle_deg": a,
                "mu_s": s.mean,
                "mu_s_sem": s.sem,
                "mu_d": d.mean,
                "mu_d_sem": d.sem,
                "realisations": e.R,
            }
            for a, e, s, d in zip(self.angles, self.ensembles, self.mu_s, self.mu_d)
        ]

    def to_csv(self) -> str:
        """``polar.csv`` as text: the columns of :data:`CSV_COLUMNS`, an empty field where undefined."""
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=CSV_COLUMNS, lineterminator="\n")
        w.writeheader()
        for row in self.rows():
            w.writerow({k: _csv_value(v) for k, v in row.items()})
        return buf.getvalue()

    def to_dataset(self) -> xr.Dataset:
        """The scan as an xarray Dataset: means, errors and counts against ``sliding_angle`` [deg],
        every realisation's coefficients, the anisotropy and the provenance in the attributes."""
        R = self.realisations
        A = self.anisotropy
        unit1 = {"units": "1"}

        def per_angle(values, long_name, units="1"):
            return (
                "sliding_angle",
                np.asarray(values, dtype=float),
                {"units": units, "long_name": long_name},
            )

        mu_s, mu_d = self.mu_s, self.mu_d
        data_vars = {
            "mu_s": per_angle([s.mean for s in mu_s], "(mu_s)_M, mean over the realisations"),
            "mu_s_sem": per_angle([s.sem for s in mu_s], "standard error of the mean (mu_s)_M"),
            "mu_s_n": ("sliding_angle", np.array([s.n for s in mu_s]), {"long_name": "realisations in mu_s"}),
            "mu_d": per_angle([d.mean for d in mu_d], "(mu_d)_M, mean over the realisations"),
            "mu_d_sem": per_angle([d.sem for d in mu_d], "standard error of the mean (mu_d)_M"),
            "mu_d_n": ("sliding_angle", np.array([d.n for d in mu_d]), {"long_name": "realisations in mu_d"}),
            "mu_s_realisation": (
                ("sliding_angle", "realisation"),
                np.array([e.mu_s_values for e in self.ensembles]).reshape(len(self.angles), R),
                {**unit1, "long_name": "(mu_s)_M of every realisation, NaN if undefined"},
            ),
            "mu_d_realisation": (
                ("sliding_angle", "realisation"),
                np.array([e.mu_d_values for e in self.ensembles]).reshape(len(self.angles), R),
                {**unit1, "long_name": "(mu_d)_M of every realisation, NaN if undefined"},
            ),
            "run_key": (
                ("sliding_angle", "realisation"),
                np.array([[r.run_key for r in e.realisations] for e in self.ensembles], dtype=object),
                {"long_name": "key of the run (its file in the run cache)"},
            ),
            "seed": (
                "realisation",
                np.array(self.ensembles[0].seeds if self.ensembles else [], dtype=np.uint64),
                {"long_name": "seed of the random friction coefficients (the same at every angle)"},
            ),
        }
        coords = {
            "sliding_angle": (
                "sliding_angle",
                np.asarray(self.angles, dtype=float),
                {
                    "units": "deg",
                    "long_name": "sliding direction theta of the slider velocity, from the x axis",
                },
            ),
            "realisation": ("realisation", np.arange(R)),
        }
        ds = xr.Dataset(data_vars, coords=coords)
        params = self.params.to_attrs()
        params["param_sliding_angle"] = "the coordinate sliding_angle"
        ds.attrs.update(
            {
                "title": "springblock polar scan: friction coefficients against the sliding angle",
                **stamp(commit=True),
                "surface": json.dumps(self.surface, sort_keys=True, default=_jsonable),
                "surface_description": self.description,
                "contact_fraction": float(
                    np.mean(_surface.from_spec(self.surface, self.params.nx, self.params.ny))
                ),
                "base_seed": int(self.base_seed),
                "realisations": R,
                "statistics": "mean over the realisations that define the coefficient; "
                "sem = sd(ddof=1)/sqrt(n)",
                "anisotropy_mu_s": A.value,
                "anisotropy_mu_s_sem": A.sem,
                "anisotropy_angle_max_deg": A.angle_max,
                "anisotropy_angle_min_deg": A.angle_min,
                "anisotropy_definition": "A = max over angles of (mu_s)_M / min over angles of (mu_s)_M; "
                "sem_A = A sqrt((s_max/m_max)^2 + (s_min/m_min)^2), the two means taken as independent",
                **self._maps_attrs(),
                **params,
                **self.attrs,
            }
        )
        return ds

    def _maps_attrs(self) -> dict[str, str]:
        """The maps' record in ``polar.nc``, as in a ``result.nc``: their specification (JSON,
        with the hashes of files and arrays) and one line per map; nothing for a scan without."""
        if not self.maps:
            return {}
        return {
            "maps": json.dumps(self.maps.fingerprint(), sort_keys=True),
            "maps_description": self.maps.describe(),
        }

    def summary(self) -> str:
        """Human-readable lines: the setup, a table of both coefficients, the anisotropy, exclusions."""
        p = self.params
        lines = [
            f"polar scan of {self.description}: {p.nx} x {p.ny} blocks, {len(self.angles)} sliding "
            f"angles, {self.realisations} realisations each (base seed {self.base_seed})",
            "  theta [deg]   (mu_s)_M                    (mu_d)_M",
        ]
        for a, s, d in zip(self.angles, self.mu_s, self.mu_d):
            lines.append(f"  {a:>10g}   {s.format():<26s}  {d.format()}")
        lines.append(f"  anisotropy of (mu_s)_M, max / min: {self.anisotropy}")
        for line in self.maps.describe().splitlines():
            lines.append(f"  map {line}")
        for a, e in zip(self.angles, self.ensembles):
            for seed, why in e.mu_s.excluded:
                lines.append(f"  excluded from (mu_s)_M at {a:g} deg: seed {seed}: {why}")
            for seed, why in e.mu_d.excluded:
                lines.append(f"  excluded from (mu_d)_M at {a:g} deg: seed {seed}: {why}")
        return "\n".join(lines)

    # ----- files -----
    def write(self, out: str | Path, *, command: str = "", plot: bool = True) -> list[Path]:
        """Write ``polar.csv``, ``polar.nc``, ``polar.png`` (unless ``plot`` is False) and
        ``summary.txt`` into the folder ``out`` (created), each atomically; return their paths.
        ``command`` (the command line that made the scan) is recorded in the NetCDF file and the
        summary."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        paths = [write_text_atomic(out / "polar.csv", self.to_csv())]
        ds = self.to_dataset()
        if command:
            ds.attrs["command"] = command
        paths.append(write_netcdf(ds, out / "polar.nc"))
        if plot:
            from springblock.viz.polar import plot_polar  # lazily: matplotlib takes a second to import

            paths.append(
                plot_polar(
                    out / "polar.png",
                    self.angles,
                    [(s.mean, s.sem) for s in self.mu_s],
                    [(d.mean, d.sem) for d in self.mu_d],
                    title=f"{self.description}, {self.params.nx} x {self.params.ny}, R = {self.realisations}",
                )
            )
        head = [f"springblock {version()} (source {source_commit()})"]
        if command:
            head.append(f"command: {command}")
        text = "\n".join([*head, "", self.summary(), ""])
        paths.append(write_text_atomic(out / "summary.txt", text))
        return paths


def _csv_value(v: float | int) -> str:
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return "" if math.isnan(v) else repr(float(v))


def _jsonable(v: Any) -> Any:
    return np.asarray(v).astype(int).tolist()  # a mask given as an array


def polar_specs(
    surface: Any,
    angles: str | Sequence[float] = DEFAULT_ANGLES,
    *,
    params: Parameters | None = None,
    realisations: int = 3,
    base_seed: int | None = None,
    maps: Maps | dict[str, Any] | None = None,
) -> list[RunSpec]:
    """The runs of a polar scan, one per angle (with the base seed), every input checked: the
    angles (:func:`parse_angles`), R >= 1, the parameters at every angle, the surface on this
    mesh, the maps on it (shape, values, against the parameters) and what each run will cost
    (:mod:`springblock.engine.budget`). Nothing is run; the arguments are those of
    :func:`polar_scan`."""
    if isinstance(realisations, bool) or not isinstance(realisations, (int, np.integer)) or realisations < 1:
        raise ConfigError("realisations", f"must be an integer >= 1, got {realisations!r}")
    thetas = parse_angles(angles)
    params = Parameters() if params is None else params
    if not isinstance(params, Parameters):
        raise ConfigError("params", f"expected springblock.Parameters, got {type(params).__name__}")
    if base_seed is not None:
        params = params.replace(seed=int(base_seed))
    maps = Maps.from_table(maps)
    specs = [RunSpec(params.replace(sliding_angle=a), surface, maps=maps) for a in thetas]
    contact = specs[0].contact()  # a surface that cannot be built on this mesh fails here
    if maps:  # as do maps that do not fit it, before any run (the angle does not enter them)
        check_maps(specs[0].params, maps.resolve(params.nx, params.ny, contact))
    for spec in specs:  # as does a run too long or too large
        check_budget(spec.params, contact)
    return specs


def polar_scan(
    surface: Any,
    angles: str | Sequence[float] = DEFAULT_ANGLES,
    *,
    params: Parameters | None = None,
    realisations: int = 3,
    base_seed: int | None = None,
    maps: Maps | dict[str, Any] | None = None,
    executor=None,
    cache: RealisationStore | str | Path | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> PolarResult:
    """(mu_s)_M and (mu_d)_M of ``surface`` at every sliding angle of ``angles``, R realisations each.

    ``surface`` is anything :func:`springblock.surface.canonical` takes (``"transversal_grooves:n=4"``,
    a ``[surface]`` table); ``angles`` [deg] a range or list as :func:`parse_angles` reads it, or a
    sequence of numbers; ``params`` the run's parameters (default: the paper's, N = 120; their
    ``sliding_angle`` is replaced by each angle); ``base_seed`` defaults to ``params.seed``, and
    every angle uses the same R seeds drawn from it; ``maps`` (a
    :class:`~springblock.model.maps.Maps` or a ``[maps]`` table) make it a composite surface,
    the same maps at every angle. Every input is checked before anything runs
    (:func:`polar_specs`). The R x len(angles) runs are one batch on ``executor`` (default: a
    local pool on all cores, closed at the end; a given one is left open); ``cache`` (a folder or
    a :class:`~springblock.studies.cache.RealisationCache`) keeps every run as soon as it is
    finished, so that the same call again, after an interruption or not, computes only the runs
    it lacks. ``progress(done, total)`` as for :func:`~springblock.studies.ensemble.run_ensembles`.
    """
    specs = polar_specs(
        surface, angles, params=params, realisations=realisations, base_seed=base_seed, maps=maps
    )
    thetas = tuple(spec.params.sliding_angle for spec in specs)
    store = RealisationCache(cache) if isinstance(cache, (str, Path)) else cache
    hits_before = getattr(store, "hits", 0)
    ensembles = run_ensembles(
        specs,
        int(realisations),
        executor=executor,
        cases=[f"theta = {a:g} deg" for a in thetas],
        progress=progress,
        cache=store,
    )
    reused = getattr(store, "hits", 0) - hits_before
    return PolarResult(
        surface=dict(specs[0].surface),
        params=specs[0].params,
        angles=thetas,
        ensembles=ensembles,
        base_seed=int(specs[0].params.seed),
        maps=specs[0].maps,
        runs_computed=len(specs) * int(realisations) - reused,
        runs_reused=reused,
    )
