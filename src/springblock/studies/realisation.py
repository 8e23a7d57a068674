"""One realisation of an ensemble: what is kept of a run (coefficients, kinetic statistics, series).

A :class:`Realisation` is small and picklable (no fields, no final state), so that it comes back
cheaply from a worker process; :func:`realise` is the task an executor runs for each one.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from springblock.errors import ConfigError
from springblock.observe.friction_curve import first_prominent_peak, kinetic_statistics
from springblock.observe.result import Result
from springblock.studies.tasks import RunSpec, execute


@dataclass
class Realisation:
    """What an ensemble keeps of one run.

    ``mu_s``/``mu_d`` are None where the run does not define them, with the reason in
    ``status_s``/``status_d``; ``t_peak``/``t_full`` are the times [s] of the static peak and of
    full detachment. The kinetic statistics describe the sliding regime after full detachment
    (:func:`springblock.observe.friction_curve.kinetic_statistics`): ``kinetic_sd`` is the
    standard deviation of the sampled mu(t) (the size of the stick-slip oscillations),
    ``kinetic_slip_max``/``kinetic_slip_mean`` the largest and the mean fraction of contact blocks
    slipping at once (collective slips). ``wall_time``, ``time_step`` and ``sample_interval`` are
    in seconds; ``mu`` and ``slip`` are the recorded series. ``archived_first_peak`` is the
    first prominent maximum of mu(t) (:meth:`first_peak`) of a run read from a run archive, which
    keeps that number but not the series it comes from.
    """

    seed: int
    run_key: str
    mu_s: float | None
    mu_d: float | None
    status_s: str
    status_d: str
    t_peak: float | None = None
    t_full: float | None = None
    kinetic_sd: float | None = None
    kinetic_slip_max: float | None = None
    kinetic_slip_mean: float | None = None
    wall_time: float = 0.0
    time_step: float = 0.0
    sample_interval: float = 0.0
    mu: np.ndarray = field(default_factory=lambda: np.zeros(0))
    slip: np.ndarray = field(default_factory=lambda: np.zeros(0))
    archived_first_peak: float | None = None

    @classmethod
    def failed(cls, seed: int, run_key: str, exc: BaseException) -> Realisation:
        """A run whose task raised ``exc``: no coefficient, the exception as the reason."""
        msg = f"the run failed: {type(exc).__name__}: {' '.join(str(exc).split())}"
        return cls(seed, run_key, None, None, msg, msg)

    @property
    def is_failure(self) -> bool:
        """Whether the run failed for a reason outside the model (an exception, a lost worker)."""
        return self.status_s.startswith("the run failed")

    @property
    def has_series(self) -> bool:
        """Whether the recorded series are kept (not for a run read from a run archive)."""
        return len(self.mu) > 0

    @property
    def fully_detached(self) -> bool:
        """Whether the run reached full detachment (False for a failure). A figure's CSV keeps
        no times, so for its runs (no series, no t_peak) this is read from (mu_s)_M, which is
        None exactly when full detachment was not reached."""
        if self.has_series or self.t_peak is not None:
            return self.t_full is not None
        return self.mu_s is not None

    def first_peak(self) -> float | None:
        """(mu_s)_M as the first prominent maximum of mu(t) before full detachment
        (:func:`~springblock.observe.friction_curve.first_prominent_peak`, its default
        prominence), from the series; for a run read from a run archive, the value archived with
        it (ConfigError, through :func:`require_series`, where the archive does not have it).
        None without full detachment."""
        if self.has_series or self.is_failure:
            return first_prominent_peak(self.mu, self.sample_interval, self.t_full)
        if not self.fully_detached:
            return None
        if self.archived_first_peak is None:
            require_series(self, "the first prominent maximum of mu(t)")
        return self.archived_first_peak

    @classmethod
    def from_result(cls, result: Result, run_key: str) -> Realisation:
        """What the ensemble keeps of ``result``, the run ``run_key``."""
        c = result.coefficients
        s = result.series
        kin = kinetic_statistics(s["time"], s["mu"], s["slip"], c.t_full)
        p = result.params
        return cls(
            seed=int(p.seed),
            run_key=run_key,
            mu_s=c.mu_s,
            mu_d=c.mu_d,
            status_s=c.status_s,
            status_d=c.status_d,
            t_peak=c.t_peak,
            t_full=c.t_full,
            kinetic_sd=None if kin is None else kin.mu_sd,
            kinetic_slip_max=None if kin is None else kin.slip_max,
            kinetic_slip_mean=None if kin is None else kin.slip_mean,
            wall_time=float(result.stats.get("wall_time", 0.0)),
            time_step=p.time_step,
            sample_interval=p.steps_per_sample * p.time_step,
            mu=np.asarray(s["mu"], dtype=float),
            slip=np.asarray(s["slip"], dtype=float),
        )


def require_series(r: Realisation, what: str) -> None:
    """ConfigError if ``what`` (a statistic of the series) is asked of a finished run whose
    series are not kept: a run read from a run archive (:mod:`springblock.studies.archive`),
    which would otherwise give a wrong or missing number without saying why."""
    if not r.has_series and not r.is_failure:
        raise ConfigError(
            "resume_from",
            f"{what} needs the mu(t) series of run {r.run_key}, which a run archive (or a figure's "
            "CSV) does not keep; run it again without --resume-from",
        )


def realise(spec: RunSpec) -> Realisation:
    """Run one realisation (in a worker) and keep what the ensemble needs."""
    return Realisation.from_result(execute(spec, threads=None), spec.key())
