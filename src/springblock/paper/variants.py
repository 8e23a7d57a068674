"""The modelling choices the paper leaves open, as variants of a recipe's runs (issue: the
sensitivity table of docs/reproduction.md).

A :class:`Variant` changes every run a recipe asks for (its parameters, its mesh or its mask)
and may re-read each finished realisation (``post``); :class:`~springblock.paper.context.Context`
applies it in ``ensembles`` when given one, so that any recipe runs under it unchanged.

- ``paper``: the recipe as it is (the reference column);
- ``exact``: ``stiffness = "exact"`` (K_int = 3/4 E l_z, the mesh's Young's modulus E);
- ``second-half``: (mu_d)_M as the mean of the sampled mu(t) over the second half of the kinetic
  window only (the same runs as ``paper``: no run of its own);
- ``no-redraw``: ``redraw_on_restick = false`` (a block keeps its coefficients when it sticks);
- ``mesh-5/6``, ``mesh-7/6``: every mesh N x N becomes round(5/6 N) or round(7/6 N) (100 and 140
  at the paper's 120); pattern sizes in blocks unchanged;
- ``h-half``: the time step halved (5e-9 s at the paper's 1e-8 s);
- ``shifted``: every mask rolled by half its period along x and along y (the mesh's edges cut
  the pattern elsewhere).

Periods that do not divide the mesh are not a variant of a whole figure (a figure's patterns
have no common fitting mesh, and each must be normalised on its own mesh): the
``sensitivity-fitting`` study (:mod:`springblock.paper.sensitivity`) runs those patterns on
:func:`fitting_mesh` beside the recipe's mesh.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from springblock.errors import ConfigError
from springblock.studies.ensemble import EnsembleResult
from springblock.studies.realisation import Realisation, require_series
from springblock.studies.tasks import RunSpec
from springblock.surface.spec import canonical, from_spec


@dataclass(frozen=True)
class Variant:
    """One column of the sensitivity table: ``params`` replaced in every run, meshes scaled by
    ``mesh``, masks rolled by half a period where ``masks == "shift"``, realisations re-read by
    ``post``."""

    name: str
    title: str
    params: dict[str, Any] = field(default_factory=dict)
    mesh: float = 1.0
    masks: str = ""
    post: Callable[[Realisation], Realisation] | None = None

    def spec(self, spec: RunSpec, folder: Path) -> RunSpec:
        """The run ``spec`` under this variant (mask files, if any, written into ``folder``)."""
        p = spec.params
        if self.params:
            p = p.replace(**self.params)
        if self.mesh != 1.0:
            p = p.replace(nx=round(p.nx * self.mesh), ny=round(p.ny * self.mesh))
        surface = spec.surface
        if self.masks == "shift":
            surface = shifted(surface, p.nx, p.ny, folder)
        return RunSpec(p, surface, spec.label)

    def ensemble(self, e: EnsembleResult) -> EnsembleResult:
        """The ensemble ``e`` with every realisation re-read by ``post`` (``e`` itself without)."""
        if self.post is None:
            return e
        return dataclasses.replace(e, realisations=[self.post(r) for r in e.realisations])


def periods(surface: Any) -> tuple[int, int]:
    """The periods (blocks along x, along y; 0 where there is none) of a pattern of the paper."""
    c = canonical(surface)
    kind = c["pattern"]
    if kind == "smooth":
        return 0, 0
    if kind in ("transversal_grooves", "longitudinal_grooves", "square_cavities", "square_pillars"):
        w = c["n_g"] + c["n_p"]
        return {"transversal_grooves": (w, 0), "longitudinal_grooves": (0, w)}.get(kind, (w, w))
    if kind == "rectangular_pillars":
        return c["n_px"] + c["n_gx"], c["n_py"] + c["n_gy"]
    if kind == "tread":  # stripes along x, segments of n_d along y alternating
        return c["n_g"] + c["n_p"], 2 * c["n_d"]
    raise ConfigError("surface", f"no known period for pattern {kind!r} (the sensitivity study)")


def shifted(surface: Any, nx: int, ny: int, folder: Path) -> Any:
    """``surface`` on an nx x ny mesh rolled by half its periods along x and y, as a ``.npy``
    mask file in ``folder/masks`` (written once); the smooth surface unchanged."""
    px, py = periods(surface)
    if px == py == 0:
        return surface
    label = "_".join(f"{k}{v}" for k, v in canonical(surface).items())
    path = folder / "masks" / f"{label}_N{nx}x{ny}_shifted.npy"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        np.save(path, np.roll(from_spec(surface, nx, ny), (px // 2, py // 2), axis=(0, 1)))
    return {"pattern": "mask", "file": str(path)}


def fitting_mesh(surface: Any, n: int) -> int:
    """The mesh size nearest ``n`` (the smaller one on a tie) that every period of ``surface``
    divides; ``n`` itself when they do (and for the smooth surface)."""
    ps = [p for p in periods(surface) if p]
    if not ps:
        return n
    step = math.lcm(*ps)
    below = (n // step) * step
    above = below + step
    if below == n:
        return n
    if below == 0:
        return above
    return below if n - below <= above - n else above


def second_half(r: Realisation) -> Realisation:
    """``r`` with (mu_d)_M the mean of its sampled mu(t) over the second half of the kinetic
    window (from full detachment to the last sample)."""
    if r.mu_d is None or not r.fully_detached:
        return r
    require_series(r, "(mu_d)_M over the second half of the kinetic window")
    t = np.arange(len(r.mu)) * r.sample_interval
    good = np.isfinite(r.mu)
    t_end = t[good][-1]
    keep = good & (t >= r.t_full + 0.5 * (t_end - r.t_full))
    if not keep.any():
        return r
    return dataclasses.replace(r, mu_d=float(np.mean(r.mu[keep])))


VARIANTS: dict[str, Variant] = {
    v.name: v
    for v in (
        Variant("paper", "as in the report"),
        Variant("exact", 'stiffness = "exact"', params={"stiffness": "exact"}),
        Variant("second-half", "(mu_d)_M over the second half of the kinetic window", post=second_half),
        Variant("no-redraw", "redraw_on_restick = false", params={"redraw_on_restick": False}),
        Variant("mesh-5/6", "mesh 5/6 N (100 at N = 120)", mesh=5 / 6),
        Variant("mesh-7/6", "mesh 7/6 N (140 at N = 120)", mesh=7 / 6),
        Variant("h-half", "time step h / 2 (5e-9 s)", params={"time_step": 5e-9}),
        Variant("shifted", "masks shifted by half a period", masks="shift"),
    )
}
