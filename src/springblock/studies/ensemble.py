"""Ensembles: R realisations of one run (new random coefficients each), their statistics, and running them.

An ensemble is one :class:`~springblock.studies.tasks.RunSpec` repeated with the seeds
:func:`~springblock.studies.tasks.realisation_seeds` draws from a base seed. Every realisation
runs as an independent task on an executor (default: a
:class:`~springblock.studies.executors.LocalExecutor` with one worker per core); the outcomes are
put back in the order of the seeds, so the same base seed gives the same numbers, bit for bit,
whatever the executor and the number of workers.

The statistics (:mod:`springblock.studies.stats`) are over the realisations that define a
quantity: a realisation whose coefficient is undefined (``Result.coefficients.mu_s is None``:
full detachment not reached, kinetic phase too short, unstable run) or whose task failed is
listed in :attr:`~springblock.studies.stats.Stat.excluded` with the reason, never averaged. A
patterned ensemble is normalised by the smooth one under the same mesh and the same seeds.
Files: :mod:`springblock.studies.ensemble_io`; finished realisations on disk:
:mod:`springblock.studies.cache`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from springblock import surface
from springblock.errors import ConfigError
from springblock.model.params import Parameters
from springblock.observe.friction_curve import late_kinetic
from springblock.studies.executors import LocalExecutor
from springblock.studies.realisation import Realisation, realise, require_series
from springblock.studies.stats import Ratio, Stat, ratio
from springblock.studies.tasks import RunSpec, realisation_seeds


@dataclass
class EnsembleResult:
    """R realisations of one run.

    ``spec`` is the run with the base seed (its key, with R, identifies the ensemble:
    :func:`ensemble_key`); ``realisations`` are in the order of ``seeds``; ``attrs`` are extra
    attributes kept in its file.
    """

    spec: RunSpec
    base_seed: int
    seeds: list[int]
    realisations: list[Realisation]
    case: str = ""
    attrs: dict[str, Any] = field(default_factory=dict)

    # ----- statistics -----
    @property
    def R(self) -> int:
        """The number of realisations."""
        return len(self.seeds)

    @property
    def params(self) -> Parameters:
        """The parameters of the run (with the base seed)."""
        return self.spec.params

    @property
    def mu_s_values(self) -> np.ndarray:
        """(mu_s)_M of every realisation, NaN where undefined."""
        return np.array([np.nan if r.mu_s is None else r.mu_s for r in self.realisations])

    @property
    def mu_d_values(self) -> np.ndarray:
        """(mu_d)_M of every realisation, NaN where undefined."""
        return np.array([np.nan if r.mu_d is None else r.mu_d for r in self.realisations])

    @property
    def mu_s(self) -> Stat:
        """Mean and standard error of (mu_s)_M."""
        return Stat.of(
            [r.mu_s for r in self.realisations], self.seeds, [r.status_s for r in self.realisations]
        )

    @property
    def mu_d(self) -> Stat:
        """Mean and standard error of (mu_d)_M."""
        return Stat.of(
            [r.mu_d for r in self.realisations], self.seeds, [r.status_d for r in self.realisations]
        )

    def stat(self, name: str) -> Stat:
        """Mean and sem of ``mu_s``, ``mu_d`` or a kinetic statistic (``kinetic_sd``,
        ``kinetic_slip_max``, ``kinetic_slip_mean``, ``t_peak``, ``t_full``)."""
        if name == "mu_s":
            return self.mu_s
        if name == "mu_d":
            return self.mu_d
        vals = [getattr(r, name) for r in self.realisations]
        return Stat.of(
            vals,
            self.seeds,
            [r.status_d if name.startswith("kinetic") else r.status_s for r in self.realisations],
        )

    def late_kinetic(self, start: float = 0.5) -> tuple[Stat, Stat]:
        """Standard deviation of mu(t) and largest fraction of contact blocks slipping at once
        over the late kinetic phase, from ``start`` (a fraction of the kinetic phase) on
        (:func:`springblock.observe.friction_curve.late_kinetic`), over the realisations."""
        dt = self.sample_interval
        sds, mxs, why = [], [], []
        for r in self.realisations:
            if r.is_failure or not r.fully_detached:
                late, reason = None, r.status_d
            else:
                require_series(r, "the late kinetic statistics")
                late = late_kinetic(r.mu, r.slip, r.t_full, dt, start)
                reason = "ok" if late is not None else "kinetic phase too short"
            sds.append(None if late is None else late[0])
            mxs.append(None if late is None else late[1])
            why.append(reason)
        return Stat.of(sds, self.seeds, why), Stat.of(mxs, self.seeds, why)

    def normalised(self, smooth: EnsembleResult, which: str = "mu_s") -> Ratio:
        """This ensemble's mean ``which`` divided by the smooth one's (same mesh and seeds)."""
        check_comparable(self, smooth)
        return ratio(self.stat(which), smooth.stat(which))

    @property
    def description(self) -> str:
        """The surface in words (:func:`springblock.surface.describe`)."""
        return surface.describe(self.spec.surface)

    def summary(self) -> str:
        """Human-readable lines: the mesh, R, both coefficients and every exclusion."""
        p = self.params
        lines = [
            f"{self.case or self.description}: {p.nx} x {p.ny} blocks, sliding angle "
            f"{p.sliding_angle:g} deg, {self.R} realisations (base seed {self.base_seed})",
            f"  (mu_s)_M = {self.mu_s}",
            f"  (mu_d)_M = {self.mu_d}",
        ]
        for seed, why in self.mu_s.excluded:
            lines.append(f"  excluded from (mu_s)_M: seed {seed}: {why}")
        for seed, why in self.mu_d.excluded:
            lines.append(f"  excluded from (mu_d)_M: seed {seed}: {why}")
        return "\n".join(lines)

    # ----- series -----
    def padded(self, name: str = "mu") -> np.ndarray:
        """The ``mu`` (or ``slip``) series of every realisation, shape (R, T), padded with NaN."""
        rows = [getattr(r, name) for r in self.realisations]
        T = max((len(x) for x in rows), default=0)
        out = np.full((len(rows), T), np.nan)
        for k, x in enumerate(rows):
            out[k, : len(x)] = x
        return out

    @property
    def sample_interval(self) -> float:
        """Time between recorded samples [s]."""
        for r in self.realisations:
            if r.sample_interval:
                return r.sample_interval
        p = self.params
        return p.steps_per_sample * p.time_step


def check_comparable(a: EnsembleResult, b: EnsembleResult) -> None:
    """Normalising ``a`` by ``b`` needs the same mesh and the same realisations (seeds)."""
    pa, pb = a.params, b.params
    if (pa.nx, pa.ny) != (pb.nx, pb.ny):
        raise ConfigError(
            "normalisation",
            f"the ensembles have different meshes: {pa.nx} x {pa.ny} "
            f"and {pb.nx} x {pb.ny}; normalise under the same N",
        )
    if list(a.seeds) != list(b.seeds):
        raise ConfigError(
            "normalisation",
            "the ensembles have different realisations (seeds); "
            "normalise under the same base seed and number of realisations",
        )


def ensemble_key(spec: RunSpec, realisations: int) -> str:
    """Identity of an ensemble: the run key of its base spec and the number of realisations."""
    return f"{spec.key()}-R{int(realisations)}"


class RealisationStore(Protocol):
    """Where finished realisations are kept between batches (e.g.
    :class:`springblock.studies.cache.RealisationCache`)."""

    def get(self, spec: RunSpec) -> Realisation | None:
        """The realisation of ``spec`` if it is kept, else None."""

    def put(self, spec: RunSpec, realisation: Realisation) -> None:
        """Keep the realisation of ``spec``."""


def run_ensembles(
    specs: Sequence[RunSpec],
    realisations: int,
    *,
    base_seed: int | None = None,
    executor=None,
    cases: Sequence[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
    on_ensemble: Callable[[int, EnsembleResult], None] | None = None,
    cache: RealisationStore | None = None,
) -> list[EnsembleResult]:
    """Run R realisations of each spec, all as one batch of tasks on ``executor``.

    Every ensemble uses the seeds ``realisation_seeds(base_seed, R)`` (``base_seed`` defaults to
    each spec's own seed), so ensembles of a batch share their realisations, as a normalisation
    needs. ``executor`` defaults to a :class:`~springblock.studies.executors.LocalExecutor` on all
    cores (closed at the end); a given executor is left open. ``progress(done, total)`` is called
    after every task, ``on_ensemble(k, ensemble)`` as soon as every realisation of spec ``k`` is
    in (to save it before the batch ends). A task that fails is recorded as a realisation without
    coefficients. With a ``cache``, realisations found in it are not rerun and every new one is
    stored in it as soon as it is in.
    """
    if isinstance(realisations, bool) or not isinstance(realisations, (int, np.integer)) or realisations < 1:
        raise ConfigError("realisations", f"must be an integer >= 1, got {realisations!r}")
    specs = list(specs)
    for spec in specs:
        # a surface that does not fit its mesh is refused before any run of the batch, not
        # after the runs queued ahead of it have been computed
        spec.contact()
    cases = list(cases) if cases is not None else [""] * len(specs)
    bases = [int(spec.params.seed if base_seed is None else base_seed) for spec in specs]
    seed_lists = [realisation_seeds(b, int(realisations)) for b in bases]
    tasks = [spec.with_seed(s) for spec, seeds in zip(specs, seed_lists) for s in seeds]
    owner = [k for k, seeds in enumerate(seed_lists) for _ in seeds]
    starts = np.cumsum([0] + [len(seeds) for seeds in seed_lists])
    missing = [len(seeds) for seeds in seed_lists]
    outcomes: list[Realisation | None] = [None] * len(tasks)
    results: list[EnsembleResult | None] = [None] * len(specs)

    def finish(k: int) -> EnsembleResult:
        return EnsembleResult(
            spec=specs[k].with_seed(bases[k]),
            base_seed=bases[k],
            seeds=list(seed_lists[k]),
            realisations=list(outcomes[starts[k] : starts[k + 1]]),
            case=cases[k],
        )

    done = 0

    def record(i: int, out: Realisation) -> None:
        nonlocal done
        outcomes[i] = out
        done += 1
        k = owner[i]
        missing[k] -= 1
        if missing[k] == 0:
            results[k] = finish(k)
            if on_ensemble is not None:
                on_ensemble(k, results[k])

    pending = []
    for i, task in enumerate(tasks):
        known = cache.get(task) if cache is not None else None
        if known is not None:
            record(i, known)
        else:
            pending.append(i)
    if done and progress is not None:
        progress(done, len(tasks))
    if not pending:
        return [r if r is not None else finish(k) for k, r in enumerate(results)]
    own = executor is None
    if own:
        executor = LocalExecutor()
    try:
        for j, out in executor.imap(realise, [tasks[i] for i in pending]):
            i = pending[j]
            if isinstance(out, BaseException):
                out = Realisation.failed(tasks[i].params.seed, tasks[i].key(), out)
            elif cache is not None:
                cache.put(tasks[i], out)
            record(i, out)
            if progress is not None:
                progress(done, len(tasks))
    finally:
        if own:
            executor.close()
    return [r if r is not None else finish(k) for k, r in enumerate(results)]


def run_ensemble(
    spec: RunSpec,
    realisations: int,
    *,
    base_seed: int | None = None,
    executor=None,
    case: str = "",
    progress: Callable[[int, int], None] | None = None,
    cache: RealisationStore | None = None,
) -> EnsembleResult:
    """R realisations of one spec (see :func:`run_ensembles`)."""
    return run_ensembles(
        [spec],
        realisations,
        base_seed=base_seed,
        executor=executor,
        cases=[case],
        progress=progress,
        cache=cache,
    )[0]
