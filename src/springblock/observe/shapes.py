"""The deformed shape of the regions of a pattern (pillars, cavities): is a square a trapezoid?

A region is a 4-connected cluster of blocks of a boolean mask (nx, ny), i along x (the sliding
direction at angle 0) and j along y. Its *back* edge is its first column i_b, its *front* edge
its last column i_f (forward is +x, the slider's direction). The width of an edge is the distance
along y between its two end blocks j_lo and j_hi, deformed:

    w = (j_hi - j_lo) l + u_y[i, j_hi] - u_y[i, j_lo]

A square region deforms into a trapezoid with the greater base forward when the front edge is
wider than the back one. :func:`trapezoid_asymmetry` gives, per region, (w_f - w_b) / w_0 with
w_0 the undeformed width: positive for the greater base forward.

A region of stuck blocks does not move at all (before motion every contact block is held at its
rest position): the shape it *tends to* is read from the transversal force on its blocks instead,
the same formula with the y component of the surface stress in place of u_y (sigma_y / P, with
``spacing = 1``: per block spanned), whose sign says the same thing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from springblock.observe.fronts import clusters


@dataclass(frozen=True)
class Trapezoid:
    """The front-against-back asymmetry of the regions of a mask: ``values`` one per region (that
    does not touch the mesh edge and spans at least two columns and two rows), their ``mean`` and
    ``sd``; ``front_strain`` and ``back_strain`` the mean relative change of width of the front
    and back edges."""

    values: tuple[float, ...]
    mean: float
    sd: float
    front_strain: float
    back_strain: float

    @property
    def n(self) -> int:
        """The number of regions measured."""
        return len(self.values)


def trapezoid_asymmetry(uy: np.ndarray, region: np.ndarray, spacing: float) -> Trapezoid:
    """(w_f - w_b) / w_0 of every region of ``region`` (module docstring), from the y
    displacement ``uy`` [m] and the block spacing [m] (or from a transversal stress, module
    docstring)."""
    region = np.asarray(region, bool)
    nx, ny = region.shape
    lab = clusters(region)
    values, fronts, backs = [], [], []
    for k in range(1, int(lab.max()) + 1):
        ii, jj = np.nonzero(lab == k)
        if ii.min() == 0 or jj.min() == 0 or ii.max() == nx - 1 or jj.max() == ny - 1:
            continue  # cut by the mesh edge: not the pattern's shape
        if ii.max() == ii.min() or jj.max() == jj.min():
            continue
        strain = {}
        for name, i in (("back", ii.min()), ("front", ii.max())):
            js = jj[ii == i]
            lo, hi = js.min(), js.max()
            w0 = (hi - lo) * spacing
            strain[name] = (uy[i, hi] - uy[i, lo]) / w0
        values.append(strain["front"] - strain["back"])
        fronts.append(strain["front"])
        backs.append(strain["back"])
    if not values:
        nan = float("nan")
        return Trapezoid((), nan, nan, nan, nan)
    v = np.asarray(values)
    return Trapezoid(
        tuple(float(x) for x in v),
        float(v.mean()),
        float(v.std(ddof=1)) if v.size > 1 else float("nan"),
        float(np.mean(fronts)),
        float(np.mean(backs)),
    )
