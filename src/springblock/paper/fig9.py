"""Figure 9 of the paper (table 8): rectangular pillars sliding along x and along y.

Sets s1 (8, 2, 4, 4), s2 (12, 3, 6, 6), s3 (16, 4, 8, 8), s4 (8, 2, 4, 6) as (n_px, n_py, n_gx,
n_gy): the long side of the pillars is along x. (mu_s)_M is normalised by the smooth surface
sliding in the same direction under the same mesh and realisations. Only the static coefficient
is shown, so runs stop shortly after full detachment.
"""

from __future__ import annotations

from springblock.model.params import Parameters
from springblock.paper.plots import pillars_figure
from springblock.paper.registry import FigureOutput, register
from springblock.paper.report import ensemble_table, save_figure_data, size_note, write_summary
from springblock.paper.verdicts import Check, compare, verdict_from
from springblock.studies.stats import difference
from springblock.studies.tasks import RunSpec
from springblock.surface import TABLE_8


def settings(ctx):
    """(mesh N, realisations, kinetic duration [s], the sets of table 8) at the context's size."""
    n = ctx.pick(tiny=12, quick=24, report=24, full=120)
    R = ctx.R(tiny=2, quick=2, report=4, full=10)
    sets = ["s1", "s4"] if ctx.size == "tiny" else list(TABLE_8)
    return n, R, 2e-5, sets


def surface_of(s: str) -> dict:
    """The ``[surface]`` table of set ``s`` of table 8."""
    px, py, gx, gy = TABLE_8[s]
    return {"pattern": "rectangular_pillars", "n_px": px, "n_py": py, "n_gx": gx, "n_gy": gy}


@register("fig9", "rectangular pillars of table 8, sliding along x and y, normalised static coefficient")
def fig9(ctx):
    """Figure 9: rectangular pillars of table 8 sliding along x and along y."""
    name = "fig9"
    n, R, kin, sets = settings(ctx)
    cases = []
    for a, tag in ((0.0, "x"), (90.0, "y")):
        p = Parameters(nx=n, ny=n, kinetic_duration=kin, sliding_angle=a)
        cases.append((f"smooth, {tag}", RunSpec(p, "smooth")))
        cases += [(f"{s}, {tag}", RunSpec(p, surface_of(s))) for s in sets]
    ens = ctx.ensembles(cases, R, name)
    norm = {c: f"smooth, {c.rsplit(', ', 1)[1]}" for c in ens if not c.startswith("smooth")}
    d = ctx.fig_dir(name)
    files = save_figure_data(ctx, name, ens, normalise=norm)
    rx = [ens[f"{s}, x"].normalised(ens["smooth, x"], "mu_s") for s in sets]
    ry = [ens[f"{s}, y"].normalised(ens["smooth, y"], "mu_s") for s in sets]
    labels = [f"{s}\n{TABLE_8[s]}" for s in sets]
    files.append(
        pillars_figure(
            labels,
            rx,
            ry,
            d / f"{name}.png",
            f"Fig. 9: rectangular pillars (n_px, n_py, n_gx, n_gy), {n} x {n}, {R} realisations",
        )
    )
    nums = "; ".join(f"{s}: x {a.format(3)}, y {b.format(3)}" for s, a, b in zip(sets, rx, ry))
    checks = [
        Check(
            "Fig 9: static friction much lower with the long side along the sliding direction (x)",
            nums,
            verdict_from([compare(a, b) for a, b in zip(rx, ry)], -1),
        )
    ]
    grow = [s for s in ("s1", "s2", "s3") if s in sets]
    if len(grow) >= 2:
        ix = [sets.index(s) for s in grow]
        mean_xy = [((rx[i].value + ry[i].value) / 2) for i in ix]
        dec = [compare(rx[j], rx[i]) for i, j in zip(ix, ix[1:])] + [
            compare(ry[j], ry[i]) for i, j in zip(ix, ix[1:])
        ]
        checks.append(
            Check(
                "Fig 9: larger pillars (s1 -> s2 -> s3) lower the static friction further",
                "; ".join(
                    f"{s}: x {rx[i].format(3)}, y {ry[i].format(3)}, mean {m:.3f}"
                    for s, i, m in zip(grow, ix, mean_xy)
                ),
                verdict_from(dec, -1),
            )
        )
        gaps = [difference(ry[i], rx[i]) for i in ix]
        shrink = [compare(gaps[b], gaps[a]) for a, b in zip(range(len(ix)), range(1, len(ix)))]
        checks.append(
            Check(
                "Fig 9: larger pillars shrink the x/y difference",
                "y - x: " + ", ".join(f"{s}: {g[0]:+.3f} ± {g[1]:.3f}" for s, g in zip(grow, gaps)),
                verdict_from(shrink, -1),
            )
        )
    else:
        checks.append(
            Check(
                "Fig 9: larger pillars lower the static friction and shrink the x/y difference",
                f"sets here: {sets}",
                "not tested at this size",
            )
        )
    table = [
        f"{s} {TABLE_8[s]}: sliding along x {a.format(3)}, along y {b.format(3)}"
        for s, a, b in zip(sets, rx, ry)
    ]
    table += ["", "raw coefficients:"] + ensemble_table(ens)
    setup = [
        f"{size_note(ctx, n)}, default parameters; rectangular pillars of table 8"
        + (" (sets s1 and s4 only, size 'tiny')" if ctx.size == "tiny" else ""),
        f"{R} realisations per set and direction, the same seeds everywhere; runs end {kin * 1e3:g} ms after "
        "full detachment (only (mu_s)_M is used); normalised by the smooth surface sliding the same way",
    ]
    files.append(write_summary(ctx, name, "rectangular pillars along x and y", setup, table, checks))
    return FigureOutput(name, files, checks=checks)
