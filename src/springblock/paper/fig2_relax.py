"""Figure 2's text claim about the kinetic phase: the regions of compression and tension frozen in
at full detachment "tend to relax during the subsequent kinetic phase ... and regions of residual
stress remain" (paper section 3.2).

fig2-relax
    smooth 120 x 120, R realisations; a first run finds full detachment t_full, a second (the same
    run) takes snapshots of Delta / l_x from t_full to the end of the kinetic phase. At each time:
    the rms of Delta / l_x about its mean over the mesh (a uniform strain is no region of
    compression or tension), and its correlation with the field at t_full (what is left of the
    pattern frozen in at detachment).
"""

from __future__ import annotations

import numpy as np

from springblock.io import write_text_atomic
from springblock.model.params import Parameters
from springblock.observe.fields import longitudinal_deformation
from springblock.paper.registry import FigureOutput, register
from springblock.paper.report import size_note, write_summary
from springblock.paper.verdicts import Check, fmt
from springblock.studies.stats import Stat
from springblock.studies.tasks import RunSpec, execute

# Snapshot times after full detachment, as fractions of the kinetic phase.
FRACTIONS = (0.0, 0.125, 0.25, 0.5, 0.75, 1.0)


@register("fig2-relax", "relaxation of the residual deformation in the kinetic phase (section 3.2)")
def fig2_relax(ctx):
    """The rms and the memory of Delta / l_x through the kinetic phase, and the two verdicts."""
    name = "fig2-relax"
    n = ctx.pick(tiny=12, quick=40, report=120, full=120)
    kin = ctx.pick(tiny=2e-5, quick=2e-4, report=4e-4, full=4e-4)
    R = ctx.R(tiny=2, quick=2, report=3, full=5)
    p0 = ctx.adjust(Parameters(nx=n, ny=n, kinetic_duration=kin))
    h = p0.time_step
    rms = np.full((R, len(FRACTIONS)), np.nan)
    corr = np.full((R, len(FRACTIONS)), np.nan)
    rows = ["seed,fraction,time_s,rms_about_mean,correlation_with_t_full"]
    for k in range(R):
        params = p0.replace(seed=ctx.seed(k))
        ctx.log(f"{name}: smooth {n} x {n}, seed {params.seed}: first run")
        t_full = execute(RunSpec(params, "smooth", name)).coefficients.t_full
        if t_full is None:
            raise RuntimeError(f"{name}: the run of seed {params.seed} did not reach full detachment")
        # the last time one step early, so that it is inside the run
        times = [min(t_full + f * kin, t_full + kin - h) for f in FRACTIONS]
        second = execute(RunSpec(params.replace(snapshot_times=tuple(times)), "smooth", name))
        ds = second.to_dataset()
        fields = []
        for t in times:
            s = int(np.argmin(np.abs(ds["snapshot_time"].values - round(t / h) * h)))
            ux = ds["displacement"].values[s][0]
            f = longitudinal_deformation(ux, params.spacing)
            fields.append(f - f.mean())
        for m, (t, f) in enumerate(zip(times, fields)):
            rms[k, m] = float(np.sqrt(np.mean(f**2)))
            corr[k, m] = float(np.corrcoef(fields[0].ravel(), f.ravel())[0, 1])
            rows.append(f"{params.seed},{FRACTIONS[m]},{t!r},{rms[k, m]!r},{corr[k, m]!r}")
    ratio = Stat.of(list(rms[:, -1] / rms[:, 0]))
    mem = Stat.of(list(corr[:, -1]))
    table = [
        f"after {f * kin * 1e3:.3f} ms: rms of Delta/l_x about its mean {fmt(Stat.of(list(rms[:, m])), 6)}, "
        f"correlation with t_full {fmt(Stat.of(list(corr[:, m])), 3)}"
        for m, f in enumerate(FRACTIONS)
    ]
    # the frozen-in pattern fades when it keeps less than half its correlation; the amplitude
    # relaxes when the rms falls significantly
    fades = mem.n > 0 and mem.mean < 0.5
    shrinks = ratio.n > 1 and ratio.mean + 2 * ratio.sem < 1
    if fades and shrinks:
        relax = "yes"
    elif fades:
        relax = (
            "partly: the regions frozen in at full detachment fade (their pattern is gone), but the "
            "rms does not fall: new regions of compression and tension take their place"
        )
    else:
        relax = "no"
    checks = [
        Check(
            "Fig 2 (text): the regions of compression and tension frozen in at full detachment tend to "
            "relax in the kinetic phase",
            f"{kin * 1e3:g} ms after full detachment: correlation of Delta/l_x with the field at full "
            f"detachment {fmt(mem, 3)}; its rms about the mean over that at full detachment "
            f"{fmt(ratio, 3)} ({R} realisations)",
            relax,
        ),
        Check(
            "Fig 2 (text): regions of residual stress remain",
            f"the rms at the end is {fmt(ratio, 3)} of that at full detachment (correlation with the "
            f"field at full detachment {fmt(mem, 3)}: the regions that remain are new ones)",
            "yes" if ratio.mean > 0.1 else "no",
        ),
    ]
    d = ctx.fig_dir(name)
    files = [write_text_atomic(d / f"{name}.csv", "\n".join(rows) + "\n")]
    setup = [
        f"smooth, {size_note(ctx, n)}, default parameters, kinetic phase {kin * 1e3:g} ms, {R} "
        f"realisations; snapshots at t_full + {list(FRACTIONS)} x the kinetic phase"
    ]
    files.append(write_summary(ctx, name, "relaxation in the kinetic phase", setup, table, checks))
    return FigureOutput(name, files, checks=checks)
