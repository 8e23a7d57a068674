"""Inverse design: a search over a declared space for the designs that optimise friction, with Optuna.

:func:`run_design` searches the space of a :class:`~springblock.studies.design_spec.DesignSpec`
with one of Optuna's samplers (TPE, NSGA-II, random, brute force) for its objectives ((mu_s)_M,
(mu_d)_M, their ratio, an anisotropy, or a target value of one; several give a Pareto front).
Each trial is a point of the space run as an ensemble of R realisations (the same seeds for every
design, so that designs differ by the design only) at the angles its measures need; the measure is
the mean over the realisations, with its standard error.

Resuming. The study lives in ``DIR/study.db``, Optuna's SQLite storage, and every finished run in
``DIR/runs/`` (:class:`~springblock.studies.cache.RealisationCache`). A search stopped at any
moment (Ctrl-C, a kill, a crash) resumes with the same call: the trials it was running (RUNNING in
the database) are failed and their points re-queued (``requeued_from``), so that no trial is lost
and none is run twice, and their finished runs come from the cache. The sampler is seeded from
``seed`` and the number of trials so far, so a resumed search does not propose again what the
first session proposed (it is reproducible, but not the sequence of an uninterrupted search).

Budget. ``trials`` counts the designs evaluated (run). A point whose design was already evaluated
is told the same values at no cost (``duplicate``), and a point that cannot be run (a size that
does not fit the mesh, a run too long) is a failed trial with its reason (``invalid``); neither
counts. The search stops when the budget is spent, when every point of a discrete space has been
tried, or after :data:`STALL_LIMIT` proposals in a row that evaluated nothing new.

Parallel runs. The realisations and angles of ``batch`` trials asked at once run as one batch on
the executor (a local pool, Dask); with TPE a batch uses Optuna's constant liar. One search runs
into a folder at a time (a lock).

Confirmation. The ``confirm_best`` best designs (one objective) or designs of the Pareto front
(several) are run again with ``confirm_realisations`` realisations (the first R come from the
cache), and the best is chosen on those values. Files: :mod:`springblock.studies.design_io`.
"""

from __future__ import annotations

import contextlib
import fcntl
import math
import os
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from springblock.engine.budget import check as check_budget
from springblock.errors import ConfigError, SpringblockError
from springblock.studies.cache import RealisationCache
from springblock.studies.design_space import point_id
from springblock.studies.design_spec import MEASURES, DesignSpec
from springblock.studies.ensemble import EnsembleResult, run_ensembles
from springblock.studies.tasks import RunSpec

__all__ = ["STALL_LIMIT", "STUDY_NAME", "Design", "DesignResult", "TrialRecord", "non_dominated"]
__all__ += ["open_study", "records", "run_design"]

STUDY_NAME = "springblock-design"
# The user attribute of a trial that holds what the search knows of it: kind (its state), design
# (run key), measures, runs, duplicate_of, reason.
ATTR = "springblock"
# Proposals in a row that evaluate nothing new (duplicates, invalid points) before the search stops.
STALL_LIMIT = 50


@dataclass
class TrialRecord:
    """One trial of the study: its ``number``, ``state`` (``complete``, ``duplicate``,
    ``invalid``, ``undefined``, ``interrupted``, ``running``, ``waiting``, ``failed``), the point
    (the values of its dimensions), the run key of its design, the measures ``{label: (mean,
    sem)}``, Optuna's objective values, the runs it used, the trial it duplicates, whether it is on
    the Pareto front and why it failed."""

    number: int
    state: str
    point: dict[str, Any]
    design: str = ""
    measures: dict[str, tuple[float, float]] = field(default_factory=dict)
    values: tuple[float, ...] | None = None
    runs: int = 0
    duplicate_of: int | None = None
    pareto: bool = False
    reason: str = ""


@dataclass
class Design:
    """A design run again to confirm it: the trial it comes from, its run (base seed, the design's
    sliding angle), its measures and objective values with ``realisations`` realisations."""

    trial: int
    point: dict[str, Any]
    spec: RunSpec
    measures: dict[str, tuple[float, float]]
    values: tuple[float, ...] | None
    realisations: int
    reason: str = ""


@dataclass
class DesignResult:
    """A search and its outcome: every trial, the confirmed designs, the best one (for several
    objectives: the confirmed design of the front best in the first objective) and the confirmed
    front (trial numbers), why the search stopped, and the runs computed and reused."""

    spec: DesignSpec
    trials: list[TrialRecord]
    confirmed: list[Design]
    best: Design | None
    front: list[int]
    stopped: str
    runs_computed: int = 0
    runs_reused: int = 0

    @property
    def evaluated(self) -> list[TrialRecord]:
        """The trials that evaluated a design (complete or undefined), in order."""
        return [t for t in self.trials if t.state in ("complete", "undefined")]


def non_dominated(values: list[tuple[float, ...]], directions: list[str]) -> list[bool]:
    """Whether each point of ``values`` is on the Pareto front: no other point is at least as good
    in every objective and better in one (``directions``: ``maximize`` or ``minimize`` each)."""
    sign = np.array([-1.0 if d == "maximize" else 1.0 for d in directions])
    v = np.array(values, dtype=float).reshape(len(values), len(directions)) * sign  # all minimised
    out = []
    for i in range(len(v)):
        worse = np.all(v <= v[i], axis=1) & np.any(v < v[i], axis=1)
        out.append(not bool(np.any(worse)))
    return out


# ----------------------------------------------------------------------------------------------
# The study
# ----------------------------------------------------------------------------------------------


def _optuna():
    import optuna  # lazily: it takes a second to import, and only this command needs it

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def _sampler(spec: DesignSpec, n_before: int, batch: int):
    optuna = _optuna()
    # Seeded by the number of trials already there: a resumed search does not repeat its proposals.
    seed = int(np.random.SeedSequence([spec.seed, n_before]).generate_state(1)[0] >> 1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        if spec.sampler == "tpe":
            return optuna.samplers.TPESampler(seed=seed, constant_liar=batch > 1)
        if spec.sampler == "nsga2":
            return optuna.samplers.NSGAIISampler(seed=seed, population_size=spec.population)
        if spec.sampler == "random":
            return optuna.samplers.RandomSampler(seed=seed)
        return _brute_force(optuna)(seed=seed)


def _brute_force(optuna):
    base: Any = optuna.samplers.BruteForceSampler

    class BruteForce(base):
        """Every point once. Optuna's sampler stops the study when it has tried every point, which
        only ``study.optimize`` allows; the search loop here stops itself (:func:`_search`)."""

        def after_trial(self, study, trial, state, values) -> None:
            """Nothing: the search loop sees that every point has been tried."""

    return BruteForce


def open_study(spec: DesignSpec, out: str | Path, *, batch: int = 1):
    """The Optuna study of ``spec`` in ``out/study.db`` (created, or loaded to resume); a
    ConfigError if the folder holds the study of another design."""
    optuna = _optuna()
    out = Path(out)
    storage = optuna.storages.RDBStorage(f"sqlite:///{out.resolve() / 'study.db'}")
    names = [s.study_name for s in optuna.get_all_study_summaries(storage, include_best_trial=False)]
    n_before = 0
    if STUDY_NAME in names:
        old = optuna.load_study(study_name=STUDY_NAME, storage=storage)
        if old.user_attrs.get("study_id") != spec.study_id():
            raise ConfigError(
                "--out",
                f"{out} holds the study of another design ({old.user_attrs.get('source', '?')}); "
                "give another folder, or --force to start this one anew there",
            )
        n_before = len(old.get_trials(deepcopy=False))
    study = optuna.create_study(
        study_name=STUDY_NAME,
        storage=storage,
        directions=spec.directions,
        sampler=_sampler(spec, n_before, batch),
        load_if_exists=True,
    )
    if STUDY_NAME not in names:
        study.set_user_attr("study_id", spec.study_id())
        study.set_user_attr("source", spec.source)
    return study


def _recover(study) -> None:
    """Fail the trials a stopped search left running, each after re-queuing its point."""
    from optuna.trial import TrialState

    trials = study.get_trials(deepcopy=False)
    requeued = {t.user_attrs.get("requeued_from") for t in trials}
    for t in trials:
        if t.state == TrialState.RUNNING:
            if t.number not in requeued:  # re-queued first: a kill between the two loses nothing
                study.enqueue_trial(t.params, user_attrs={"requeued_from": t.number})
            study.tell(t.number, state=TrialState.FAIL)


@contextlib.contextmanager
def _locked(out: Path) -> Iterator[None]:
    fd = os.open(out / ".lock", os.O_RDWR | os.O_CREAT, 0o666)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise SpringblockError(
                f"--out {out}: another design search is running into this folder"
            ) from None
        yield
    finally:
        os.close(fd)


def records(study, spec: DesignSpec) -> list[TrialRecord]:
    """Every trial of ``study`` as a :class:`TrialRecord`, in order, the Pareto front marked."""
    from optuna.trial import TrialState

    trials = study.get_trials(deepcopy=False)
    requeued = {t.user_attrs["requeued_from"]: t.number for t in trials if "requeued_from" in t.user_attrs}
    out = []
    for t in trials:
        a = t.user_attrs.get(ATTR, {})
        rec = TrialRecord(
            t.number,
            "failed",
            spec.space.normalise(t.params),
            a.get("design", ""),
            {k: _pair(v) for k, v in a.get("measures", {}).items()},
            tuple(t.values) if t.state == TrialState.COMPLETE and t.values else None,
            int(a.get("runs", 0)),
            a.get("duplicate_of"),
            reason=a.get("reason", ""),
        )
        if t.state == TrialState.RUNNING:
            rec.state = "running"
        elif t.state == TrialState.WAITING:
            rec.state = "waiting"
        elif t.number in requeued:
            rec.state = "interrupted"
            rec.reason = (
                f"the search stopped while it ran; its point was re-queued as trial {requeued[t.number]}"
            )
        elif "kind" in a:
            rec.state = a["kind"]
        out.append(rec)
    done = [r for r in out if r.state == "complete"]
    if len(spec.objectives) > 1 and done:
        for r, on in zip(done, non_dominated([r.values or () for r in done], spec.directions)):
            r.pareto = on
    return out


def _pair(v: Any) -> tuple[float, float]:
    return tuple(math.nan if x is None else float(x) for x in v)  # type: ignore[return-value]


def _jsonable(x: float) -> float | None:
    return None if not math.isfinite(x) else float(x)


# ----------------------------------------------------------------------------------------------
# Evaluating designs
# ----------------------------------------------------------------------------------------------


def _measure(spec: DesignSpec, ens: dict[float, EnsembleResult], angle: float):
    """The measures ``{label: (mean, sem)}``, the objective values (None if one is undefined), the
    reason, and the kind of the evaluation: ``complete``, ``undefined`` (the model does not define
    an objective) or ``failed`` (a run failed for a reason outside the model: retried later)."""
    for e in ens.values():
        for r in e.realisations:
            if r.is_failure:
                return {}, None, r.status_s, "failed"
    measures, values, reason = {}, [], ""
    for o in spec.objectives:
        v, s, why = MEASURES[o.measure].compute(o, ens, angle)
        measures[o.label] = (v, s)
        if math.isnan(v):
            reason = reason or f"{o.label} undefined: {why}"
        values.append(o.value(v))
    if reason:
        return measures, None, reason, "undefined"
    return measures, tuple(values), "", "complete"


def _evaluate(
    spec: DesignSpec,
    designs: list[RunSpec],
    realisations: int,
    executor,
    cache: RealisationCache,
    on_design: Callable[[int, dict[str, Any], tuple | None, str, str], None],
) -> None:
    """Run every design with ``realisations`` at its angles, as one batch; ``on_design(k,
    measures, values, reason, kind)`` (:func:`_measure`) as soon as design k is in."""
    tasks, owner = [], []
    for k, d in enumerate(designs):
        for a in spec.angles(d.params.sliding_angle):
            tasks.append(RunSpec(d.params.replace(sliding_angle=a), d.surface, maps=d.maps))
            owner.append((k, a))
    got: dict[int, dict[float, EnsembleResult]] = {k: {} for k in range(len(designs))}
    need = {k: len(spec.angles(d.params.sliding_angle)) for k, d in enumerate(designs)}

    def done(i: int, e: EnsembleResult) -> None:
        k, a = owner[i]
        got[k][a] = e
        if len(got[k]) == need[k]:
            on_design(k, *_measure(spec, got[k], designs[k].params.sliding_angle))

    run_ensembles(tasks, realisations, executor=executor, cache=cache, on_ensemble=done)


def run_design(
    spec: DesignSpec,
    out: str | Path,
    *,
    executor=None,
    batch: int = 1,
    trials: int | None = None,
    force: bool = False,
    progress: Callable[[int, int], None] | None = None,
    on_trial: Callable[[int, str], None] | None = None,
) -> DesignResult:
    """Search ``spec`` into the folder ``out`` (created; resumed if it holds this search) and
    confirm the best designs; see the module docstring. ``trials`` overrides the budget;
    ``force`` starts anew over another design's study (the run cache is kept). ``executor``
    defaults to a local pool on every core (closed at the end). ``progress(evaluated, budget)``
    after each evaluated design, ``on_trial(number, state)`` after each trial is told.
    The files: :func:`springblock.studies.design_io.write_design`."""
    out = Path(out)
    budget = spec.trials if trials is None else int(trials)
    if budget < 1:
        raise ConfigError("--trials", f"must be an integer >= 1, got {budget}")
    out.mkdir(parents=True, exist_ok=True)
    with _locked(out):
        if force and (out / "study.db").exists():
            (out / "study.db").unlink()
        study = open_study(spec, out, batch=batch)
        _recover(study)
        cache = RealisationCache(out / "runs")
        own = executor is None
        if own:
            from springblock.studies.sweep import make_sweep_executor

            executor = make_sweep_executor()
        try:
            stopped = _search(spec, study, budget, max(1, batch), executor, cache, progress, on_trial)
            confirmed, best, front = _confirm(spec, records(study, spec), executor, cache)
        finally:
            if own:
                executor.close()
        recs = records(study, spec)
    return DesignResult(
        spec, recs, confirmed, best, front, stopped, runs_computed=cache.stored, runs_reused=cache.hits
    )


def _search(spec, study, budget, batch, executor, cache, progress, on_trial) -> str:
    """Ask, evaluate and tell trials until the budget is spent; return why the search stopped."""
    from optuna.trial import TrialState

    known: dict[str, tuple[int, tuple | None, dict, str]] = {}  # design -> (trial, values, measures, why)
    seen: set[str] = set()
    for r in records(study, spec):
        if r.state in ("complete", "undefined"):  # the trials that evaluated a design
            known[r.design] = (r.number, r.values, {k: list(v) for k, v in r.measures.items()}, r.reason)
        if r.state in ("complete", "undefined", "duplicate", "invalid"):
            seen.add(point_id(r.point))
    points = spec.space.points()
    size = None if points is None else len(points)
    idle = 0

    def tell(trial, kind: str, values, **attrs) -> None:
        trial.set_user_attr(ATTR, {"kind": kind, **attrs})  # one write to the database
        if values is None:
            study.tell(trial, state=TrialState.FAIL)
        else:
            study.tell(trial, list(values))
        seen.add(point_id(spec.space.normalise(trial.params)))
        if on_trial is not None:
            on_trial(trial.number, kind)

    while len(known) < budget:
        if size is not None and len(seen) >= size:
            return "exhausted"
        if idle >= STALL_LIMIT:
            return "stalled"
        groups: dict[str, list[Any]] = {}
        designs: list[RunSpec] = []
        for _ in range(min(batch, budget - len(known))):
            trial = study.ask()
            point = spec.space.suggest(trial)
            try:
                design = spec.space.resolve(point, seed=spec.base_seed)
                contact = design.contact()
                for a in spec.angles(design.params.sliding_angle):
                    check_budget(design.params.replace(sliding_angle=a), contact)
            except ConfigError as exc:
                tell(trial, "invalid", None, reason=f"{exc.key}: {exc.message}")
                idle += 1
                continue
            key = design.key()
            if key in known:
                number, values, measures, why = known[key]
                tell(
                    trial, "duplicate", values, design=key, duplicate_of=number, measures=measures, reason=why
                )
                idle += 1
                continue
            if key not in groups:
                designs.append(design)
            groups.setdefault(key, []).append(trial)
        if not designs:
            continue

        failures = [0]

        def told(
            k, measures, values, reason, kind, designs=designs, groups=groups, failures=failures
        ) -> None:
            key = designs[k].key()
            first, *others = groups[key]
            m = {label: [_jsonable(v), _jsonable(s)] for label, (v, s) in measures.items()}
            runs = spec.realisations * len(spec.angles(designs[k].params.sliding_angle))
            if kind == "failed":  # not the design's fault: its point may be proposed and run again
                for t in groups[key]:
                    tell(t, "failed", None, design=key, runs=runs, reason=reason)
                    seen.discard(point_id(spec.space.normalise(t.params)))
                failures[0] += 1
                return
            tell(first, kind, values, design=key, measures=m, runs=runs, reason=reason)
            known[key] = (first.number, values, m, reason)
            for t in others:
                tell(t, "duplicate", values, design=key, duplicate_of=first.number, measures=m, reason=reason)
            if progress is not None:
                progress(len(known), budget)

        _evaluate(spec, designs, spec.realisations, executor, cache, told)
        # Designs evaluated reset the count; runs that keep failing end the search as well.
        idle = idle + failures[0] if failures[0] else 0
    return "budget"


def _confirm(
    spec: DesignSpec, recs: list[TrialRecord], executor, cache
) -> tuple[list[Design], Design | None, list[int]]:
    """Run the best designs again with ``confirm_realisations`` and choose the best on those."""
    done = [r for r in recs if r.state == "complete" and r.values]
    if not done:
        return [], None, []
    sign = [1.0 if d == "minimize" else -1.0 for d in spec.directions]
    if len(spec.objectives) == 1:
        chosen = sorted(done, key=lambda r: (sign[0] * r.values[0], r.number))  # type: ignore[index]
    else:
        chosen = sorted((r for r in done if r.pareto), key=lambda r: (sign[0] * r.values[0], r.number))  # type: ignore[index]
    chosen = chosen[: spec.confirm_best]
    designs = [spec.space.resolve(r.point, seed=spec.base_seed) for r in chosen]
    confirmed: list[Design | None] = [None] * len(chosen)

    def got(k: int, measures, values, reason, _kind) -> None:
        r = chosen[k]
        confirmed[k] = Design(
            r.number, r.point, designs[k], measures, values, spec.confirm_realisations, reason
        )

    _evaluate(spec, designs, spec.confirm_realisations, executor, cache, got)
    ok = [d for d in confirmed if d is not None and d.values is not None]
    if not ok:
        return [d for d in confirmed if d is not None], None, []
    if len(spec.objectives) == 1:
        best = min(ok, key=lambda d: sign[0] * d.values[0])  # type: ignore[index]
        front = [best.trial]
    else:
        on = non_dominated([d.values or () for d in ok], spec.directions)
        front_designs = [d for d, f in zip(ok, on) if f]
        best = min(front_designs, key=lambda d: sign[0] * d.values[0])  # type: ignore[index]
        front = [d.trial for d in front_designs]
    return [d for d in confirmed if d is not None], best, front
