"""Measures of the recorded friction curve mu(t) and slipping fraction (docs/model.md section 6).

The series are those of :attr:`springblock.observe.result.Result.series`: ``time`` [s], ``mu``
(dimensionless), ``slip`` (fraction of contact blocks slipping) and ``ever`` (fraction of contact
blocks that have slipped at least once), sampled every ``sample_interval`` seconds from t = 0.
Unlike (mu_s)_M and (mu_d)_M, which the kernel accumulates at every step, these measures depend
on the sampling interval.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class KineticStatistics:
    """The sliding regime after full detachment, from the recorded samples.

    ``mu_sd`` is the standard deviation of mu(t) (dimensionless: the size of the stick-slip
    oscillations); ``slip_max`` and ``slip_mean`` are the largest and the mean fraction of contact
    blocks slipping at once (collective slips).
    """

    mu_sd: float
    slip_max: float
    slip_mean: float


def kinetic_statistics(
    time: np.ndarray, mu: np.ndarray, slip: np.ndarray, t_full: float | None
) -> KineticStatistics | None:
    """Statistics of the samples at ``time >= t_full`` (full detachment, s); None when there is no
    full detachment or fewer than two samples after it."""
    if t_full is None:
        return None
    after = time >= t_full
    if np.count_nonzero(after) < 2:
        return None
    return KineticStatistics(
        mu_sd=float(np.std(mu[after])),
        slip_max=float(np.max(slip[after])),
        slip_mean=float(np.mean(slip[after])),
    )


def late_kinetic(
    mu: np.ndarray, slip: np.ndarray, t_full: float, sample_interval: float, start: float = 0.5
) -> tuple[float, float] | None:
    """Standard deviation of mu(t) and largest fraction of contact blocks slipping at once over the
    late kinetic phase: from ``start`` (a fraction of the kinetic phase, from full detachment at
    ``t_full`` seconds to the end of the record) on, the sliding regime without the recovery that
    follows the rupture. None when that part holds fewer than two samples."""
    n = len(mu)
    k0 = int(math.ceil(t_full / sample_interval))
    k = k0 + int(start * max(n - k0, 0))
    if n - k < 2:
        return None
    return float(np.std(mu[k:])), float(np.max(slip[k:]))


def static_rise_linearity(mu: np.ndarray, sample_interval: float, t_peak: float) -> float | None:
    """R^2 (dimensionless) of a straight-line fit of mu(t) over [0, 0.9 t_peak] (t_peak in s):
    1 for a linear static rise. None with fewer than three samples or a constant mu."""
    k = int(0.9 * t_peak / sample_interval)
    if k < 3:
        return None
    t = np.arange(k) * sample_interval
    y = mu[:k]
    a, b = np.polyfit(t, y, 1)
    res = y - (a * t + b)
    tot = y - y.mean()
    return float(1 - (res @ res) / (tot @ tot)) if tot @ tot > 0 else None


def first_slip_time(time: np.ndarray, ever: np.ndarray) -> float:
    """Time [s] of the first sample at which some contact block has slipped (0 if none has)."""
    moved = np.flatnonzero(ever > 0)
    return float(time[moved[0]]) if moved.size else 0.0


def first_prominent_peak(
    mu: np.ndarray, dt: float, t_full: float | None, prominence: float = 0.01
) -> float | None:
    """The first prominent maximum of mu(t) before full detachment: the value of the first local
    maximum of the samples ``mu`` (every ``dt`` seconds) up to ``t_full`` [s] whose prominence (how
    far mu falls on both sides before it rises above that maximum again) is at least
    ``prominence`` times the largest value there; the largest value itself when no local
    maximum is that prominent. None without samples or without full detachment.

    (mu_s)_M is the largest value of mu before full detachment; where mu(t) has an early peak and
    then climbs again to a higher one, the two definitions differ (docs/reproduction.md, figure
    5a's dip). Prominence as in :func:`scipy.signal.find_peaks`.
    """
    from scipy.signal import find_peaks  # lazily: scipy takes a second to import

    if t_full is None or len(mu) == 0:
        return None
    head = np.asarray(mu[: int(round(t_full / dt)) + 1], dtype=float)
    head = head[np.isfinite(head)]
    if head.size == 0:
        return None
    top = float(head.max())
    peaks, _ = find_peaks(head, prominence=prominence * top)
    return float(head[peaks[0]]) if peaks.size else top
