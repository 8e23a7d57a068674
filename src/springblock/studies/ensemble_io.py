"""An ensemble's files: one NetCDF dataset with a ``realisation`` dimension, and a tidy CSV.

:func:`save_ensemble` writes the seeds, the coefficients and their status, the kinetic-phase
statistics, and the mu(t) and slipping-fraction series padded with NaN to a common length, with
every parameter and the provenance in the attributes; :func:`load_ensemble` reads it back.
:func:`write_csv` writes one row per realisation (:data:`CSV_COLUMNS`). Every file is written
atomically.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from springblock.errors import ConfigError
from springblock.io import write_text_atomic
from springblock.model.maps import Maps
from springblock.model.params import Parameters
from springblock.observe.result import read_netcdf, write_netcdf
from springblock.provenance import stamp
from springblock.studies.ensemble import EnsembleResult, ensemble_key
from springblock.studies.realisation import Realisation
from springblock.studies.tasks import RunSpec

CSV_COLUMNS = (
    "case",
    "run_key",
    "pattern",
    "sizes",
    "surface",
    "sliding_angle_deg",
    "nx",
    "ny",
    "pressure_Pa",
    "slider_velocity_m_s",
    "damping_mode",
    "damping_ratio",
    "seed",
    "mu_s",
    "mu_d",
    "status_mu_s",
    "status_mu_d",
)

# The attributes of an ensemble's dataset besides the parameters' (anything else is kept in
# EnsembleResult.attrs).
_OWN_ATTRS = {
    "title",
    "springblock_version",
    "source_commit",
    "created",
    "case",
    "ensemble_key",
    "run_key_base",
    "base_seed",
    "realisations",
    "surface",
    "surface_description",
    "label",
    "contact_fraction",
    "statistics",
    "seeds",
    "mu_s_M_mean",
    "mu_s_M_sem",
    "mu_s_M_n",
    "mu_d_M_mean",
    "mu_d_M_sem",
    "mu_d_M_n",
}


def ensemble_to_dataset(e: EnsembleResult) -> xr.Dataset:
    """The ensemble as an xarray Dataset (dimensions ``realisation`` and ``time``), with units."""
    R = e.R
    mu = e.padded("mu")
    slip = e.padded("slip")
    T = mu.shape[1]

    def col(name):
        return np.array(
            [np.nan if getattr(r, name) is None else float(getattr(r, name)) for r in e.realisations]
        )

    unit_s = {"units": "s"}
    data_vars = {
        "seed": (
            "realisation",
            np.array(e.seeds, dtype=np.uint64),
            {"long_name": "seed of the random friction coefficients"},
        ),
        "mu_s": (
            "realisation",
            e.mu_s_values,
            {"units": "1", "long_name": "(mu_s)_M, NaN if undefined"},
        ),
        "mu_d": (
            "realisation",
            e.mu_d_values,
            {"units": "1", "long_name": "(mu_d)_M, NaN if undefined"},
        ),
        "status_mu_s": ("realisation", np.array([r.status_s for r in e.realisations], dtype=object)),
        "status_mu_d": ("realisation", np.array([r.status_d for r in e.realisations], dtype=object)),
        "run_key": ("realisation", np.array([r.run_key for r in e.realisations], dtype=object)),
        "t_peak": ("realisation", col("t_peak"), {**unit_s, "long_name": "time of the static peak"}),
        "t_full": ("realisation", col("t_full"), {**unit_s, "long_name": "time of full detachment"}),
        "kinetic_sd": (
            "realisation",
            col("kinetic_sd"),
            {"units": "1", "long_name": "standard deviation of mu(t) after full detachment"},
        ),
        "kinetic_slip_max": (
            "realisation",
            col("kinetic_slip_max"),
            {
                "units": "1",
                "long_name": "largest fraction of contact blocks slipping at once after full detachment",
            },
        ),
        "kinetic_slip_mean": (
            "realisation",
            col("kinetic_slip_mean"),
            {"units": "1", "long_name": "mean fraction of contact blocks slipping after full detachment"},
        ),
        "wall_time": ("realisation", col("wall_time"), {**unit_s, "long_name": "wall time of the run"}),
        "mu": (
            ("realisation", "time"),
            mu,
            {
                "units": "1",
                "long_name": "macroscopic friction coefficient mu(t), NaN after the end "
                "of a shorter realisation",
            },
        ),
        "fraction_slipping": (
            ("realisation", "time"),
            slip,
            {"units": "1", "long_name": "fraction of contact blocks slipping, NaN-padded"},
        ),
    }
    if any(r.archived_first_peak is not None for r in e.realisations):
        # runs taken from a run archive: their series are not kept, their first peak is
        data_vars["mu_s_first_peak"] = (
            "realisation",
            col("archived_first_peak"),
            {"units": "1", "long_name": "first prominent maximum of mu(t) of an archived run"},
        )
    coords = {
        "realisation": ("realisation", np.arange(R)),
        "time": ("time", np.arange(T) * e.sample_interval, unit_s),
    }
    ds = xr.Dataset(data_vars, coords=coords)
    s, d = e.mu_s, e.mu_d
    attrs: dict[str, Any] = {
        "title": "springblock ensemble: realisations of one run with new random coefficients",
        **stamp(commit=True),
        "case": e.case,
        "ensemble_key": ensemble_key(e.spec, R),
        "run_key_base": e.spec.key(),
        "base_seed": int(e.base_seed),
        "realisations": R,
        "surface": json.dumps(_jsonable_surface(e.spec.surface), sort_keys=True),
        "surface_description": e.description,
        "label": e.spec.label,
        "contact_fraction": float(np.mean(e.spec.contact())),
        "mu_s_M_mean": s.mean,
        "mu_s_M_sem": s.sem,
        "mu_s_M_n": s.n,
        "mu_d_M_mean": d.mean,
        "mu_d_M_sem": d.sem,
        "mu_d_M_n": d.n,
        "statistics": "mean over the realisations that define the coefficient; sem = sd(ddof=1)/sqrt(n)",
        "seeds": "springblock.studies.tasks.realisation_seeds(base_seed, realisations)",
    }
    if e.spec.maps:  # only for ensembles with maps: the files of those without stay as they were
        attrs["maps"] = json.dumps(e.spec.maps.fingerprint(), sort_keys=True)
    attrs.update(e.spec.params.to_attrs())
    attrs.update(e.attrs)
    ds.attrs.update(attrs)
    return ds


def _maps(attrs: dict[str, Any]) -> Maps:
    """The maps an ensemble file records (none for one without maps, and for array maps, which
    it records by their hash only: the file's run keys then name them)."""
    try:
        return Maps.from_fingerprint(json.loads(attrs["maps"])) if "maps" in attrs else Maps()
    except ConfigError:
        return Maps()


def ensemble_from_dataset(ds: xr.Dataset) -> EnsembleResult:
    """The ensemble of a dataset made by :func:`ensemble_to_dataset`."""
    params = Parameters.from_attrs(ds.attrs)
    surface = json.loads(ds.attrs["surface"])
    spec = RunSpec(params, surface, str(ds.attrs.get("label", "")), _maps(ds.attrs))
    dt = (
        float(ds["time"].values[1] - ds["time"].values[0])
        if ds.sizes["time"] > 1
        else params.steps_per_sample * params.time_step
    )

    def val(name, k):
        x = float(ds[name].values[k])
        return None if math.isnan(x) else x

    reals = []
    for k in range(ds.sizes["realisation"]):
        mu = ds["mu"].values[k]
        n = _valid_length(mu)
        reals.append(
            Realisation(
                seed=int(ds["seed"].values[k]),
                run_key=str(ds["run_key"].values[k]),
                mu_s=val("mu_s", k),
                mu_d=val("mu_d", k),
                status_s=str(ds["status_mu_s"].values[k]),
                status_d=str(ds["status_mu_d"].values[k]),
                t_peak=val("t_peak", k),
                t_full=val("t_full", k),
                kinetic_sd=val("kinetic_sd", k),
                kinetic_slip_max=val("kinetic_slip_max", k),
                kinetic_slip_mean=val("kinetic_slip_mean", k),
                wall_time=float(ds["wall_time"].values[k]),
                time_step=params.time_step,
                sample_interval=dt,
                mu=mu[:n].copy(),
                slip=ds["fraction_slipping"].values[k][:n].copy(),
                archived_first_peak=val("mu_s_first_peak", k) if "mu_s_first_peak" in ds else None,
            )
        )
    known = set(params.to_attrs()) | _OWN_ATTRS
    extra = {k: v for k, v in ds.attrs.items() if k not in known}
    return EnsembleResult(
        spec=spec,
        base_seed=int(ds.attrs["base_seed"]),
        seeds=[r.seed for r in reals],
        realisations=reals,
        case=str(ds.attrs.get("case", "")),
        attrs=extra,
    )


def save_ensemble(e: EnsembleResult, path: str | Path) -> Path:
    """Write the ensemble's dataset to NetCDF atomically; return the path."""
    return write_netcdf(ensemble_to_dataset(e), path)


def load_ensemble(path: str | Path) -> EnsembleResult:
    """Read an ensemble file; a missing or unreadable file is a SpringblockError naming it."""
    return read_netcdf(path, ensemble_from_dataset, "ensemble")


def csv_rows(e: EnsembleResult) -> list[dict[str, Any]]:
    """One row per realisation of ``e`` (see :data:`CSV_COLUMNS`)."""
    p = e.params
    c = e.spec.surface
    sizes = ";".join(f"{k}={v}" for k, v in c.items() if k not in ("pattern", "array"))
    rows = []
    for r in e.realisations:
        rows.append(
            {
                "case": e.case,
                "run_key": r.run_key,
                "pattern": c["pattern"],
                "sizes": sizes,
                "surface": e.description,
                "sliding_angle_deg": p.sliding_angle,
                "nx": p.nx,
                "ny": p.ny,
                "pressure_Pa": p.pressure,
                "slider_velocity_m_s": p.slider_velocity,
                "damping_mode": p.damping_mode,
                "damping_ratio": p.damping_ratio,
                "seed": r.seed,
                "mu_s": "" if r.mu_s is None else repr(float(r.mu_s)),
                "mu_d": "" if r.mu_d is None else repr(float(r.mu_d)),
                "status_mu_s": r.status_s,
                "status_mu_d": r.status_d,
            }
        )
    return rows


def write_csv(ensembles: Iterable[EnsembleResult], path: str | Path) -> Path:
    """A tidy CSV of several ensembles, one row per realisation, written atomically."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CSV_COLUMNS, lineterminator="\n")
    w.writeheader()
    for e in ensembles:
        w.writerows(csv_rows(e))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_text_atomic(path, buf.getvalue())


def read_csv(path: str | Path) -> list[dict[str, Any]]:
    """Rows of :func:`write_csv`, with numbers converted (empty coefficient -> None)."""
    ints = ("nx", "ny", "seed")
    floats = ("sliding_angle_deg", "pressure_Pa", "slider_velocity_m_s", "damping_ratio")
    rows = []
    with open(path, newline="", encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            out: dict[str, Any] = dict(row)
            for k in ints:
                out[k] = int(row[k])
            for k in floats:
                out[k] = float(row[k])
            for k in ("mu_s", "mu_d"):
                out[k] = float(row[k]) if row[k] else None
            rows.append(out)
    return rows


def _valid_length(x: np.ndarray) -> int:
    """Length of a NaN-padded series (a run's own samples are never NaN unless it blew up, in
    which case its record ends at the blow-up anyway)."""
    finite = np.flatnonzero(~np.isnan(x))
    return int(finite[-1]) + 1 if finite.size else 0


def _jsonable_surface(surface: dict[str, Any]) -> dict[str, Any]:
    out = dict(surface)
    if "array" in out:  # a mask given as an array: keep it as nested lists of 0/1
        out["array"] = np.asarray(out["array"]).astype(int).tolist()
    return out
