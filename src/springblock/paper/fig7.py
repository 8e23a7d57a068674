"""Figures 7a and 7b of the paper (table 7): winding tread patterns against regular grooves.

fig7a: s6_2_2, s6_4_4, s6_6_4, s6_10_4, s6_20_4 against transversal grooves n_g = n_p = 6;
fig7b: s20_4_4, s20_10_4, s20_4_10, s20_10_10, s20_4_16, s20_10_16 against n_g = n_p = 20.
Both sliding directions: along x (sliding angle 0, the paper's figures) and along y (90 deg,
the rotated direction the paper discusses in its text). Every value is normalised by the smooth
surface sliding in the same direction, under the same mesh and realisations.

Where a reduced size cannot hold the paper's sizes, every length of the patterns is halved
(``s6_10_4`` becomes ``s3_5_2``); the summary names both.

fig7a-ratchet, fig7a-meander, fig7b-ratchet, fig7b-meander: the same with the treads read from
the paper's figure 6 (not available) otherwise: ratchet teeth with one inclined edge, or a meander
whose segments are joined by strokes (``reading`` of the tread pattern,
:data:`springblock.surface.patterns.TREAD_READINGS`); each draws its reading of the paper's best
tread beside the default one.
"""

from __future__ import annotations

from springblock.model.params import Parameters
from springblock.paper.plots import masks_figure, tread_figure
from springblock.paper.registry import FigureOutput, register
from springblock.paper.report import ensemble_table, save_figure_data, size_note, write_summary
from springblock.paper.verdicts import Check, compare, verdict_from
from springblock.studies.tasks import RunSpec
from springblock.surface import TABLE_7, canonical, from_spec

GROUPS = {"fig7a": (6, "s6_10_4"), "fig7b": (20, "s20_4_10")}
ANGLES = (0.0, 90.0)


def scaled(name: str, k: int) -> str:
    """Tread name with every size divided by k (``scaled('s6_10_4', 2) == 's3_5_2'``)."""
    g, d, i = (int(x) for x in name[1:].split("_"))
    if g % k or d % k or i % k:
        raise ValueError(f"{name} cannot be divided by {k}")
    return f"s{g // k}_{d // k}_{i // k}"


def _setup(ctx, name):
    if name == "fig7a":
        n = ctx.pick(tiny=12, quick=24, report=24, full=120)
        k = ctx.pick(tiny=2, quick=1, report=1, full=1)
    else:
        n = ctx.pick(tiny=12, quick=20, report=20, full=120)
        k = ctx.pick(tiny=2, quick=2, report=2, full=1)
    R = ctx.R(tiny=2, quick=2, report=4, full=10)
    kin = ctx.pick(tiny=2e-5, quick=1e-4, report=1e-4, full=4e-4)
    return n, k, R, kin


def _tread(t: str, reading: str):
    """The surface of tread ``t`` in a reading (its pattern string in the default one)."""
    return t if reading == "staggered" else {**canonical(t), "reading": reading}


def _make(ctx, figure: str, reading: str = "staggered"):
    """Figure ``figure`` (fig7a or fig7b) with the treads in ``reading``; its files under the
    figure's name, or ``<figure>-<reading>`` for another reading than the default."""
    name = figure if reading == "staggered" else f"{figure}-{reading}"
    ng_ref, paper_best = GROUPS[figure]
    n, k, R, kin = _setup(ctx, figure)
    group = [t for t in TABLE_7 if t.startswith(f"s{ng_ref}_")]
    if ctx.size == "tiny":  # two patterns are enough to exercise the recipe
        group = [group[1], paper_best]  # n_d >= 2 at half size: every reading can draw them
    names = [scaled(t, k) for t in group]
    ref = ng_ref // k
    cases = []
    for a in ANGLES:
        p = Parameters(nx=n, ny=n, kinetic_duration=kin, sliding_angle=a)
        tag = "x" if a == 0 else "y"
        cases.append((f"smooth, {tag}", RunSpec(p, "smooth")))
        cases.append((f"grooves n_g={ref}, {tag}", RunSpec(p, {"pattern": "transversal_grooves", "n": ref})))
        cases += [(f"{t}, {tag}", RunSpec(p, _tread(t, reading))) for t in names]
    ens = ctx.ensembles(cases, R, name)
    d = ctx.fig_dir(name)
    norm = {c: f"smooth, {c.rsplit(', ', 1)[1]}" for c in ens if not c.startswith("smooth")}
    files = save_figure_data(
        ctx,
        name,
        ens,
        normalise=norm,
        extra={"paper_pattern": [_paper_name(c, group, names, ng_ref) for c in ens]},
    )
    static = {
        a: [
            ens[f"{t}, {'x' if a == 0 else 'y'}"].normalised(ens[f"smooth, {'x' if a == 0 else 'y'}"], "mu_s")
            for t in names
        ]
        for a in ANGLES
    }
    dynamic = {
        a: [
            ens[f"{t}, {'x' if a == 0 else 'y'}"].normalised(ens[f"smooth, {'x' if a == 0 else 'y'}"], "mu_d")
            for t in names
        ]
        for a in ANGLES
    }
    reference = {
        (w, a): ens[f"grooves n_g={ref}, {'x' if a == 0 else 'y'}"].normalised(
            ens[f"smooth, {'x' if a == 0 else 'y'}"], w
        )
        for w in ("mu_s", "mu_d")
        for a in ANGLES
    }
    labels = names if k == 1 else [f"{s}\n({t})" for s, t in zip(names, group)]
    files.append(
        tread_figure(
            labels,
            static,
            dynamic,
            reference,
            d / f"{name}.png",
            ref_label=f"regular grooves $n_g=n_p$={ref}",
            title=f"Fig. {figure[3:]}{'' if reading == 'staggered' else f' ({reading})'}: tread patterns "
            f"vs regular grooves $n_g$ = {ref}, "
            f"{n} x {n}, {R} realisations" + ("" if k == 1 else f" (paper sizes / {k})"),
        )
    )
    if reading != "staggered":
        best_name = scaled(paper_best, k)
        files.append(
            masks_figure(
                [from_spec(_tread(best_name, r), n, n) for r in ("staggered", reading)],
                [f"{best_name}, staggered (default)", f"{best_name}, {reading}"],
                d / f"{name}_masks.png",
            )
        )

    # --- claims ---
    best = scaled(paper_best, k)
    lower = [compare(r, reference[("mu_s", 0.0)]) for r in static[0.0]]
    nums = "; ".join(f"{t}: {r.format(3)}" for t, r in zip(names, static[0.0]))
    checks = [
        Check(
            f"Fig {name[3:]}: tread patterns have lower static friction than regular grooves "
            f"n_g = {ref} (sliding along x)",
            f"regular grooves {reference[('mu_s', 0.0)].format(3)}; treads {nums}",
            verdict_from(lower, -1),
        )
    ]
    for a, what in ((0.0, "x"), (90.0, "y (rotated)")):
        rs = static[a]
        order = sorted(range(len(names)), key=lambda i: rs[i].value)
        lo = names[order[0]]
        second = rs[order[1]] if len(order) > 1 else None
        sig = compare(rs[order[0]], second) if second is not None else 0
        nums = (
            f"lowest {lo} {rs[order[0]].format(3)}"
            + (
                f", next {names[order[1]]} {second.format(3)} (difference "
                f"{'significant' if sig else 'within the error bars'})"
                if second is not None
                else ""
            )
            + f"; {best}: {rs[names.index(best)].format(3)}"
        )
        if a == 0.0:
            claim = f"Fig {name[3:]}: static friction lowest for {paper_best}" + (
                f" ({best} here)" if k > 1 else ""
            )
            v = (
                "yes"
                if lo == best and sig == -1
                else (
                    "not resolved"
                    if lo == best or compare(rs[names.index(best)], rs[order[0]]) == 0
                    else "no"
                )
            )
        elif figure == "fig7b":
            claim = f"Fig 7b: in the rotated direction {paper_best} stays the lowest"
            v = (
                "yes"
                if lo == best and sig == -1
                else (
                    "not resolved"
                    if lo == best or compare(rs[names.index(best)], rs[order[0]]) == 0
                    else "no"
                )
            )
        else:
            claim = (
                f"Fig 7a: in the rotated direction {paper_best} is no longer the lowest "
                "(only s20_4_10 is lowest in both directions)"
            )
            v = (
                "yes"
                if lo != best and compare(rs[names.index(best)], rs[order[0]]) == 1
                else ("no" if lo == best and sig == -1 else "not resolved")
            )
        checks.append(Check(claim, f"sliding along {what}: {nums}", v))
    lower_y = [compare(r, reference[("mu_s", 90.0)]) for r in static[90.0]]
    checks.append(
        Check(
            f"Fig {name[3:]} (text): in the rotated direction the treads are also below the regular grooves",
            f"regular grooves {reference[('mu_s', 90.0)].format(3)}; treads "
            + "; ".join(f"{t}: {r.format(3)}" for t, r in zip(names, static[90.0])),
            verdict_from(lower_y, -1),
        )
    )
    up = [compare(r, reference[("mu_d", 0.0)]) for r in dynamic[0.0]]
    checks.append(
        Check(
            f"Fig {name[3:]} (text): treads can enhance the dynamic friction over the regular grooves",
            f"regular grooves {reference[('mu_d', 0.0)].format(3)}; treads "
            + "; ".join(f"{t}: {r.format(3)}" for t, r in zip(names, dynamic[0.0])),
            "yes" if any(s == 1 for s in up) else ("no" if all(s == -1 for s in up) else "not resolved"),
        )
    )
    table = []
    for a in ANGLES:
        tag = "x" if a == 0 else "y"
        table.append(
            f"sliding along {tag}: regular grooves n_g={ref}: static {reference[('mu_s', a)].format(3)}, "
            f"dynamic {reference[('mu_d', a)].format(3)}"
        )
        for t, p, s, dd in zip(names, group, static[a], dynamic[a]):
            table.append(
                f"  {t:<10s}{'' if k == 1 else f' (paper {p})':<20s} static {s.format(3)}   "
                f"dynamic {dd.format(3)}"
            )
    table += ["", "raw coefficients:"] + ensemble_table(ens)
    setup = [
        f"{size_note(ctx, n)}, default parameters; sliding along x (0 deg) and y (90 deg); treads read "
        f"as {reading}" + (" (the default)" if reading == "staggered" else ""),
        "patterns: "
        + ", ".join(names)
        + (f" = the paper's {', '.join(group)} with every size halved" if k > 1 else " (the paper's sizes)")
        + (" (a subset, size 'tiny')" if ctx.size == "tiny" else ""),
        f"{R} realisations per pattern and direction, the same seeds everywhere; kinetic phase "
        f"{kin * 1e3:g} ms; normalised by the smooth surface sliding in the same direction",
    ]
    files.append(
        write_summary(ctx, name, f"tread patterns vs regular grooves n_g = {ng_ref}", setup, table, checks)
    )
    return FigureOutput(name, files, checks=checks)


def _paper_name(case: str, group, names, ng_ref) -> str:
    head = case.rsplit(", ", 1)[0]
    if head in names:
        return group[names.index(head)]
    if head.startswith("grooves"):
        return f"grooves n_g={ng_ref}"
    return head


@register("fig7a", "tread patterns s6_* (table 7) against regular grooves n_g = 6, sliding along x and y")
def fig7a(ctx):
    """Figure 7a: tread patterns s6_* against regular grooves n_g = 6."""
    return _make(ctx, "fig7a")


@register("fig7b", "tread patterns s20_* (table 7) against regular grooves n_g = 20, sliding along x and y")
def fig7b(ctx):
    """Figure 7b: tread patterns s20_* against regular grooves n_g = 20."""
    return _make(ctx, "fig7b")


def _register_readings() -> None:
    for figure in ("fig7a", "fig7b"):
        for reading in ("ratchet", "meander"):
            register(
                f"{figure}-{reading}",
                f"figure {figure[3:]} with the treads read as {reading} teeth"
                if reading == "ratchet"
                else f"figure {figure[3:]} with the treads read as a meander",
            )(lambda ctx, f=figure, r=reading: _make(ctx, f, r))


_register_readings()
