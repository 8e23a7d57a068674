"""What pairing by seed gains in the re-analysis (:mod:`springblock.paper.paired`): the per-seed
correlations behind the paired tests, as numbers the report quotes.

A paired test of ``a - b`` has the standard error ``sd(a_k - b_k) / sqrt(R)``; an unpaired one
``sqrt((var a + var b) / R)``. Their ratio is ``sqrt(1 - 2 rho sd_a sd_b / (var a + var b))``:
below 1 where the two cases are positively correlated seed by seed (a realisation that is strong
on one surface is strong on the other), above 1 where they are anti-correlated, and the paired
test spends degrees of freedom (R - 1 instead of about 2 R - 2) for that.

- :func:`pattern_pairs`: every comparison of two patterned cases (``a - b`` of one quantity)
  that a claim makes, once each: the per-seed correlation and the paired / unpaired ratio;
- :func:`against_smooth`: every patterned case of a figure against its smooth reference: the
  per-seed correlation (what pairing could gain against the level 1);
- :func:`notes`: both as lines for ``reanalysis.md``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from springblock.paper.paired import ONE, QUANTITIES, Analysis, Comparison, Diff


@dataclass(frozen=True)
class Pair:
    """Two sides compared seed by seed: ``label`` names them, ``figure`` and ``quantity`` say
    where, ``n`` seeds, their Pearson ``correlation`` and ``se_ratio``, the paired standard error
    of the mean difference over the unpaired one (NaN where not defined)."""

    label: str
    figure: str
    quantity: str
    n: int
    correlation: float
    se_ratio: float


def _pair(label: str, figure: str, quantity: str, a: np.ndarray, b: np.ndarray) -> Pair:
    keep = np.isfinite(a) & np.isfinite(b)
    a, b = a[keep], b[keep]
    n = int(keep.sum())
    if n < 3 or np.std(a) == 0 or np.std(b) == 0:
        return Pair(label, figure, quantity, n, math.nan, math.nan)
    rho = float(np.corrcoef(a, b)[0, 1])
    unpaired = math.sqrt(np.var(a, ddof=1) + np.var(b, ddof=1))
    return Pair(label, figure, quantity, n, rho, float(np.std(a - b, ddof=1)) / unpaired)


def _two_cases(expr: str | Diff) -> tuple[str, str] | None:
    """(a, b) where ``expr`` is ``a - b`` of two cases, None otherwise."""
    if not (isinstance(expr, Diff) and isinstance(expr.left, str) and isinstance(expr.right, str)):
        return None
    if ONE in (expr.left, expr.right) or expr.left == expr.right:
        return None
    return expr.left, expr.right


def pattern_pairs(analysis: Analysis, comparisons: Iterable[Comparison]) -> list[Pair]:
    """Every distinct ``a - b`` of two patterned cases among ``comparisons`` (the smooth cases
    left out), paired over the seeds of the figure's reference."""
    out, seen = [], set()
    for c in comparisons:
        cases = _two_cases(c.expr)
        ref = analysis.references.get(c.figure)
        if cases is None or ref is None or any(x in ref.cases for x in cases):
            continue
        key = (c.figure, c.quantity, frozenset(cases))
        if key in seen:
            continue
        seen.add(key)
        data, seeds = analysis.figures[c.figure], list(ref.seeds)
        a, b = (data.values(x, c.quantity, seeds) for x in cases)
        out.append(_pair(c.label, c.figure, c.quantity, a, b))
    return out


def against_smooth(analysis: Analysis, figure: str) -> list[Pair]:
    """Every patterned case of ``figure`` against its smooth reference, seed by seed, for both
    coefficients."""
    data, ref = analysis.figures[figure], analysis.references[figure]
    seeds = list(ref.seeds)
    out = []
    for case in data.runs:
        if case in ref.cases:
            continue
        for q in QUANTITIES:
            out.append(
                _pair(f"{case} - smooth", figure, q, data.values(case, q, seeds), ref.values(q, seeds))
            )
    return out


def _quantiles(values: Sequence[float], signed: bool = True) -> str:
    v = np.asarray([x for x in values if math.isfinite(x)])
    if not len(v):
        return "n/a"
    lo, med, hi = np.quantile(v, [0.1, 0.5, 0.9])
    f = "+.2f" if signed else ".2f"
    return f"median {med:{f}} (10-90 %: {lo:{f}} to {hi:{f}})"


def notes(analysis: Analysis, comparisons: Sequence[Comparison]) -> list[str]:
    """The pairing numbers as lines for ``reanalysis.md``: per figure the correlation of the
    patterned cases with the smooth reference, then the pattern-against-pattern comparisons of
    the claims (correlation, and paired over unpaired standard error)."""
    lines = []
    for figure, ref in analysis.references.items():
        if len(ref.cases) == 2 and ref.how != "the same runs":
            data, seeds = analysis.figures[figure], list(ref.seeds)
            x, y = (data.values(c, "mu_s", seeds) for c in ref.cases)
            xy = _pair(" - ".join(ref.cases), figure, "mu_s", x, y)
            lines.append(
                f"pairing, {figure}: per-seed correlation of the smooth (mu_s)_M along x and along y "
                f"{xy.correlation:+.2f} ({xy.n} seeds)"
            )
        pairs = against_smooth(analysis, figure)
        for q in QUANTITIES:
            rho = [p.correlation for p in pairs if p.quantity == q]
            if rho:
                mean = float(np.nanmean(rho)) if np.isfinite(rho).any() else math.nan
                lines.append(
                    f"pairing, {figure}: per-seed correlation of the {len(rho)} patterned cases with the "
                    f"smooth reference, ({q})_M: mean {mean:+.2f}, {_quantiles(rho)}"
                )
    pp = pattern_pairs(analysis, comparisons)
    if pp:
        lines.append(
            f"pairing, the claims' {len(pp)} comparisons of two patterns: per-seed correlation "
            f"{_quantiles([p.correlation for p in pp])}; paired over unpaired standard error "
            f"{_quantiles([p.se_ratio for p in pp], signed=False)}"
        )
    return lines
