"""Statistics over realisations: mean and standard error, ratios and differences with their errors.

Mean and error
    the mean of a quantity over the realisations that define it and the standard error of that
    mean, ``sd / sqrt(n)`` with the sample standard deviation (``ddof = 1``); a realisation whose
    value is undefined is listed in :attr:`Stat.excluded` with the reason, never averaged.
Normalisation
    ``r = m_p / m_s`` with ``sem_r = |r| sqrt((sem_p / m_p)^2 + (sem_s / m_s)^2)`` (first-order
    propagation, the two means taken as independent; an ensemble normalised by the smooth one
    under the same seeds is positively correlated with it, so this error is, if anything, an
    over-estimate).
Differences
    ``a - b`` with independent errors, except between two ratios over the same reference, whose
    error is counted once (:func:`difference`).
Student-t tests (the re-analysis, :mod:`springblock.paper.reanalysis`)
    with R realisations a standard error is itself uncertain (by about 1 / sqrt(2 (R - 1)), 35 %
    for R = 5), so a mean is given with its Student-t interval on R - 1 degrees of freedom and a
    two-sided p-value (:func:`t_interval`); two cases that share their seeds are compared seed by
    seed (the mean of the per-seed differences, :func:`t_interval` of ``a - b``), and a ratio of
    means of paired samples gets Fieller's interval (:func:`paired_ratio`). :func:`holm` and
    :func:`bonferroni` correct a family of p-values for multiplicity.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Stat:
    """Mean and standard error of one quantity over an ensemble.

    ``n`` realisations entered the mean; ``excluded`` lists ``(seed, reason)`` for the others.
    ``sem`` is NaN when fewer than two values are available (no spread can be estimated), and
    ``mean`` is NaN when none is.
    """

    mean: float
    sem: float
    n: int
    excluded: tuple[tuple[int, str], ...] = ()

    @classmethod
    def of(
        cls,
        values: Sequence[float | None],
        seeds: Sequence[int] | None = None,
        reasons: Sequence[str] | None = None,
    ) -> Stat:
        """The statistic of ``values`` (None or NaN: undefined, excluded with its seed and reason)."""
        seeds = list(seeds) if seeds is not None else list(range(len(values)))
        reasons = list(reasons) if reasons is not None else ["undefined"] * len(values)
        good = [float(v) for v in values if v is not None and math.isfinite(v)]
        excluded = tuple(
            (int(s), r) for v, s, r in zip(values, seeds, reasons) if v is None or not math.isfinite(v)
        )
        return cls(*mean_sem(good), len(good), excluded)

    def format(self, digits: int = 4) -> str:
        """``0.7812 ± 0.0031 (n=5)``, with the number excluded if any."""
        if self.n == 0:
            text = "undefined (no realisation defines it)"
        elif math.isnan(self.sem):
            text = f"{self.mean:.{digits}f} ± n/a (n={self.n})"
        else:
            text = f"{self.mean:.{digits}f} ± {self.sem:.{digits}f} (n={self.n})"
        if self.excluded:
            text += f", {len(self.excluded)} excluded"
        return text

    def __str__(self) -> str:
        return self.format()


def mean_sem(values: Iterable[float]) -> tuple[float, float]:
    """Mean and standard error of the mean (sample sd with ddof = 1, over sqrt(n))."""
    x = np.asarray(list(values), dtype=float)
    if x.size == 0:
        return math.nan, math.nan
    mean = float(np.mean(x))
    if x.size < 2:
        return mean, math.nan
    return mean, float(np.std(x, ddof=1) / math.sqrt(x.size))


@dataclass(frozen=True)
class Ratio:
    """A normalised value ``value ± sem``.

    ``num_sem`` is the part of ``sem`` that comes from the numerator alone and ``reference`` the
    denominator's ``(mean, sem)``: two ratios over the same reference (patterns normalised by the
    same smooth ensemble) are compared without counting that reference's error twice
    (:func:`difference`).
    """

    value: float
    sem: float
    num_sem: float = math.nan
    reference: tuple[float, float] | None = None

    def format(self, digits: int = 3) -> str:
        """``0.812 ± 0.014``, ``0.812 ± n/a`` without an error, ``undefined`` without a value."""
        if math.isnan(self.value):
            return "undefined"
        if math.isnan(self.sem):
            return f"{self.value:.{digits}f} ± n/a"
        return f"{self.value:.{digits}f} ± {self.sem:.{digits}f}"

    def __str__(self) -> str:
        return self.format()


# A value with its standard error: a Stat, a Ratio or a plain (value, sem) pair.
Measured = Stat | Ratio | tuple[float, float]


def value_sem(x: Measured) -> tuple[float, float]:
    """``(value, standard error)`` of a Stat (its mean), a Ratio or a ``(value, sem)`` pair."""
    if isinstance(x, Stat):
        return x.mean, x.sem
    if isinstance(x, Ratio):
        return x.value, x.sem
    return float(x[0]), float(x[1])


def ratio(num: Stat | tuple[float, float], den: Stat | tuple[float, float]) -> Ratio:
    """``num / den`` with the standard error propagated to first order (independent errors)."""
    m1, s1 = value_sem(num)
    m2, s2 = value_sem(den)
    if not (math.isfinite(m1) and math.isfinite(m2)) or m2 == 0:
        return Ratio(math.nan, math.nan)
    r = m1 / m2
    ref = (float(m2), float(s2))
    if m1 == 0:
        return Ratio(r, abs(s1 / m2), abs(s1 / m2), ref)
    return Ratio(r, abs(r) * math.sqrt((s1 / m1) ** 2 + (s2 / m2) ** 2), abs(s1 / m2), ref)


def difference(a: Measured, b: Measured) -> tuple[float, float]:
    """``a - b`` and its standard error.

    Errors are independent, except for two ratios over the same reference ``(m, s)``: then
    ``a - b = (A - B) / m``, whose error is that of ``A - B`` (the numerators' errors) and, to
    first order, ``|a - b| s / m`` from the shared denominator, not the reference's full error
    counted once in each ratio.
    """
    if (
        isinstance(a, Ratio)
        and isinstance(b, Ratio)
        and a.reference is not None
        and a.reference == b.reference
        and math.isfinite(a.num_sem)
        and math.isfinite(b.num_sem)
    ):
        d = a.value - b.value
        m, s = a.reference
        return d, math.hypot(math.hypot(a.num_sem, b.num_sem), abs(d) * s / abs(m))
    ma, sa = value_sem(a)
    mb, sb = value_sem(b)
    return ma - mb, math.hypot(sa, sb)


def log_slope(points: Iterable[tuple[float, Stat]]) -> tuple[float, float]:
    """Slope ``b`` of a weighted least-squares line ``y = a + b ln N`` through ``[(N, Stat), ...]``
    (weights 1 / sem^2; points without a positive finite error are left out) and its standard
    error; NaN for both with fewer than two usable points."""
    pts = [(math.log(N), s.mean, s.sem) for N, s in points if s.n and math.isfinite(s.sem) and s.sem > 0]
    if len(pts) < 2:
        return math.nan, math.nan
    x, y, e = (np.array(v) for v in zip(*pts))
    w = 1 / e**2
    xm = np.sum(w * x) / np.sum(w)
    sxx = np.sum(w * (x - xm) ** 2)
    b = float(np.sum(w * (x - xm) * y) / sxx)
    return b, float(1 / math.sqrt(sxx))


# ----------------------------------------------------------------------------------------------
# Student-t intervals, paired samples, multiplicity
# ----------------------------------------------------------------------------------------------

# The confidence level of the intervals and the significance level of the tests.
LEVEL = 0.95
ALPHA = 0.05


def t_quantile(dof: float, level: float = LEVEL) -> float:
    """The two-sided Student-t quantile: ``t`` with P(|T| <= t) = level for ``dof`` degrees of
    freedom (4.303 for 2, 2.776 for 4 at 95 %)."""
    from scipy.stats import t as student_t  # scipy is imported on first use, not with the package

    return float(student_t.ppf(0.5 + level / 2, dof))


def t_p_value(t: float, dof: float) -> float:
    """Two-sided p-value of a Student-t statistic ``t`` on ``dof`` degrees of freedom."""
    from scipy.stats import t as student_t

    return float(2 * student_t.sf(abs(t), dof))


@dataclass(frozen=True)
class TTest:
    """An estimate with its Student-t interval and a two-sided test against ``null``.

    ``value`` is the estimate (a mean, a mean of paired differences or a ratio of means),
    ``sem`` its standard error, ``[low, high]`` the interval at :data:`LEVEL` on ``dof`` degrees of
    freedom, ``p`` the two-sided p-value of the hypothesis ``value == null``. The interval
    excludes ``null`` exactly when ``p < 1 - LEVEL`` (both come from the same t statistic).
    """

    value: float
    sem: float
    low: float
    high: float
    p: float
    dof: float
    null: float = 0.0

    def sign(self, alpha: float = ALPHA) -> int:
        """+1 if the estimate is above ``null`` with ``p < alpha``, -1 if below, 0 otherwise."""
        if not (math.isfinite(self.p) and self.p < alpha) or self.value == self.null:
            return 0
        return 1 if self.value > self.null else -1

    def format(self, digits: int = 3) -> str:
        """``+0.012 [+0.007, +0.017]``: the estimate and its interval."""
        f = f"{{:+.{digits}f}}"
        return f"{f.format(self.value)} [{f.format(self.low)}, {f.format(self.high)}]"


def _nan_test(null: float) -> TTest:
    return TTest(math.nan, math.nan, math.nan, math.nan, math.nan, 0, null)


def t_interval(values: Sequence[float] | np.ndarray, null: float = 0.0, level: float = LEVEL) -> TTest:
    """The mean of ``values`` with its Student-t interval on ``n - 1`` degrees of freedom and the
    two-sided p-value of ``mean == null``; NaN with fewer than two values.

    Applied to the per-seed differences ``a_k - b_k`` of two cases that share their seeds, it is
    the paired t-test of ``mean(a) == mean(b)``.
    """
    x = np.asarray(values, dtype=float)
    n = x.size
    if n < 2 or not np.all(np.isfinite(x)):
        return _nan_test(null)
    mean = float(np.mean(x))
    sem = float(np.std(x, ddof=1) / math.sqrt(n))
    q = t_quantile(n - 1, level)
    if sem == 0:
        p = 1.0 if mean == null else 0.0
    else:
        p = t_p_value((mean - null) / sem, n - 1)
    return TTest(mean, sem, mean - q * sem, mean + q * sem, p, n - 1, null)


def paired_ratio(
    u: Sequence[float] | np.ndarray, v: Sequence[float] | np.ndarray, null: float = 1.0, level: float = LEVEL
) -> TTest:
    """The ratio of means ``mean(u) / mean(v)`` of paired samples (``u_k``, ``v_k`` from seed k)
    with Fieller's interval and the test of ``ratio == null``.

    The test is the paired t-test of ``mean(u - null v) == 0`` (for a patterned surface ``u``
    against its smooth reference ``v`` and ``null = 1``: the patterned mean equals the smooth
    one), exact for normal pairs whatever their correlation; the interval is every ``r`` that
    this test, with ``r`` in place of ``null``, does not reject at ``level``: the roots of
    ``(mean(u) - r mean(v))^2 = t^2 var(u - r v) / n``. ``sem`` is the first-order error
    ``sd(u - ratio v) / (sqrt(n) |mean(v)|)``. The interval is unbounded (``±inf``) when
    ``mean(v)`` itself is not significantly different from 0.
    """
    a = np.asarray(u, dtype=float)
    b = np.asarray(v, dtype=float)
    n = a.size
    if n < 2 or b.size != n or not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))) or np.mean(b) == 0:
        return _nan_test(null)
    ua, vb = float(np.mean(a)), float(np.mean(b))
    cov = np.cov(a, b, ddof=1)
    suu, svv, suv = float(cov[0, 0]), float(cov[1, 1]), float(cov[0, 1])
    r = ua / vb
    sem = math.sqrt(max(suu - 2 * r * suv + r * r * svv, 0.0) / n) / abs(vb)
    q = t_quantile(n - 1, level) ** 2 / n
    qa = vb * vb - q * svv
    qb = -2 * (ua * vb - q * suv)
    qc = ua * ua - q * suu
    if qa <= 0:
        low, high = -math.inf, math.inf
    else:
        root = math.sqrt(max(qb * qb - 4 * qa * qc, 0.0))
        low, high = (-qb - root) / (2 * qa), (-qb + root) / (2 * qa)
    p = t_interval(a - null * b).p
    return TTest(r, sem, low, high, p, n - 1, null)


def welch(a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray, level: float = LEVEL) -> TTest:
    """``mean(a) - mean(b)`` of two independent samples with Welch's interval and test (the
    Welch-Satterthwaite degrees of freedom, not an integer); NaN with fewer than two values in
    either sample."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if x.size < 2 or y.size < 2:
        return _nan_test(0.0)
    vx, vy = np.var(x, ddof=1) / x.size, np.var(y, ddof=1) / y.size
    d = float(np.mean(x) - np.mean(y))
    sem = float(math.sqrt(vx + vy))
    if sem == 0:
        return TTest(d, 0.0, d, d, 1.0 if d == 0 else 0.0, math.inf)
    dof = float((vx + vy) ** 2 / (vx**2 / (x.size - 1) + vy**2 / (y.size - 1)))
    q = t_quantile(dof, level)
    return TTest(d, sem, d - q * sem, d + q * sem, t_p_value(d / sem, dof), dof)


def holm(p_values: Sequence[float], alpha: float = ALPHA) -> list[bool]:
    """Which hypotheses of a family Holm's step-down procedure rejects at family-wise level
    ``alpha``: the k-th smallest p-value (k = 0, 1, ...) is compared with ``alpha / (m - k)``,
    stopping at the first that fails. NaN p-values are never rejected (and count in m)."""
    m = len(p_values)
    order = sorted(range(m), key=lambda i: p_values[i] if math.isfinite(p_values[i]) else math.inf)
    rejected = [False] * m
    for k, i in enumerate(order):
        if not (math.isfinite(p_values[i]) and p_values[i] <= alpha / (m - k)):
            break
        rejected[i] = True
    return rejected


def bonferroni(p_values: Sequence[float], alpha: float = ALPHA) -> list[bool]:
    """Which hypotheses of a family of m the Bonferroni correction rejects: ``p <= alpha / m``."""
    m = len(p_values)
    return [math.isfinite(p) and p <= alpha / m for p in p_values]


@dataclass(frozen=True)
class LineFit:
    """A weighted least-squares line ``y = intercept + slope x``: the slope's error from the
    weights (``slope_sem``) and the fit's ``chi2`` on ``dof`` = points - 2 degrees of freedom."""

    intercept: float
    slope: float
    slope_sem: float
    chi2: float
    dof: int

    @property
    def birge(self) -> float:
        """``sqrt(chi2 / dof)``: how much larger the scatter is than the errors say (1: as said)."""
        return math.sqrt(self.chi2 / self.dof) if self.dof > 0 else math.nan


def log_fit(points: Iterable[tuple[float, Stat]]) -> LineFit:
    """The weighted line ``y = a + b ln N`` through ``[(N, Stat), ...]`` (weights 1 / sem^2, as
    :func:`log_slope`, whose slope and error it shares) with its chi^2."""
    pts = [(math.log(N), s.mean, s.sem) for N, s in points if s.n and math.isfinite(s.sem) and s.sem > 0]
    if len(pts) < 2:
        return LineFit(math.nan, math.nan, math.nan, math.nan, 0)
    x, y, e = (np.array(v) for v in zip(*pts))
    w = 1 / e**2
    xm = np.sum(w * x) / np.sum(w)
    ym = np.sum(w * y) / np.sum(w)
    sxx = np.sum(w * (x - xm) ** 2)
    b = float(np.sum(w * (x - xm) * (y - ym)) / sxx)
    a = float(ym - b * xm)
    chi2 = float(np.sum(w * (y - a - b * x) ** 2))
    return LineFit(a, b, float(1 / math.sqrt(sxx)), chi2, len(pts) - 2)
