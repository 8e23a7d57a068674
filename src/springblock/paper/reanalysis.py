"""The re-analysis of the committed per-realisation data (docs/data/*.csv) with Student-t
intervals and paired differences: every pattern-figure verdict of docs/reproduction.md (figures
5a/5b, 7a/7b and 9 at N = 120) decided by the old rule and the new one
(:mod:`~springblock.paper.paired`, the claims in :mod:`~springblock.paper.reanalysis_claims`), and
figure 1aa's dynamic coefficient against N.

    springblock paper reanalysis [--data DATA] [--out DIR]

DATA (default docs/data) holds the figures' CSVs, as committed (``fig5_full_R10.csv``,
``fig7a_full.csv``, ...) or as the recipes write them (``fig5a/fig5a.csv``, ...); a figure whose
file is absent is left out. ``DIR/reanalysis/`` receives ``reanalysis.md`` (the references, one
table row per verdict, notes), ``reanalysis.csv`` (the table), ``comparisons.csv`` (every
comparison of every claim under both rules) and ``summary.txt`` (the verdicts that change).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from pathlib import Path

from springblock.errors import ConfigError
from springblock.io import write_text_atomic
from springblock.paper import pairing
from springblock.paper.context import Context
from springblock.paper.paired import (
    RULES,
    Analysis,
    ClaimResult,
    FigureData,
    Reference,
    Row,
    evaluate,
    outcome,
    read_figure,
    reference,
    row_of,
)
from springblock.paper.reanalysis_claims import CLAIMS, fig1aa_dynamic
from springblock.paper.registry import FigureOutput, register
from springblock.studies.stats import TTest, bonferroni, holm, t_interval

# Where each figure's data is looked for in DATA: the committed name first, then a recipe's.
FILES = {
    "fig5": ("fig5_full_R10.csv", "fig5a/fig5a.csv"),
    "fig7a": ("fig7a_full.csv", "fig7a/fig7a.csv"),
    "fig7b": ("fig7b_full.csv", "fig7b/fig7b.csv"),
    "fig9": ("fig9_full.csv", "fig9/fig9.csv"),
    "fig1aa": ("fig1aa_full.csv", "fig1aa/fig1aa.csv"),
}
# The smooth cases of each pattern figure (pooled where there are two directions).
SMOOTH = {
    "fig5": ("smooth",),
    "fig7a": ("smooth, x", "smooth, y"),
    "fig7b": ("smooth, x", "smooth, y"),
    "fig9": ("smooth, x", "smooth, y"),
}
# The figures each group of claims needs.
NEEDS = {"fig5": ("fig5",), "fig7": ("fig7a", "fig7b"), "fig9": ("fig9",)}


@dataclass
class Reanalysis:
    """What :func:`reanalyse` found: the rows, the decided claims, the references used, the
    smooth x - y check of each two-direction figure, and the figures whose data was absent."""

    rows: list[Row]
    results: list[ClaimResult]
    references: dict[str, Reference]
    smooth_xy: dict[str, TTest] = field(default_factory=dict)
    missing: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def find(data_dir: Path, figure: str) -> Path | None:
    """The data file of ``figure`` in ``data_dir`` (:data:`FILES`), or None."""
    for name in FILES[figure]:
        if (data_dir / name).is_file():
            return data_dir / name
    return None


def reanalyse(data_dir: str | Path = "docs/data") -> Reanalysis:
    """Every claim of :data:`~springblock.paper.reanalysis_claims.CLAIMS` whose data is in
    ``data_dir``, and figure 1aa's dynamic coefficient against N; ConfigError when none is."""
    data_dir = Path(data_dir)
    if not data_dir.is_dir():
        raise ConfigError("data", f"{data_dir} is not a folder (expected the folder of docs/data/*.csv)")
    figures: dict[str, FigureData] = {}
    missing = []
    for fig in FILES:
        path = find(data_dir, fig)
        if path is None:
            missing.append(fig)
        else:
            figures[fig] = read_figure(fig, path)
    refs = {f: reference(figures[f], SMOOTH[f]) for f in SMOOTH if f in figures}
    analysis = Analysis(figures, refs)
    results = []
    for group, make in CLAIMS.items():
        if all(f in figures for f in NEEDS[group]):
            results += [evaluate(analysis, c) for c in make(analysis)]
    rows = [row_of(r) for r in results]
    out = Reanalysis(rows, results, refs, missing=missing)
    for f, ref in refs.items():
        if len(ref.cases) == 2:
            out.smooth_xy[f] = smooth_x_minus_y(figures[f], ref)
    out.notes += pairing.notes(analysis, [o.comparison for r in results for o in r.outcomes])
    if "fig1aa" in figures:
        rows_1aa, notes = fig1aa_dynamic(figures["fig1aa"])
        out.rows = rows_1aa + out.rows
        out.notes += notes
    if not out.rows:
        raise ConfigError("data", f"{data_dir}: none of the figures' files ({', '.join(FILES)}) is there")
    return out


def smooth_x_minus_y(data: FigureData, ref: Reference) -> TTest:
    """(mu_s)_M of the smooth surface along x minus along y, seed by seed: whether pooling the
    two directions into one reference is borne out by the data (it is by the square lattice's
    symmetry)."""
    x, y = (data.values(c, "mu_s", list(ref.seeds)) for c in ref.cases)
    return t_interval(x - y)


# ----------------------------------------------------------------------------------------------
# Files
# ----------------------------------------------------------------------------------------------


def _p(p: float) -> str:
    if not math.isfinite(p):
        return "n/a"
    return f"{p:.1e}" if p < 1e-3 else f"{p:.3f}"


def _new_verdict(row: Row) -> str:
    v = row.verdicts["new"]
    if outcome(row.verdicts["holm"]) != outcome(v):
        v += f"; Holm: {row.verdicts['holm']}"
    if outcome(row.verdicts["bonferroni"]) != outcome(row.verdicts["holm"]):
        v += f"; Bonferroni: {row.verdicts['bonferroni']}"
    return v


def markdown(re: Reanalysis) -> str:
    """The table of every verdict (one row each) as Markdown."""
    head = (
        "| claim | m | quoted comparison | old: difference ± SE (σ) | new: estimate [95 % t-interval] | p "
        "| significant: 2 SE / t / Holm / Bonf. | verdict, old rule | verdict, new rule |"
    )
    lines = [head, "|" + "---|" * 9]
    for r in re.rows:
        d, s = r.old
        sig = f" ({d / s:+.1f} σ)" if s > 0 and math.isfinite(s) else ""
        t = r.new
        shift = t.null
        interval = f"{t.value - shift:+.4f} [{t.low - shift:+.4f}, {t.high - shift:+.4f}]"
        counts = " / ".join(str(int(r.counts[k])) for k in RULES) + f" of {r.m}"
        mark = "**" if r.changed("new") or r.changed("holm") else ""
        lines.append(
            f"| {r.claim} | {r.m} | {r.shown} | {d:+.4f} ± {s:.4f}{sig} | {interval} | {_p(t.p)} | {counts} "
            f"| {r.verdicts['old']} | {mark}{_new_verdict(r)}{mark} |"
        )
    return "\n".join(lines) + "\n"


def _csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]) if rows else [], lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def _numbers(prefix: str, t: TTest) -> dict:
    """A new-rule estimate as CSV fields, shifted by its null value (a difference from it)."""
    return {
        f"{prefix}estimate": f"{t.value - t.null:.6g}",
        f"{prefix}low": f"{t.low - t.null:.6g}",
        f"{prefix}high": f"{t.high - t.null:.6g}",
        f"{prefix}p": f"{t.p:.4g}",
        f"{prefix}dof": f"{t.dof:g}",
    }


def rows_csv(re: Reanalysis) -> str:
    """The table as CSV, one row per verdict."""
    return _csv(
        [
            {"figure": r.figure, "claim": r.claim, "comparisons": r.m, "quoted": r.shown}
            | {"old_difference": f"{r.old[0]:.6g}", "old_sem": f"{r.old[1]:.6g}"}
            | _numbers("new_", r.new)
            | {f"significant_{k}": int(r.counts[k]) for k in RULES}
            | {f"verdict_{k}": r.verdicts[k] for k in RULES}
            | {"changed": int(r.changed("new") or r.changed("holm"))}
            for r in re.rows
        ]
    )


def comparisons_csv(re: Reanalysis) -> str:
    """Every comparison of every claim, with both rules' numbers, as CSV."""
    out = []
    for res in re.results:
        ps = [o.new.p for o in res.outcomes]
        for o, h, b in zip(res.outcomes, holm(ps), bonferroni(ps)):
            c = o.comparison
            out.append(
                {"claim": res.claim.text, "comparison": c.label, "figure": c.figure, "quantity": c.quantity}
                | {"claimed_sign": c.want, "old_difference": f"{o.old[0]:.6g}", "old_sem": f"{o.old[1]:.6g}"}
                | {"old_sign": o.old_sign}
                | _numbers("new_", o.new)
                | {"new_sign": o.new_sign, "holm": int(h), "bonferroni": int(b), "seeds": o.n}
            )
    return _csv(out)


def report(re: Reanalysis) -> str:
    """reanalysis.md: the references, the smooth x - y checks, the table and the notes."""
    parts = ["# Re-analysis: Student-t intervals and paired differences", ""]
    for f, ref in re.references.items():
        parts.append(f"- {f}: smooth reference {' + '.join(ref.cases)}: {ref.how}, {len(ref.seeds)} seeds")
    for f, t in re.smooth_xy.items():
        parts.append(
            f"- {f}: smooth (mu_s)_M along x minus along y, seed by seed: {t.format(4)}, p = {_p(t.p)}"
        )
    if re.missing:
        parts.append(f"- not in the data folder (left out): {', '.join(re.missing)}")
    parts += ["", markdown(re)]
    if re.notes:
        parts += ["Notes:", ""] + [f"- {n}" for n in re.notes] + [""]
    return "\n".join(parts)


def write(re: Reanalysis, out_dir: str | Path) -> list[Path]:
    """Write reanalysis.md, reanalysis.csv and comparisons.csv into ``out_dir`` (atomically)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [
        write_text_atomic(out / "reanalysis.md", report(re)),
        write_text_atomic(out / "reanalysis.csv", rows_csv(re)),
        write_text_atomic(out / "comparisons.csv", comparisons_csv(re)),
    ]


def summary_lines(re: Reanalysis) -> list[str]:
    """A few lines for the terminal: how many verdicts, which change."""
    changed = [r for r in re.rows if r.changed("new") or r.changed("holm")]
    lines = [f"{len(re.rows)} verdicts re-decided; {len(changed)} change under the new rule or with Holm:"]
    lines += [f"  {r.claim}: {r.verdicts['old']} -> {_new_verdict(r)}" for r in changed]
    return lines


@register(
    "reanalysis",
    "the verdicts re-decided from committed data (--data) with Student-t intervals and paired differences",
    kind="analysis",
)
def reanalysis_target(ctx: Context) -> FigureOutput:
    """``springblock paper reanalysis``: :func:`reanalyse` of ``ctx.data_dir`` into ``OUT/reanalysis/``."""
    re = reanalyse(ctx.data_dir)
    d = ctx.fig_dir("reanalysis")
    files = write(re, d)
    files.append(write_text_atomic(d / "summary.txt", "\n".join(summary_lines(re)) + "\n"))
    return FigureOutput("reanalysis", files)
