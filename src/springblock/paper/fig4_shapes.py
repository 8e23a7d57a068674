"""Figure 4's text claim about shapes: before motion, the structure around a square cavity deforms
into a trapezoid with the greater base in the forward direction, a square pillar into one with the
smaller base forward (paper section 4.1).

fig4-shapes
    square cavities and square pillars n_g = n_p = 10 on the paper's 120 x 120 mesh, R
    realisations each, the snapshot the last at which no contact block has moved (as fig4); per
    cavity (the region of non-contact blocks, which move) the front-against-back asymmetry of the
    deformed width, (w_f - w_b) / w_0, and per pillar (contact blocks, held at rest before motion,
    so that they cannot deform) the same asymmetry of the transversal stress sigma_y / P on its
    blocks, the shape it tends to (:mod:`springblock.observe.shapes`).
"""

from __future__ import annotations

import math

import numpy as np

from springblock.io import write_text_atomic
from springblock.model.params import Parameters
from springblock.observe.fields import last_snapshot_at_rest
from springblock.observe.shapes import trapezoid_asymmetry
from springblock.paper.fig4 import FRACTIONS
from springblock.paper.registry import FigureOutput, register
from springblock.paper.report import size_note, write_summary
from springblock.paper.verdicts import Check
from springblock.studies.stats import Stat
from springblock.studies.tasks import RunSpec, execute

# The structures and which of their blocks make the shape: a cavity is a hole (its non-contact
# blocks), a pillar its contact blocks; the sign of (w_f - w_b) that the paper states.
STRUCTURES = (("square_cavities", False, +1), ("square_pillars", True, -1))


@register("fig4-shapes", "trapezoidal deformation of cavities and pillars before motion (section 4.1)")
def fig4_shapes(ctx):
    """The asymmetry of every cavity and pillar before motion, its mean over the realisations and
    the verdicts on the two shapes the paper describes."""
    name = "fig4-shapes"
    n = ctx.pick(tiny=12, quick=40, report=80, full=120)
    ng = ctx.pick(tiny=3, quick=10, report=10, full=10)
    R = ctx.R(tiny=1, quick=1, report=2, full=3)
    p0 = ctx.adjust(Parameters(nx=n, ny=n))
    T = p0.static_time_estimate
    rows = ["pattern,seed,time_s,regions,mean_asymmetry,front_strain,back_strain"]
    per, checks, table = {}, [], []
    for pattern, contact_side, sign in STRUCTURES:
        surf = {"pattern": pattern, "n": ng}
        means = []
        for k in range(R):
            seed = ctx.seed(k)
            params = p0.replace(seed=seed, duration=T, snapshot_times=tuple(f * T for f in FRACTIONS))
            ctx.log(f"{name}: {pattern} n = {ng}, {n} x {n}, seed {seed}")
            res = execute(RunSpec(params, surf, f"{name} {pattern}"))
            ds = res.to_dataset()
            s = last_snapshot_at_rest(ds, res.contact)
            if s is None:
                raise RuntimeError(f"{name}: every snapshot of {pattern} is after the first slip")
            if contact_side:  # stuck blocks: the shape the transversal stress drives them to
                sigma_y = ds["stress"].values[s][1] / params.pressure
                tz = trapezoid_asymmetry(sigma_y, res.contact, 1.0)
            else:  # the free blocks of the cavities move: their deformed shape
                tz = trapezoid_asymmetry(ds["displacement"].values[s][1], ~res.contact, params.spacing)
            t = float(ds["snapshot_time"].values[s])
            rows.append(f"{pattern},{seed},{t!r},{tz.n},{tz.mean!r},{tz.front_strain!r},{tz.back_strain!r}")
            table.append(
                f"{pattern} seed {seed}, t = {t * 1e3:.4f} ms: {tz.n} regions, (w_f - w_b)/w_0 = "
                f"{tz.mean:+.3e} (sd over regions {tz.sd:.1e}); width change front {tz.front_strain:+.3e}, "
                f"back {tz.back_strain:+.3e}"
            )
            means.append(tz.mean)
        per[pattern] = Stat.of(means)
        st = per[pattern]
        word = "greater" if sign > 0 else "smaller"
        sem = st.sem if math.isfinite(st.sem) else 0.0
        ok = st.n > 0 and np.sign(st.mean) == sign and abs(st.mean) > 2 * sem
        checks.append(
            Check(
                f"Fig 4 (text): {pattern.replace('_', ' ')} deform into a trapezoid with the {word} base "
                "in the forward direction",
                f"(w_f - w_b)/w_0 = {st.mean:+.3e} ± {st.sem:.1e} over {st.n} realisation(s) "
                f"(mean over the {'pillars' if contact_side else 'cavities'} away from the mesh edge; "
                + (
                    "transversal stress sigma_y/P on the stuck pillar blocks)"
                    if contact_side
                    else "displacement)"
                ),
                "yes" if ok else "no",
            )
        )
    d = ctx.fig_dir(name)
    files = [write_text_atomic(d / f"{name}.csv", "\n".join(rows) + "\n")]
    setup = [
        f"square cavities and square pillars n_g = n_p = {ng}, {size_note(ctx, n)}, default parameters, "
        f"{R} realisation(s); snapshot: the last of a grid up to the static time scale at which no "
        "contact block has moved (as fig4); forward = +x, the sliding direction"
    ]
    files.append(write_summary(ctx, name, "trapezoidal deformation before motion", setup, table, checks))
    return FigureOutput(name, files, checks=checks)
