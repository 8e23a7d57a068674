"""The paired re-analysis of a figure's claims from its per-realisation data (docs/data/*.csv).

Every case of a pattern figure uses the realisations (seeds) of its smooth reference, so two cases
are compared seed by seed. A claim of docs/reproduction.md is a list of :class:`Comparison` s,
each one difference (``a - b``, ``a - 1`` or a difference of differences) that the claim says is
positive or negative, and a rule that turns their outcomes into a verdict. Each comparison is
decided twice:

old rule (:mod:`springblock.paper.verdicts`)
    the ratio of means of each case over the smooth surface sliding the same way, errors
    propagated, significant beyond :data:`~springblock.paper.verdicts.SIGNIFICANCE` combined
    standard errors (a shared reference's error counted once): what the recipes do.
new rule
    the per-seed linear combination ``u_k`` of the raw coefficients (``a_k - b_k``, or ``a_k``
    for a comparison with the level 1) over the per-seed smooth reference ``v_k``: the ratio of
    means ``mean(u) / mean(v)`` with Fieller's Student-t interval on R - 1 degrees of freedom
    and the paired t-test (:func:`~springblock.studies.stats.paired_ratio`), significant at
    p < :data:`~springblock.studies.stats.ALPHA`. Between two patterned cases the test is that
    of ``mean(a - b) == 0``: the smooth mean, a common positive factor, changes neither the sign
    nor the test and only sets the interval's scale; against the level 1 the test is that of
    ``mean(a - v) == 0``, and the reference's scatter enters through the per-seed differences.

Where a figure has smooth runs in two sliding directions (figures 7 and 9), the reference is
pooled (:func:`reference`): the same runs are used once, runs of the same seeds are averaged seed
by seed (keeping the pairing: R values, R - 1 degrees of freedom), and references of different
seeds cannot be paired and are refused.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from springblock.errors import ConfigError
from springblock.paper.verdicts import SIGNIFICANCE, compare
from springblock.studies.ensemble_io import read_csv
from springblock.studies.stats import (
    ALPHA,
    Measured,
    Ratio,
    Stat,
    TTest,
    bonferroni,
    difference,
    holm,
    paired_ratio,
    ratio,
)

QUANTITIES = ("mu_s", "mu_d")


# ----------------------------------------------------------------------------------------------
# Data
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Run:
    """One realisation of one case: its run key, seed, sliding angle (deg) and coefficients
    (None where the run does not define them)."""

    case: str
    run_key: str
    seed: int
    angle: float
    mu_s: float | None
    mu_d: float | None


@dataclass
class FigureData:
    """The runs of one figure, by case and seed, read from its CSV (:func:`read_figure`)."""

    name: str
    path: Path
    runs: dict[str, dict[int, Run]] = field(default_factory=dict)

    def seeds(self, case: str) -> list[int]:
        """The seeds of ``case``, in the file's order."""
        return list(self._case(case))

    def values(self, case: str, quantity: str, seeds: Sequence[int] | None = None) -> np.ndarray:
        """``quantity`` of ``case`` seed by seed (NaN where undefined), for ``seeds`` (default all)."""
        runs = self._case(case)
        seeds = list(runs) if seeds is None else seeds
        out = [getattr(runs[s], quantity) if s in runs else None for s in seeds]
        return np.array([math.nan if v is None else v for v in out], dtype=float)

    def stat(self, case: str, quantity: str) -> Stat:
        """Mean and standard error of ``quantity`` over every realisation of ``case``."""
        runs = self._case(case)
        return Stat.of([getattr(r, quantity) for r in runs.values()], list(runs))

    def angle(self, case: str) -> float:
        """The sliding angle of ``case`` (deg)."""
        return next(iter(self._case(case).values())).angle

    def _case(self, case: str) -> dict[int, Run]:
        if case not in self.runs:
            raise ConfigError("data", f"{self.path}: no case {case!r}; cases: {', '.join(self.runs)}")
        return self.runs[case]


def read_figure(name: str, path: str | Path) -> FigureData:
    """The runs of figure ``name`` from a CSV of :func:`springblock.studies.ensemble_io.write_csv`
    (docs/data/*.csv, or the ``<fig>.csv`` of a recipe)."""
    path = Path(path)
    data = FigureData(name, path)
    for row in read_csv(path):
        ok = {q: row[q] if row.get(f"status_{q}", "ok") == "ok" else None for q in QUANTITIES}
        run = Run(row["case"], row["run_key"], int(row["seed"]), float(row["sliding_angle_deg"]), **ok)
        data.runs.setdefault(run.case, {})[run.seed] = run
    if not data.runs:
        raise ConfigError("data", f"{path}: no runs")
    return data


@dataclass(frozen=True)
class Reference:
    """The smooth reference of a figure for the paired analysis: ``cases`` combined seed by seed
    (``how`` says how) over ``seeds``."""

    data: FigureData
    cases: tuple[str, ...]
    seeds: tuple[int, ...]
    how: str

    def values(self, quantity: str, seeds: Sequence[int] | None = None) -> np.ndarray:
        """The reference seed by seed: the mean over :attr:`cases` (NaN if one is undefined)."""
        seeds = list(self.seeds) if seeds is None else list(seeds)
        if self.how == "the same runs":
            return self.data.values(self.cases[0], quantity, seeds)
        return np.mean([self.data.values(c, quantity, seeds) for c in self.cases], axis=0)


def reference(data: FigureData, cases: Sequence[str]) -> Reference:
    """The smooth reference of ``data`` pooled from ``cases`` (the smooth surface in each
    direction): one case as it is; cases that are the same runs (same run key for every seed)
    once; cases with the same seeds but different runs averaged seed by seed. Cases with
    different seeds: ConfigError (they cannot be paired with the patterns)."""
    cases = tuple(cases)
    seeds = tuple(data.seeds(cases[0]))
    if len(cases) == 1:
        return Reference(data, cases, seeds, "one case")
    if any(set(data.seeds(c)) != set(seeds) for c in cases[1:]):
        raise ConfigError(
            "data",
            f"{data.path}: the smooth cases {', '.join(cases)} have different seeds and cannot be paired",
        )
    keys = [[data.runs[c][s].run_key for s in seeds] for c in cases]
    if all(k == keys[0] for k in keys[1:]):
        return Reference(data, cases, seeds, "the same runs")
    return Reference(data, cases, seeds, "per-seed mean (same seeds, different runs)")


# ----------------------------------------------------------------------------------------------
# Comparisons
# ----------------------------------------------------------------------------------------------

# The level of the smooth surface in a comparison (``Diff(case, ONE)``: the normalised value - 1).
ONE = "1"


@dataclass(frozen=True)
class Diff:
    """``left - right``, each a case name, :data:`ONE` or another Diff."""

    left: str | Diff
    right: str | Diff


@dataclass(frozen=True)
class Comparison:
    """One difference that a claim says is positive (``want`` = +1) or negative (-1), of
    ``quantity`` in figure ``figure``; ``label`` names it in the tables."""

    label: str
    figure: str
    expr: Diff
    quantity: str = "mu_s"
    want: int = 1


@dataclass(frozen=True)
class Outcome:
    """A comparison decided by both rules.

    ``old`` is the difference and its standard error under the old rule and ``old_sign`` its
    sign beyond SIGNIFICANCE errors (0 if within); ``new`` the paired Student-t estimate (the
    normalised difference, or the normalised value against 1) and ``new_sign`` its sign at
    p < ALPHA; ``n`` the seeds paired.
    """

    comparison: Comparison
    old: tuple[float, float]
    old_sign: int
    new: TTest
    new_sign: int
    n: int

    @property
    def sigmas(self) -> float:
        """The old rule's difference in standard errors."""
        d, s = self.old
        return d / s if s > 0 else math.nan

    @property
    def one_sided(self) -> float:
        """The new rule's one-sided p-value in the claimed direction (near 1 against it)."""
        t = self.new
        if not math.isfinite(t.p):
            return math.nan
        leans = self.comparison.want * (t.value - t.null) > 0
        return t.p / 2 if leans else 1 - t.p / 2


def _terms(expr: str | Diff, coef: float, out: dict[str, float]) -> None:
    if isinstance(expr, Diff):
        _terms(expr.left, coef, out)
        _terms(expr.right, -coef, out)
    else:
        out[expr] = out.get(expr, 0.0) + coef


class Analysis:
    """The figures' data and their references; :meth:`decide` decides a comparison."""

    def __init__(self, figures: dict[str, FigureData], references: dict[str, Reference]):
        self.figures = figures
        self.references = references

    def old_reference(self, figure: str, case: str) -> str:
        """The case that normalises ``case`` under the old rule: the reference case with the same
        sliding angle (the smooth surface sliding the same way)."""
        data, ref = self.figures[figure], self.references[figure]
        same = [c for c in ref.cases if data.angle(c) == data.angle(case)]
        return same[0] if same else ref.cases[0]

    def _old(self, figure: str, expr: str | Diff, quantity: str) -> Measured:
        if isinstance(expr, Diff):
            return difference(self._old(figure, expr.left, quantity), self._old(figure, expr.right, quantity))
        if expr == ONE:
            return Ratio(1.0, 0.0)
        data = self.figures[figure]
        return ratio(data.stat(expr, quantity), data.stat(self.old_reference(figure, expr), quantity))

    def decide(self, c: Comparison) -> Outcome:
        """``c`` under the old rule and the new one."""
        old_left = self._old(c.figure, c.expr.left, c.quantity)
        old_right = self._old(c.figure, c.expr.right, c.quantity)
        old = difference(old_left, old_right)
        old_sign = compare(old_left, old_right, SIGNIFICANCE)
        terms: dict[str, float] = {}
        _terms(c.expr, 1.0, terms)
        one = terms.pop(ONE, 0.0)
        data, ref = self.figures[c.figure], self.references[c.figure]
        seeds = [s for s in ref.seeds if all(s in data.runs[case] for case in terms)]
        u = sum(k * data.values(case, c.quantity, seeds) for case, k in terms.items())
        v = ref.values(c.quantity, seeds)
        keep = np.isfinite(u) & np.isfinite(v)
        new = paired_ratio(np.asarray(u)[keep], v[keep], null=-one)
        return Outcome(c, old, old_sign, new, new.sign(ALPHA), int(keep.sum()))


# ----------------------------------------------------------------------------------------------
# Claims
# ----------------------------------------------------------------------------------------------

# The rules a claim is decided by: the old one (2 combined standard errors), the new one (paired
# Student-t, p < ALPHA per comparison), and the new one corrected over the claim's comparisons.
RULES = ("old", "new", "holm", "bonferroni")

# A verdict from the comparisons' agreements with the claim (+1: significant in the claimed
# sense, -1: significant against it, 0: neither) and their effects (the estimate in the claimed
# direction: positive where the means agree with the claim).
Decide = Callable[[Sequence[int], Sequence[float]], str]


@dataclass(frozen=True)
class Claim:
    """A claim of docs/reproduction.md's "Verdicts at a glance": its text there, its
    comparisons and the rule that turns their outcomes into a verdict. ``show`` is the
    comparison the tables quote: ``"weakest"`` (largest one-sided p in the claimed direction,
    for a claim that needs every comparison) or ``"strongest"`` (smallest, for a claim that
    needs one)."""

    figure: str
    text: str
    comparisons: tuple[Comparison, ...]
    decide: Decide
    show: str = "weakest"


@dataclass(frozen=True)
class ClaimResult:
    """A claim decided: its outcomes and the verdict under each rule (``old``, ``new``: p < ALPHA
    per comparison, ``holm`` and ``bonferroni``: corrected over the claim's comparisons)."""

    claim: Claim
    outcomes: tuple[Outcome, ...]
    agree: dict[str, tuple[int, ...]]
    verdicts: dict[str, str]

    @property
    def shown(self) -> Outcome:
        """The comparison the tables quote (see :attr:`Claim.show`)."""
        key = [o.one_sided if math.isfinite(o.one_sided) else 1.0 for o in self.outcomes]
        pick = max if self.claim.show == "weakest" else min
        return self.outcomes[pick(range(len(key)), key=key.__getitem__)]

    def count(self, rule: str) -> int:
        """How many comparisons are significant in the claimed sense under ``rule``."""
        return sum(a == 1 for a in self.agree[rule])


def outcome(verdict: str) -> str:
    """The first words of a verdict: yes, no, partly, not resolved."""
    for word in ("not resolved", "partly", "yes", "no"):
        if verdict.startswith(word):
            return word
    return verdict.split(" ")[0]


def evaluate(analysis: Analysis, claim: Claim) -> ClaimResult:
    """Decide every comparison of ``claim`` and its verdict under every rule of :data:`RULES`."""
    outs = tuple(analysis.decide(c) for c in claim.comparisons)
    want = [o.comparison.want for o in outs]
    ps = [o.new.p for o in outs]
    lean = [w * (1 if o.new.value > o.new.null else -1) for w, o in zip(want, outs)]
    agree = {
        "old": tuple(w * o.old_sign for w, o in zip(want, outs)),
        "new": tuple(w * o.new_sign for w, o in zip(want, outs)),
        "holm": tuple(l if r else 0 for l, r in zip(lean, holm(ps, ALPHA))),
        "bonferroni": tuple(l if r else 0 for l, r in zip(lean, bonferroni(ps, ALPHA))),
    }
    effect_old = [w * o.old[0] for w, o in zip(want, outs)]
    effect_new = [w * (o.new.value - o.new.null) for w, o in zip(want, outs)]
    verdicts = {r: claim.decide(agree[r], effect_old if r == "old" else effect_new) for r in RULES}
    return ClaimResult(claim, outs, agree, verdicts)


@dataclass(frozen=True)
class Row:
    """One verdict of the table: the claim, its number of comparisons ``m``, the comparison it
    quotes (``shown``: the old rule's difference and error ``old``, the new rule's estimate
    ``new``), how many comparisons are significant under each rule and the verdict under each."""

    figure: str
    claim: str
    m: int
    shown: str
    old: tuple[float, float]
    new: TTest
    counts: dict[str, int]
    verdicts: dict[str, str]

    def changed(self, rule: str = "new") -> bool:
        """Whether ``rule`` gives another outcome (first words) than the old rule."""
        return outcome(self.verdicts[rule]) != outcome(self.verdicts["old"])


def row_of(result: ClaimResult) -> Row:
    """The table row of a decided claim."""
    o = result.shown
    return Row(
        result.claim.figure,
        result.claim.text,
        len(result.outcomes),
        o.comparison.label,
        o.old,
        o.new,
        {r: result.count(r) for r in RULES},
        dict(result.verdicts),
    )
