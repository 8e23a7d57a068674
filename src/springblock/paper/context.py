"""What a recipe of ``springblock paper`` works with: the :class:`Context` (sizes, realisations, the
shared executor, output folders, cached ensembles, progress lines) and the time-left estimate.

Sizes (``ctx.size``): ``full`` is the paper's (N = 120 for the pattern studies; hours on a
laptop), ``report`` the reduced sizes behind docs/reproduction.md, ``quick`` small meshes for
a look at every figure in minutes, ``tiny`` the smallest meshes that exercise a recipe (tests).

Ensembles asked for are run on one executor shared by every recipe and cached on disk under
``<out>/ensembles/`` (with every finished realisation under ``<out>/ensembles/runs/``), so that
figures sharing runs, like fig5a and fig5b, compute them once.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from springblock.errors import ConfigError
from springblock.studies.archive import RunArchive
from springblock.studies.cache import RealisationCache
from springblock.studies.ensemble import EnsembleResult, ensemble_key, run_ensembles
from springblock.studies.ensemble_io import load_ensemble, save_ensemble
from springblock.studies.executors import LocalExecutor, SerialExecutor
from springblock.studies.tasks import RunSpec, realisation_seeds

SIZES = ("tiny", "quick", "report", "full")
DEFAULT_BASE_SEED = 2018


class Context:
    """What a recipe needs: sizes, realisations, the executor, the output folders, a logger.

    ``realisations`` overrides every recipe's default number; ``workers`` sizes the local
    process pool (default: all cores; 1 runs in this process). The executor is created on first
    use and shared by every recipe run with this context; :meth:`close` ends it. ``data_dir`` is
    the folder of per-realisation CSVs that the ``reanalysis`` target reads (it runs nothing).
    ``variant`` (a :class:`~springblock.paper.variants.Variant`) changes every run a recipe asks
    for; ``ensemble_dir`` puts the cache elsewhere than ``<out>/ensembles`` (shared by several
    contexts: the variants of the sensitivity study reuse each other's runs). ``resume_from``
    (run archive files or folders, or a :class:`~springblock.studies.archive.RunArchive`): runs
    found there are taken as done (their coefficients, without series), so that a study whose
    runs were archived and committed elsewhere resumes, or grows to more realisations.
    """

    def __init__(
        self,
        out_dir: str | os.PathLike = "out/paper",
        size: str = "full",
        realisations: int | None = None,
        workers: int | None = None,
        base_seed: int = DEFAULT_BASE_SEED,
        executor=None,
        quiet: bool = False,
        command: str = "",
        available_only: bool = False,
        data_dir: str | os.PathLike = "docs/data",
        variant=None,
        ensemble_dir: str | os.PathLike | None = None,
        resume_from: RunArchive | Sequence[str | os.PathLike] | None = None,
    ):
        if size not in SIZES:
            raise ConfigError("size", f"must be one of {', '.join(SIZES)}, got {size!r}")
        if realisations is not None and (isinstance(realisations, bool) or realisations < 1):
            raise ConfigError("realisations", f"must be an integer >= 1, got {realisations!r}")
        if workers is not None and (isinstance(workers, bool) or workers < 1):
            raise ConfigError("workers", f"must be an integer >= 1, got {workers!r}")
        self.out_dir = Path(out_dir)
        self.size = size
        self.realisations_override = realisations
        self.workers = workers
        self.base_seed = int(base_seed)
        self._executor = executor
        self._own_executor = executor is None
        self.quiet = quiet
        self.command = command
        self.runs_done = 0
        self.cached = 0
        # available_only: build figures from the ensembles already in the cache, run nothing
        self.available_only = bool(available_only)
        self.missing: dict[str, list[str]] = {}  # what -> cases not finished (available_only)
        self.data_dir = Path(data_dir)
        # a paper.variants.Variant applied to every run asked for (the sensitivity study)
        self.variant = variant
        self._ensemble_dir = None if ensemble_dir is None else Path(ensemble_dir)
        if resume_from is None or isinstance(resume_from, RunArchive):
            self.archive = resume_from
        else:
            self.archive = RunArchive(resume_from) if len(resume_from) else None
        self.restored = 0  # runs taken from the archive

    # ----- sizes -----
    @property
    def quick(self) -> bool:
        """Whether this size is one of the small ones (``tiny``, ``quick``)."""
        return self.size in ("tiny", "quick")

    def pick(self, **by_size: Any) -> Any:
        """The value for this context's size (``pick(tiny=.., quick=.., report=.., full=..)``)."""
        if self.size in by_size:
            return by_size[self.size]
        raise KeyError(f"no value for size {self.size!r}")

    # The 'tiny' size only exercises the recipes: its slider is ten times faster, so that the
    # static phase (stepped in full on patterned surfaces) is ten times shorter.
    TINY_SPEEDUP = 10.0

    def adjust(self, params):
        """The parameters a recipe asks for, as this size runs them (unchanged but for 'tiny')."""
        if self.size == "tiny":
            return params.replace(slider_velocity=params.slider_velocity * self.TINY_SPEEDUP)
        return params

    def R(self, **by_size: int) -> int:
        """Number of realisations: the override, else the recipe's value for this size."""
        if self.realisations_override is not None:
            return int(self.realisations_override)
        return int(self.pick(**by_size))

    # ----- logging -----
    def log(self, msg: str) -> None:
        """A progress line on stderr (none when quiet)."""
        if not self.quiet:
            print(msg, file=sys.stderr, flush=True)

    # ----- executor -----
    def executor(self):
        """The executor shared by every recipe run with this context (created on first use)."""
        if self._executor is None:
            self._executor = SerialExecutor() if self.workers == 1 else LocalExecutor(self.workers)
        return self._executor

    def close(self) -> None:
        """End the executor if this context created it."""
        if self._executor is not None and self._own_executor:
            self._executor.close()
            self._executor = None

    # ----- folders -----
    def fig_dir(self, name: str) -> Path:
        """The output folder of target ``name`` (created)."""
        d = self.out_dir / name
        d.mkdir(parents=True, exist_ok=True)
        return d

    @property
    def ensemble_dir(self) -> Path:
        """The folder of the cached ensembles, ``<out>/ensembles`` (created)."""
        d = self._ensemble_dir or self.out_dir / "ensembles"
        d.mkdir(parents=True, exist_ok=True)
        return d

    def seed(self, k: int = 0) -> int:
        """Seed of realisation ``k`` of the base seed (single runs use realisation 0)."""
        return realisation_seeds(self.base_seed, k + 1)[k]

    # ----- ensembles -----
    def ensembles(
        self, cases: Sequence[tuple[str, RunSpec]], R: int, what: str = "", partial: bool = False
    ) -> dict[str, EnsembleResult]:
        """R realisations of every ``(case, spec)``, all under the base seed (so that every
        ensemble shares the same realisations), as one batch on the executor. An ensemble found
        in ``<out>/ensembles/`` (same resolved run, base seed and R) is loaded, not rerun.

        With ``available_only`` nothing is run: a recipe that can draw a figure from some of its
        cases (``partial``) gets the finished ones (the others are listed in ``missing``); for
        any other recipe a missing ensemble is an error."""
        cases = list(cases)
        out: dict[str, EnsembleResult] = {}
        todo: list[tuple[str, RunSpec]] = []
        cache = self.run_cache
        for case, spec in cases:
            spec = RunSpec(self.adjust(spec.params).replace(seed=self.base_seed), spec.surface, spec.label)
            if self.variant is not None:
                spec = self.variant.spec(spec, self.out_dir)
            path = self._ensemble_path(spec, R)
            if path.exists():
                try:
                    e = load_ensemble(path)
                    if e.spec.key() == spec.key() and e.R == R:
                        e.case = case
                        out[case] = e
                        self.cached += 1
                        continue
                except Exception:  # an unreadable cache file is recomputed
                    pass
            e = self._from_runs(spec, R, cache)
            if e is not None:  # every realisation finished, the ensemble file not yet written
                e.case = case
                save_ensemble(e, path)
                out[case] = e
                self.cached += 1
                continue
            todo.append((case, spec))
        if todo and self.available_only:
            for _, spec in todo:
                # a surface that does not fit its mesh is that error (the sensitivity study records
                # the figure as not computed), not "not finished": it never could be
                spec.contact()
            label = what or "ensembles"
            if not partial or not out:
                raise ConfigError(
                    "available",
                    f"{label}: {len(todo)} of {len(cases)} ensembles are not finished in "
                    f"{self.ensemble_dir}; run without --available to compute them",
                )
            self.missing[label] = [c for c, _ in todo]
            self.log(
                f"{label}: {len(out)} of {len(cases)} ensembles finished, {len(todo)} left out (--available)"
            )
            return {case: self._post(out[case]) for case, _ in cases if case in out}
        if todo:
            n_tasks = len(todo) * R
            self.log(
                f"{what or 'ensembles'}: {len(todo)} ensemble(s) x {R} realisation(s) = {n_tasks} runs "
                f"({len(out)} found in {self.ensemble_dir})"
            )
            t0 = time.perf_counter()
            last = [t0]
            first: list[tuple[int, float]] = []  # (runs done, time) at the first report

            def progress(done, total):
                now = time.perf_counter()
                if not first:
                    first.append((done, now))
                if done == total or now - last[0] > 20:
                    last[0] = now
                    left = time_left(first[0][0], first[0][1], done, total, now)
                    self.log(
                        f"  {done}/{total} runs done, {now - t0:.0f} s"
                        + ("" if left is None else f", about {format_duration(left)} left")
                    )

            def save(k, e):  # each ensemble is saved as soon as it is complete
                save_ensemble(e, self._ensemble_path(todo[k][1], R))

            results = run_ensembles(
                [s for _, s in todo],
                R,
                base_seed=self.base_seed,
                executor=self.executor(),
                cases=[c for c, _ in todo],
                progress=progress,
                on_ensemble=save,
                cache=cache,
            )
            self.runs_done += n_tasks
            for (case, _), e in zip(todo, results):
                out[case] = e
        if cache.restored:
            self.restored += cache.restored
            self.log(f"{what or 'ensembles'}: {cache.restored} run(s) taken from the run archive")
        return {case: self._post(out[case]) for case, _ in cases}

    def _post(self, e: EnsembleResult) -> EnsembleResult:
        """The ensemble as the variant reads it (as it is without a variant)."""
        return e if self.variant is None else self.variant.ensemble(e)

    @property
    def run_cache(self) -> RealisationCache:
        """Every finished realisation, kept under ``<out>/ensembles/runs/``: an interrupted batch
        resumes run by run, and a larger R reuses the realisations of a smaller one; with the
        context's run archive behind it."""
        return RealisationCache(self.ensemble_dir / "runs", self.archive)

    def _from_runs(self, spec: RunSpec, R: int, cache: RealisationCache) -> EnsembleResult | None:
        seeds = realisation_seeds(self.base_seed, R)
        reals = []
        for s in seeds:
            r = cache.get(spec.with_seed(s))
            if r is None:
                return None
            reals.append(r)
        return EnsembleResult(spec=spec, base_seed=self.base_seed, seeds=seeds, realisations=reals)

    def _ensemble_path(self, spec: RunSpec, R: int) -> Path:
        return self.ensemble_dir / f"{ensemble_key(spec, R)}.nc"


def time_left(done0: int, t0: float, done: int, total: int, now: float) -> float | None:
    """Estimated seconds until ``total`` runs are done, from the rate since the first report.

    ``(done0, t0)`` is the first report of a batch: it counts the runs found in the run cache
    (reported at once) or the first run, so neither inflates the rate. None until a rate is known.
    """
    if done >= total:
        return 0.0
    if done <= done0 or now <= t0:
        return None
    return (total - done) * (now - t0) / (done - done0)


def format_duration(seconds: float) -> str:
    """``42 s``, ``7 min``, ``2.4 h``: a human duration for progress lines."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"
