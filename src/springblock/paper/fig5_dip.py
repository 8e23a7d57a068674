"""Figure 5a's "dip near n_g ~ 2" examined: does a dip appear with another definition of the static
coefficient, another stiffness, or the masks shifted by half a period?

fig5a-dip
    the four structures of figure 5a at n_g = n_p = 1 ... 6 on the paper's 120 x 120 mesh, three
    variants, each normalised by the smooth surface of the same variant and seeds:

    - ``paper``: the runs of fig5a (the same run keys: its cache serves both);
    - ``exact``: ``stiffness = "exact"`` (K_int = 3/4 E l_z, the mesh's Young's modulus E);
    - ``shifted``: each mask rolled by half its period n_g + n_p along x and y (as a ``.npy`` mask
      file in the recipe's folder), so that the mesh's edges cut the pattern elsewhere.

    For each, (mu_s)_M is taken both as the largest value of mu before full detachment (the
    report's definition) and as the first prominent maximum of mu(t)
    (:func:`springblock.observe.friction_curve.first_prominent_peak`). A structure *dips* at
    n_g = k (2 or 3) when its normalised value there is below those at k - 1 and k + 1 by more
    than 2 combined standard errors each.

Besides the recipes' files it writes ``fig5a-dip_first_peak.csv``: the first prominent maximum
of every run, which the per-realisation CSV (the largest values) does not hold and which needs
the run's series, so that the table can be recomputed from committed files alone.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable
from pathlib import Path

import numpy as np

from springblock import surface as _surface
from springblock.io import write_text_atomic
from springblock.model.params import Parameters
from springblock.paper.fig5 import STRUCTURES
from springblock.paper.registry import FigureOutput, register
from springblock.paper.report import save_figure_data, size_note, write_summary
from springblock.paper.verdicts import Check, compare
from springblock.studies.ensemble_io import read_csv
from springblock.studies.stats import Stat, ratio
from springblock.studies.tasks import RunSpec

VARIANTS = ("paper", "exact", "shifted")
DEFINITIONS = ("largest value", "first prominent maximum")


def _case(variant: str, pattern: str, ng: int | None = None) -> str:
    return f"{variant}: smooth" if ng is None else f"{variant}: {pattern} n_g={ng}"


@register("fig5a-dip", "figure 5a's dip near n_g ~ 2: other definitions, stiffness and mask phase")
def fig5_dip(ctx):
    """The normalised (mu_s)_M of every variant and definition, and where it dips."""
    name = "fig5a-dip"
    n = ctx.pick(tiny=8, quick=24, report=40, full=120)
    ngs = ctx.pick(tiny=[1, 2, 3], quick=[1, 2, 3, 4], report=[1, 2, 3, 4, 5, 6], full=[1, 2, 3, 4, 5, 6])
    R = ctx.R(tiny=2, quick=2, report=4, full=5)
    kin = ctx.pick(tiny=2e-5, quick=1e-4, report=2e-4, full=4e-4)
    base = Parameters(nx=n, ny=n, kinetic_duration=kin)
    d = ctx.fig_dir(name)
    work = []
    for variant in VARIANTS:
        p = base.replace(stiffness="exact") if variant == "exact" else base
        if variant != "shifted":  # the shifted masks share the paper's smooth reference
            work.append((_case(variant, "smooth"), RunSpec(p, "smooth")))
        for s in STRUCTURES:
            for ng in ngs:
                surf = {"pattern": s, "n": ng}
                if variant == "shifted":
                    surf = shifted_mask(d, s, ng, n)
                work.append((_case(variant, s, ng), RunSpec(p, surf)))
    ens = ctx.ensembles(work, R, name)
    files = save_figure_data(ctx, name, ens)
    files.append(write_first_peaks(ens, d / f"{name}_first_peak.csv"))
    table, checks = dip_table(lambda case, definition: _static(ens[case], definition), ngs)
    setup = [
        f"the four structures of fig5a, n_g = n_p in {ngs}, {size_note(ctx, n)}, default parameters, kinetic "
        f"phase {kin * 1e3:g} ms, {R} realisations; variants {', '.join(VARIANTS)} (module docstring)",
        "normalised = mean over the realisations / the smooth mean of the same variant; a dip at n_g = k "
        "when the value at k is below those at k - 1 and k + 1 by more than 2 combined standard errors each",
    ]
    files.append(write_summary(ctx, name, "figure 5a's dip examined", setup, table, checks))
    return FigureOutput(name, files, checks=checks)


def dip_table(static: Callable[[str, str], Stat], ngs: list[int]) -> tuple[list[str], list[Check]]:
    """The summary's table (every variant and definition) and its dip checks, from
    ``static(case, definition)``: (mu_s)_M of a case under one of :data:`DEFINITIONS`."""
    table, checks = [], []
    for variant in VARIANTS:
        smooth = _case("exact" if variant == "exact" else "paper", "smooth")
        for definition in DEFINITIONS:
            dips, lines = [], []
            reference = static(smooth, definition)  # once per variant and definition
            for s in STRUCTURES:
                vals = [ratio(static(_case(variant, s, ng), definition), reference) for ng in ngs]
                lines.append(
                    f"    {s:<22s} " + "  ".join(f"n_g={g}: {r.format(3)}" for g, r in zip(ngs, vals))
                )
                for k in range(1, len(ngs) - 1):
                    if (
                        ngs[k] in (2, 3)
                        and compare(vals[k - 1], vals[k]) == 1
                        and compare(vals[k + 1], vals[k]) == 1
                    ):
                        dips.append(f"{s} at n_g = {ngs[k]}")
            table.append(f"{variant}, (mu_s)_M as the {definition}:")
            table += lines
            checks.append(
                Check(
                    f"Fig 5a dip ({variant} variant, (mu_s)_M as the {definition}): a minimum at "
                    "n_g = 2 or 3 that rises again",
                    "dips: " + ("; ".join(dips) if dips else "none"),
                    f"yes ({len(dips)} of {len(STRUCTURES)} structures)" if dips else "no",
                )
            )
    return table, checks


def dip_table_from_files(data: Path, first_peaks: Path) -> tuple[list[str], list[Check]]:
    """:func:`dip_table` from the files the target writes (as committed in docs/data): the
    per-realisation CSV (the largest values) and ``*_first_peak.csv``. No run is needed."""
    values: dict[tuple[str, str], list[float | None]] = {}
    seeds: dict[str, list[int]] = {}
    for row in read_csv(data):
        values.setdefault((row["case"], DEFINITIONS[0]), []).append(row["mu_s"])
        seeds.setdefault(row["case"], []).append(row["seed"])
    with open(first_peaks, newline="", encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            peak = float(row["mu_s_first_peak"]) if row["mu_s_first_peak"] else None
            values.setdefault((row["case"], DEFINITIONS[1]), []).append(peak)
    ngs = sorted({int(c.rsplit("n_g=", 1)[1]) for c, _ in values if "n_g=" in c})
    return dip_table(lambda case, definition: Stat.of(values[case, definition], seeds[case]), ngs)


def _static(e, definition: str) -> Stat:
    """(mu_s)_M of an ensemble under one of :data:`DEFINITIONS`."""
    if definition == DEFINITIONS[0]:
        return e.mu_s
    return Stat.of([r.first_peak() for r in e.realisations], e.seeds)


def write_first_peaks(ensembles: dict, path: Path) -> Path:
    """One row per realisation of every case: its run key, seed and (mu_s)_M as the first
    prominent maximum of mu(t) (empty where there is none), written atomically."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(("case", "run_key", "seed", "mu_s_first_peak"))
    for case, e in ensembles.items():
        for r in e.realisations:
            peak = r.first_peak()
            w.writerow((case, r.run_key, r.seed, "" if peak is None else repr(float(peak))))
    return write_text_atomic(path, buf.getvalue())


def shifted_mask(folder, pattern: str, ng: int, n: int) -> dict:
    """The mask of ``pattern`` n_g = n_p = ``ng`` rolled by half its period along x and y, written as
    a ``.npy`` file in ``folder/masks`` (once); its ``[surface]`` table."""
    path = folder / "masks" / f"{pattern}_n{ng}_shifted.npy"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        mask = _surface.from_spec({"pattern": pattern, "n": ng}, n, n)
        np.save(path, np.roll(mask, (ng, ng), axis=(0, 1)))  # the period is n_g + n_p = 2 ng
    return {"pattern": "mask", "file": str(path)}
