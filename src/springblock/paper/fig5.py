"""Figures 5a and 5b of the paper: normalised (mu_s)_M and (mu_d)_M against n_g = n_p for the
four single-level structures (transversal and longitudinal grooves, square cavities, square
pillars), each divided by the smooth surface under the same mesh and realisations.

Both figures come from the same runs (cached under ``<out>/ensembles``): running fig5a then
fig5b, or ``all``, computes them once.
"""

from __future__ import annotations

import math

import numpy as np

from springblock.errors import ConfigError
from springblock.model.params import Parameters
from springblock.paper.plots import normalised_vs_ng_figure
from springblock.paper.registry import FigureOutput, register
from springblock.paper.report import ensemble_table, save_figure_data, size_note, write_summary
from springblock.paper.verdicts import Check, compare, fmt, verdict_from
from springblock.studies.stats import Ratio
from springblock.studies.tasks import RunSpec

STRUCTURES = ("transversal_grooves", "longitudinal_grooves", "square_cavities", "square_pillars")
SHORT = {
    "transversal_grooves": "T",
    "longitudinal_grooves": "L",
    "square_cavities": "C",
    "square_pillars": "P",
}


def settings(ctx):
    """(mesh N, the n_g values, realisations, kinetic duration [s]) at the context's size."""
    n = ctx.pick(tiny=8, quick=24, report=40, full=120)
    ngs = ctx.pick(
        tiny=[1, 2],
        quick=[1, 2, 3, 6],
        report=[1, 2, 3, 4, 6, 10],
        full=[1, 2, 3, 4, 5, 6, 8, 10, 12, 15, 20, 30],
    )
    R = ctx.R(tiny=2, quick=2, report=4, full=10)
    kin = ctx.pick(tiny=2e-5, quick=1e-4, report=2e-4, full=4e-4)
    return n, ngs, R, kin


# The order in which the n_g values are computed (each for the four structures): the values the
# paper's claims turn on first, so that an interrupted full-size run (hours; finished ensembles
# are cached and resumed) has answered the most questions. The files list them in n_g order.
PRIORITY = (1, 2, 4, 10, 20, 6, 3, 30, 8, 12, 5, 15)


def _run(ctx):
    n, ngs, R, kin = settings(ctx)
    p = Parameters(nx=n, ny=n, kinetic_duration=kin)
    order = sorted((ng for ng in ngs if ng < n), key=lambda g: (PRIORITY + (g,)).index(g))
    work = [("smooth", RunSpec(p, "smooth"))]
    work += [(f"{s} n_g={ng}", RunSpec(p, {"pattern": s, "n": ng})) for ng in order for s in STRUCTURES]
    ens = ctx.ensembles(work, R, "fig5", partial=True)
    if "smooth" not in ens:
        raise ConfigError(
            "available", "fig5: the smooth reference is not finished yet; nothing to normalise by"
        )
    # with --available, the n_g values finished for all four structures (the others are left out)
    ngs = [ng for ng in ngs if ng < n and all(f"{s} n_g={ng}" in ens for s in STRUCTURES)]
    if not ngs:
        raise ConfigError(
            "available", "fig5: no n_g is finished for all four structures yet; nothing to plot"
        )
    cases = ["smooth"] + [f"{s} n_g={ng}" for s in STRUCTURES for ng in ngs]
    return n, ngs, R, kin, {c: ens[c] for c in cases}


def _series(ens, ngs, which):
    sm = ens["smooth"]
    return {
        s: [(ng, ens[f"{s} n_g={ng}"].normalised(sm, which)) for ng in ngs if f"{s} n_g={ng}" in ens]
        for s in STRUCTURES
    }


def _files(ctx, name, ens):
    extra = {
        "pattern": [e.spec.surface["pattern"] for e in ens.values()],
        "n_g": [e.spec.surface.get("n_g", 0) for e in ens.values()],
    }
    return save_figure_data(
        ctx, name, ens, extra=extra, normalise={c: "smooth" for c in ens if c != "smooth"}
    )


def _table(series, which):
    lines = []
    for s, pts in series.items():
        lines.append(f"{s:<22s} " + "  ".join(f"n_g={ng}: {r.format(3)}" for ng, r in pts))
    return lines


def _setup_lines(ctx, n, ngs, R, kin):
    lines = [
        f"{size_note(ctx, n)}, default parameters (P = 0.05 MPa, v = 0.05 cm/s, gamma/omega = 0.09)",
        f"n_g = n_p in {ngs}; {R} realisations per point, the same seeds for every pattern and the smooth "
        f"surface; kinetic phase {kin * 1e3:g} ms after full detachment",
        "normalised = (mean over realisations) / (smooth mean), error propagated from both standard errors",
    ]
    left = sorted({int(c.rsplit("=", 1)[1]) for c in ctx.missing.get("fig5", [])} - set(ngs))
    if left:
        lines.append(f"PARTIAL (--available): n_g = {left} not finished for every structure yet, left out")
    return lines


def _at(series, s, ng):
    for g, r in series[s]:
        if g == ng:
            return r
    return None


def _figure(ctx, name: str, which: str, title: str, check) -> FigureOutput:
    """Figure 5a (``which`` = "mu_s") or 5b ("mu_d") from the shared runs."""
    n, ngs, R, kin, ens = _run(ctx)
    ser = _series(ens, ngs, which)
    d = ctx.fig_dir(name)
    files = _files(ctx, name, ens)
    tex = {"mu_s": r"\mu_s", "mu_d": r"\mu_d"}[which]
    files.append(
        normalised_vs_ng_figure(
            ser,
            d / f"{name}.png",
            rf"$({tex})_M$ / $({tex})_M$ smooth",
            f"Fig. {name[3:]}: normalised {title} friction, {n} x {n}, {R} realisations",
        )
    )
    checks = check(ser, ngs)
    table = [f"smooth: (mu_s)_M = {fmt(ens['smooth'].mu_s, 4)}, (mu_d)_M = {fmt(ens['smooth'].mu_d, 4)}"]
    table += _table(ser, which) + ["", "raw coefficients:"] + ensemble_table(ens)
    files.append(
        write_summary(
            ctx, name, f"normalised ({which})_M against n_g", _setup_lines(ctx, n, ngs, R, kin), table, checks
        )
    )
    return FigureOutput(name, files, checks=checks)


@register("fig5a", "normalised static coefficient against n_g for the four single-level structures")
def fig5a(ctx):
    """Figure 5a: normalised (mu_s)_M against n_g for the four structures."""
    return _figure(ctx, "fig5a", "mu_s", "static", static_checks)


@register("fig5b", "normalised dynamic coefficient against n_g for the four single-level structures")
def fig5b(ctx):
    """Figure 5b: normalised (mu_d)_M against n_g for the four structures."""
    return _figure(ctx, "fig5b", "mu_d", "dynamic", lambda ser, ngs: dynamic_checks(ser))


# ----------------------------------------------------------------------------------------------
# Claims
# ----------------------------------------------------------------------------------------------


def static_checks(ser, ngs) -> list[Check]:
    """The claims of figure 5a from ``ser`` (structure -> [(n_g, Ratio)]) at the sizes ``ngs``."""
    checks = []
    # (1) dip near n_g ~ 2: below n_g = 1 and below the next size >= 4
    above = [g for g in ngs if g >= 4]
    if 1 in ngs and 2 in ngs and above:
        g4 = above[0]
        signs, parts = [], []
        for s in STRUCTURES:
            r1, r2, r4 = _at(ser, s, 1), _at(ser, s, 2), _at(ser, s, g4)
            if None in (r1, r2, r4):
                continue
            a, b = compare(r2, r1), compare(r2, r4)
            signs.append(-1 if (a == -1 and b == -1) else (1 if (a == 1 or b == 1) else 0))
            parts.append(f"{SHORT[s]}: {r1.format(3)} / {r2.format(3)} / {r4.format(3)}")
        checks.append(
            Check(
                "Fig 5a: the static coefficient dips near n_g ~ 2",
                f"normalised (mu_s)_M at n_g = 1 / 2 / {g4}: "
                + "; ".join(parts)
                + " (dip: n_g=2 below both neighbours)",
                verdict_from(signs, want=-1),
            )
        )
    else:
        checks.append(
            Check(
                "Fig 5a: the static coefficient dips near n_g ~ 2",
                f"n_g here: {ngs}",
                "not tested at this size (needs n_g = 1, 2 and a size >= 4)",
            )
        )
    # (1b) the other reading of the caption: the decrease sets in around n_g ~ 2
    if 2 in ngs and above:
        g4 = above[0]
        signs = [compare(_at(ser, s, 2), _at(ser, s, g4)) for s in STRUCTURES]
        checks.append(
            Check(
                "Fig 5a (other reading of the caption: 'the decrease of static friction for n_g ~ 2'): "
                f"the static coefficient falls from n_g = 2 to n_g = {g4} for every structure",
                "; ".join(
                    f"{SHORT[s]}: {_at(ser, s, 2).format(3)} -> {_at(ser, s, g4).format(3)}"
                    for s in STRUCTURES
                ),
                verdict_from(signs, 1),
            )
        )
    # (2) non-monotonic for larger n_g: after its minimum the curve rises again, significantly
    if len(ngs) >= 3:
        parts, found = [], []
        for s in STRUCTURES:
            pts = ser[s]
            kmin = min(range(len(pts)), key=lambda i: pts[i][1].value)
            rises = [g for g, r in pts[kmin + 1 :] if compare(r, pts[kmin][1]) == 1]
            found.append(bool(rises))
            parts.append(
                f"{SHORT[s]}: minimum {pts[kmin][1].format(3)} at n_g={pts[kmin][0]}, significantly "
                f"higher after it at n_g = {rises or 'none'}"
            )
        v = "yes" if all(found) else ("partly" if any(found) else "no (monotonic within the error bars)")
        checks.append(
            Check(
                "Fig 5a: non-monotonic for larger n_g (the paper: n_g > 6): after a minimum the "
                "static coefficient rises again",
                "; ".join(parts) + f" (largest n_g here {ngs[-1]})",
                v,
            )
        )
    else:
        checks.append(
            Check(
                "Fig 5a: non-monotonic for larger n_g",
                f"n_g here: {ngs}",
                "not tested at this size (needs at least three sizes)",
            )
        )
    # (3) transversal above longitudinal at small n_g, reversed at large n_g
    small = [g for g in ngs if g <= 2]
    large = [g for g in ngs if g >= max(6, ngs[-1] // 2)]
    s_small = [
        compare(_at(ser, "transversal_grooves", g), _at(ser, "longitudinal_grooves", g)) for g in small
    ]
    s_large = [
        compare(_at(ser, "longitudinal_grooves", g), _at(ser, "transversal_grooves", g)) for g in large
    ]
    nums = "; ".join(
        f"n_g={g}: T {_at(ser, 'transversal_grooves', g).format(3)} vs L "
        f"{_at(ser, 'longitudinal_grooves', g).format(3)}"
        for g in sorted(set(small + large))
    )
    checks.append(
        Check(
            "Fig 5a: transversal grooves above longitudinal at small n_g (<= 2)",
            nums,
            verdict_from(s_small) if small else "not tested at this size (needs n_g <= 2)",
        )
    )
    checks.append(
        Check(
            f"Fig 5a: longitudinal above transversal at large n_g ({large or '>= 6'})",
            nums,
            verdict_from(s_large) if large else "not tested at this size (needs n_g >= 6)",
        )
    )
    # (4) cavities lowest for n_g <= 4
    signs, parts = [], []
    for g in [g for g in ngs if g <= 4]:
        c = _at(ser, "square_cavities", g)
        others = [_at(ser, s, g) for s in STRUCTURES if s != "square_cavities"]
        signs += [compare(c, o) for o in others]
        lowest = min(STRUCTURES, key=lambda s: _at(ser, s, g).value)
        parts.append(f"n_g={g}: C {c.format(3)}, lowest {SHORT[lowest]}")
    checks.append(
        Check("Fig 5a: square cavities lowest for n_g <= 4", "; ".join(parts), verdict_from(signs, -1))
    )
    # (5) pillars highest at small n_g, lowest at large n_g
    g0, g1 = ngs[0], ngs[-1]
    p0, p1 = _at(ser, "square_pillars", g0), _at(ser, "square_pillars", g1)
    hi = [compare(p0, _at(ser, s, g0)) for s in STRUCTURES if s != "square_pillars"]
    lo = [compare(p1, _at(ser, s, g1)) for s in STRUCTURES if s != "square_pillars"]
    nums = (
        f"n_g={g0}: P {p0.format(3)} vs "
        + ", ".join(f"{SHORT[s]} {_at(ser, s, g0).format(3)}" for s in STRUCTURES if s != "square_pillars")
        + f"; n_g={g1}: P {p1.format(3)} vs "
        + ", ".join(f"{SHORT[s]} {_at(ser, s, g1).format(3)}" for s in STRUCTURES if s != "square_pillars")
    )
    checks.append(
        Check(f"Fig 5a: square pillars highest at the smallest n_g ({g0})", nums, verdict_from(hi, 1))
    )
    checks.append(
        Check(
            f"Fig 5a: square pillars lowest at the largest n_g ({g1})",
            nums,
            verdict_from(lo, -1) if g1 >= 6 else "not tested at this size (needs n_g >= 6)",
        )
    )
    return checks


def dynamic_checks(ser) -> list[Check]:
    """The claims of figure 5b from ``ser`` (structure -> [(n_g, Ratio)])."""
    one = Ratio(1.0, 0.0)
    signs = [compare(r, one) for pts in ser.values() for _, r in pts]
    allv = [r for pts in ser.values() for _, r in pts]
    lo = min(allv, key=lambda r: r.value)
    checks = [
        Check(
            "Fig 5b: the dynamic coefficient is always above the smooth one",
            f"{sum(s == 1 for s in signs)} of {len(signs)} points significantly above 1, "
            f"{sum(s == -1 for s in signs)} below; smallest {lo.format(3)}",
            verdict_from(signs, 1),
        )
    ]
    parts, dec, sizes = [], [], []
    for s, pts in ser.items():
        if len(pts) < 2:
            continue
        first, last = pts[0][1], pts[-1][1]
        x = np.log([g for g, _ in pts])
        y = np.array([r.value for _, r in pts])
        slope = float(np.polyfit(x, y, 1)[0]) if len(pts) >= 2 else math.nan
        dec.append(compare(first, last))
        sizes.append(abs(first.value - last.value))
        parts.append(
            f"{SHORT[s]}: n_g={pts[0][0]} {first.format(3)} -> n_g={pts[-1][0]} {last.format(3)}, "
            f"slope {slope:+.4f} per e-fold of n_g"
        )
    v = verdict_from(dec, 1)
    if v == "yes" and max(sizes) > 0.15:
        v = "partly (decreasing, but by more than a few percent)"
    checks.append(
        Check("Fig 5b: the dynamic coefficient decreases with n_g by a few percent", "; ".join(parts), v)
    )
    return checks
