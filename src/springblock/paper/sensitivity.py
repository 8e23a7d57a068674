"""The sensitivity study: do the verdicts of figures 5, 7 and 9 survive the modelling choices that
the paper leaves open (:mod:`springblock.paper.variants`)?

sensitivity-<variant>
    the recipes fig5a, fig5b, fig7a, fig7b and fig9 under one variant, at the size asked for
    (``--size``, ``--realisations``); each recipe's files in ``OUT/sensitivity-<variant>/<fig>/``
    and every verdict in ``OUT/sensitivity-<variant>/checks.csv``. A recipe that the variant
    cannot run (one of its patterns does not fit the variant's mesh) is recorded as not computed,
    with the reason, and the other recipes still run. The runs are cached in
    ``OUT/ensembles`` (shared with the plain recipes: the ``paper`` variant *is* the recipes, and
    ``second-half`` re-reads their runs), so a stopped study resumes.
sensitivity-fitting
    the patterns of figures 5 and 9 whose periods do not divide the recipe's mesh (at N = 120:
    n_g = 8, period 16, and s2, periods 18 and 9), each also on the nearest mesh its periods
    divide (112 and 126), normalised on its own mesh: does its normalised value move?
sensitivity
    the table, from every ``OUT/sensitivity-*/checks.csv`` there is (it runs nothing): one row
    per verdict, one column per variant, each cell the verdict under that variant, marked where it
    differs from the ``paper`` column; ``OUT/sensitivity/sensitivity.md``, ``sensitivity.csv`` and
    ``summary.txt``.

Verdicts are the recipes' own (docs/reproduction.md's rule: 2 combined standard errors), so that
every column is decided the same way and at the same size and seeds as the ``paper`` column.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

from springblock.errors import ConfigError
from springblock.io import write_text_atomic
from springblock.model.params import Parameters
from springblock.paper.context import Context
from springblock.paper.registry import REGISTRY, FigureOutput, register
from springblock.paper.report import write_summary
from springblock.paper.variants import VARIANTS, Variant, fitting_mesh
from springblock.paper.verdicts import Check
from springblock.studies.stats import difference
from springblock.studies.tasks import RunSpec

FIGURES = ("fig5a", "fig5b", "fig7a", "fig7b", "fig9")
FIELDS = ("figure", "claim", "verdict", "numbers")

NOT_COMPUTED = "not computed"
"""The verdict of a figure that a variant cannot run (a pattern that does not fit its mesh)."""


def folder(variant: str) -> str:
    """The target name, and folder under OUT, of one variant's runs."""
    return "sensitivity-" + variant.replace("/", "_")


def run_variant(ctx: Context, v: Variant) -> FigureOutput:
    """The figures of :data:`FIGURES` under variant ``v``; their checks in ``checks.csv``."""
    name = folder(v.name)
    vctx = Context(
        ctx.out_dir / name,
        size=ctx.size,
        realisations=ctx.realisations_override,
        workers=ctx.workers,
        base_seed=ctx.base_seed,
        executor=ctx.executor(),
        quiet=ctx.quiet,
        command=ctx.command,
        available_only=ctx.available_only,
        variant=v,
        ensemble_dir=ctx.ensemble_dir,
        resume_from=ctx.archive,
    )
    rows, files = [], []
    for fig in FIGURES:
        vctx.log(f"-- {name}: {fig}")
        try:
            out = REGISTRY[fig].run(vctx)
        except ConfigError as exc:
            if not exc.key.startswith("surface"):
                raise  # anything else (e.g. --available with runs missing) stops the variant
            # A pattern of this figure does not fit the variant's mesh (e.g. a tread segment as
            # long as a 5/6 mesh at size 'report'): the figure has no verdicts under this variant,
            # which the table shows as NOT_COMPUTED, and the other figures still run.
            vctx.log(f"   {fig} not computed under '{v.name}': {exc}")
            rows.append({"figure": fig, "claim": "", "verdict": NOT_COMPUTED, "numbers": str(exc)})
            continue
        files += out.files
        rows += [
            {"figure": fig, "claim": c.claim, "verdict": c.verdict, "numbers": c.numbers} for c in out.checks
        ]
    ctx.runs_done += vctx.runs_done
    ctx.cached += vctx.cached
    ctx.restored += vctx.restored
    d = ctx.fig_dir(name)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=FIELDS, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    files.append(write_text_atomic(d / "checks.csv", buf.getvalue()))
    lines = [f"sensitivity, variant {v.name}: {v.title} (size '{ctx.size}')", ""]
    lines += [
        f"{r['figure']}: {r['claim']}\n    {r['verdict']}"
        if r["claim"]
        else f"{r['figure']}: {r['verdict']}: {r['numbers']}"
        for r in rows
    ]
    files.append(write_text_atomic(d / "summary.txt", "\n".join(lines) + "\n"))
    return FigureOutput(name, files)


def _register(v: Variant) -> None:
    register(folder(v.name), f"figures 5, 7 and 9 under the variant '{v.name}': {v.title}", kind="study")(
        lambda ctx: run_variant(ctx, v)
    )


for _v in VARIANTS.values():
    _register(_v)


def short(verdict: str) -> str:
    """The first word(s) of a verdict: yes, no, partly, not resolved, not tested."""
    v = verdict.strip().lower()
    for w in ("not resolved", "not tested", "partly", "yes", "no"):
        if v.startswith(w):
            return w
    return v.split(" (")[0]


def read_checks(out_dir: Path) -> dict[str, list[dict[str, str]]]:
    """The checks of every variant run under ``out_dir``, by variant name, in VARIANTS' order."""
    found = {}
    for name in VARIANTS:
        path = out_dir / folder(name) / "checks.csv"
        if path.is_file():
            with open(path, newline="", encoding="utf-8") as fh:
                found[name] = list(csv.DictReader(fh))
    return found


def table(found: dict[str, list[dict[str, str]]]) -> tuple[list[str], list[list[str]]]:
    """(header, rows): one row per (figure, claim) in the order they first appear, one column per
    variant; a cell is the short verdict, with ``*`` where it differs from the ``paper`` column,
    and :data:`NOT_COMPUTED` for every claim of a figure that the variant could not run."""
    order: list[tuple[str, str]] = []
    cells: dict[tuple[str, str], dict[str, str]] = {}
    skipped = {(name, r["figure"]) for name, rows in found.items() for r in rows if not r["claim"]}
    for name, rows in found.items():
        for r in rows:
            if not r["claim"]:
                continue
            key = (r["figure"], r["claim"])
            if key not in cells:
                order.append(key)
                cells[key] = {}
            cells[key][name] = short(r["verdict"])
    header = ["figure", "claim", *found]
    out = []
    for key in order:
        base = cells[key].get("paper")
        row = list(key)
        for name in found:
            c = cells[key].get(name, NOT_COMPUTED if (name, key[0]) in skipped else "")
            changed = base is not None and c not in ("", base, NOT_COMPUTED) and name != "paper"
            row.append(c + ("*" if changed else ""))
        out.append(row)
    return header, out


@register("sensitivity", "table of the verdicts of figures 5, 7 and 9 under every variant", kind="analysis")
def sensitivity(ctx: Context) -> FigureOutput:
    """The table from the variants already run under OUT (runs nothing)."""
    found = read_checks(ctx.out_dir)
    if not found:
        raise ConfigError(
            "paper",
            f"no variant has been run under {ctx.out_dir} (run e.g. 'springblock paper sensitivity-paper "
            "sensitivity-exact' first)",
        )
    header, rows = table(found)
    d = ctx.fig_dir("sensitivity")
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    files = [write_text_atomic(d / "sensitivity.csv", buf.getvalue())]
    md = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    md += ["| " + " | ".join(r) + " |" for r in rows]
    legend = [f"- `{n}`: {VARIANTS[n].title}" for n in found]
    changed = sum(c.endswith("*") for r in rows for c in r[2:])
    text = "\n".join(md + ["", "Variants:", *legend, "", "`*`: differs from the `paper` column."]) + "\n"
    files.append(write_text_atomic(d / "sensitivity.md", text))
    missing = [n for n in VARIANTS if n not in found]
    summary = [
        f"sensitivity table: {len(rows)} verdicts x {len(found)} variants; "
        f"{changed} cell(s) differ from 'paper'",
        f"variants not run yet: {', '.join(missing)}" if missing else "every variant is in",
        "",
        text,
    ]
    files.append(write_text_atomic(d / "summary.txt", "\n".join(summary)))
    return FigureOutput("sensitivity", files)


# ----- periods that do not divide the mesh -----


def misfits(ctx: Context) -> list[tuple[str, str, dict, float, int]]:
    """The patterns of figures 5 and 9, at the context's size, whose periods do not divide the
    recipe's mesh: (figure, case, surface, sliding angle, the recipe's mesh N)."""
    from springblock.paper import fig5, fig9

    out = []
    n5, ngs, _, _ = fig5.settings(ctx)
    for ng in ngs:
        for s in fig5.STRUCTURES:
            surf = {"pattern": s, "n": ng}
            if ng < n5 and fitting_mesh(surf, n5) != n5:
                out.append(("fig5a", f"{s} n_g={ng}", surf, 0.0, n5))
    n9, _, _, sets = fig9.settings(ctx)
    for s in sets:
        surf = fig9.surface_of(s)
        if fitting_mesh(surf, n9) != n9:
            out += [("fig9", f"{s}, {tag}", surf, a, n9) for a, tag in ((0.0, "x"), (90.0, "y"))]
    return out


@register(
    "sensitivity-fitting",
    "the patterns of figures 5 and 9 whose periods do not divide the mesh, on a mesh they divide",
    kind="study",
)
def fitting(ctx: Context) -> FigureOutput:
    """Each misfit pattern normalised on the recipe's mesh and on the nearest mesh its periods
    divide (:func:`~springblock.paper.variants.fitting_mesh`), each by the smooth surface on its
    own mesh, with the recipe's seeds, realisations and duration."""
    from springblock.paper import fig5, fig9

    name = "sensitivity-fitting"
    settings = {"fig5a": fig5.settings(ctx)[2:], "fig9": fig9.settings(ctx)[1:3]}  # (R, kinetic [s])
    rows = misfits(ctx)
    checks, lines = [], []
    for R in sorted({settings[f][0] for f, *_ in rows}):
        mine = [r for r in rows if settings[r[0]][0] == R]
        work: dict[str, RunSpec] = {}
        for fig, case, surf, angle, n in mine:
            kin = settings[fig][1]
            for mesh in (n, fitting_mesh(surf, n)):
                p = Parameters(nx=mesh, ny=mesh, kinetic_duration=kin, sliding_angle=angle)
                work[f"{case} @ N={mesh}"] = RunSpec(p, surf)
                work[_smooth(angle, kin, mesh)] = RunSpec(p, "smooth")
        ens = ctx.ensembles(list(work.items()), R, name)
        for fig, case, surf, angle, n in mine:
            kin, m = settings[fig][1], fitting_mesh(surf, n)
            for q in ("mu_s", "mu_d") if fig == "fig5a" else ("mu_s",):
                a = ens[f"{case} @ N={n}"].normalised(ens[_smooth(angle, kin, n)], q)
                b = ens[f"{case} @ N={m}"].normalised(ens[_smooth(angle, kin, m)], q)
                d, se = difference(b, a)
                nums = f"N={n}: {a.format(3)}; N={m}: {b.format(3)}; difference {d:+.3f} ± {se:.3f}"
                lines.append(f"{fig} {case}, {q}: {nums}")
                same = abs(d) <= 2 * se
                verdict = "yes (within 2 standard errors)" if same else "no (moves by more than 2 s.e.)"
                claim = f"{fig} {case}, normalised {q}: the same on a mesh its periods divide (N = {m})"
                checks.append(Check(claim, nums, verdict))
    if not rows:
        lines.append("every pattern's periods divide its figure's mesh at this size")
    setup = [
        f"figures 5a/5b and 9 at size '{ctx.size}': the patterns whose periods do not divide the "
        "recipe's mesh, each on that mesh and on the nearest mesh its periods divide, normalised by "
        "the smooth surface on the same mesh (same seeds, realisations and duration as the recipe)"
    ]
    files = [write_summary(ctx, name, "periods that fit the mesh", setup, lines, checks)]
    return FigureOutput(name, files, checks=checks)


def _smooth(angle: float, kinetic: float, n: int) -> str:
    return f"smooth {angle:g} deg, {kinetic:g} s @ N={n}"
