"""The files of a design search, each written atomically into its folder.

=================  ============================================================================
``trials.csv``     one row per trial: :func:`trial_columns` (the point, each measure with its
                   standard error, the runs, the trial it duplicates, the Pareto front, why it
                   failed)
``confirmed.csv``  the best designs run again with more realisations, the best marked
``best.toml``      the best design as a configuration that ``springblock run`` takes as it is
                   (its ``[maps]`` table too)
``best/``          ``trial-NNNN.toml``, ``trial-NNNN.png`` and ``trial-NNNN.npy`` (its contact
                   mask) for every confirmed design
``history.png``    each objective against the trial, the best so far, the confirmed designs
``pareto.png``     several objectives: the designs in the plane of two, the Pareto front
``summary.txt``    the search in words
=================  ============================================================================

(``design.toml`` is the design file the study was made for, ``study.db`` the Optuna study and
``runs/`` the run cache: :mod:`springblock.studies.design`.)
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

from springblock import surface as _surface
from springblock.io import write_text_atomic
from springblock.model.params import Parameters
from springblock.model.toml_writer import default_header, to_toml
from springblock.provenance import source_commit, version
from springblock.studies.design import Design, DesignResult, TrialRecord
from springblock.studies.design_spec import DesignSpec
from springblock.studies.tasks import RunSpec

__all__ = ["confirmed_csv", "describe_design", "summary", "trial_columns", "trials_csv", "write_design"]


def _measure_columns(spec: DesignSpec) -> list[str]:
    cols = []
    for o in spec.objectives:
        cols += [o.label, f"{o.label}_sem"] + ([f"{o.label}_distance"] if o.target is not None else [])
    return cols


def trial_columns(spec: DesignSpec) -> list[str]:
    """The columns of ``trials.csv``: ``trial``, ``state``, one per dimension of the space (empty
    where the point does not have it), each measure and its ``_sem`` (and ``_distance`` to a
    target), ``runs``, ``duplicate_of``, ``pareto`` (several objectives), ``design`` (run key),
    ``reason``."""
    dims = [d.column for d in spec.space.dims]
    tail = ["runs", "duplicate_of"] + (["pareto"] if len(spec.objectives) > 1 else []) + ["design", "reason"]
    return ["trial", "state", *dims, *_measure_columns(spec), *tail]


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return str(v)


def _measure_cells(spec: DesignSpec, measures: dict[str, tuple[float, float]]) -> dict[str, Any]:
    row: dict[str, Any] = {}
    for o in spec.objectives:
        v, s = measures.get(o.label, (math.nan, math.nan))
        row[o.label], row[f"{o.label}_sem"] = v, s
        if o.target is not None:
            row[f"{o.label}_distance"] = abs(v - o.target)
    return row


def _write_csv(columns: list[str], rows: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    w.writeheader()
    for row in rows:
        w.writerow({c: _cell(row.get(c)) for c in columns})
    return buf.getvalue()


def trials_csv(spec: DesignSpec, trials: list[TrialRecord]) -> str:
    """``trials.csv`` as text (:func:`trial_columns`)."""
    rows = []
    for t in trials:
        row: dict[str, Any] = {"trial": t.number, "state": t.state}
        row.update({d.column: t.point.get(d.name) for d in spec.space.dims})
        row.update(_measure_cells(spec, t.measures))
        row.update(runs=t.runs, duplicate_of=t.duplicate_of, design=t.design, reason=t.reason)
        if len(spec.objectives) > 1:
            row["pareto"] = t.pareto
        rows.append(row)
    return _write_csv(trial_columns(spec), rows)


def confirmed_csv(result: DesignResult) -> str:
    """``confirmed.csv``: ``trial``, ``realisations``, the point, the measures, ``best`` (the
    design reported), ``front`` (on the confirmed Pareto front), ``design``, ``reason``."""
    spec = result.spec
    dims = [d.column for d in spec.space.dims]
    columns = ["trial", "realisations", *dims, *_measure_columns(spec), "best", "front", "design", "reason"]
    rows = []
    for d in result.confirmed:
        row: dict[str, Any] = {"trial": d.trial, "realisations": d.realisations}
        row.update({dim.column: d.point.get(dim.name) for dim in spec.space.dims})
        row.update(_measure_cells(spec, d.measures))
        best = result.best is not None and d.trial == result.best.trial
        row.update(best=best, front=d.trial in result.front, design=d.spec.key(), reason=d.reason)
        rows.append(row)
    return _write_csv(columns, rows)


def _format(measures: dict[str, tuple[float, float]], spec: DesignSpec) -> str:
    parts = []
    for o in spec.objectives:
        v, s = measures.get(o.label, (math.nan, math.nan))
        parts.append(f"{o.label} = " + ("undefined" if math.isnan(v) else f"{v:.4f} ± {s:.4f}"))
    return ", ".join(parts)


def _design_toml(spec: DesignSpec, d: Design, command: str, source: str) -> str:
    angles = sorted(set(spec.angles(d.spec.params.sliding_angle)))
    header = "\n".join(
        [
            default_header(command),
            f"The design of trial {d.trial} of the search in {source}: {_format(d.measures, spec)}",
            f"(means over {d.realisations} realisations whose seeds are drawn from run.seed = "
            f"{d.spec.params.seed}, at sliding angles {', '.join(f'{a:g}' for a in angles)} deg).",
            "This file is one realisation of it, at the design's own sliding angle.",
        ]
    )
    return to_toml(d.spec.params, d.spec.surface, header, d.spec.maps)


def summary(result: DesignResult, command: str = "") -> str:
    """``summary.txt``: the search, its trials by state, why it stopped, the confirmed designs."""
    spec = result.spec
    p = Parameters.from_flat(spec.space.base_flat)
    counts: dict[str, int] = {}
    for t in result.trials:
        counts[t.state] = counts.get(t.state, 0) + 1
    why = {
        "budget": f"its budget of {spec.trials} designs is spent",
        "exhausted": "every point of the space has been tried",
        "stalled": "the sampler kept proposing points already tried or invalid",
    }.get(result.stopped, result.stopped)
    lines = [
        f"springblock {version()} (source {source_commit()})",
        *([f"command: {command}"] if command else []),
        "",
        f"design search of {spec.source}: {'; '.join(o.describe() for o in spec.objectives)}",
        f"  {p.nx} x {p.ny} blocks, {spec.realisations} realisations per design (base seed "
        f"{spec.base_seed}), sampler {spec.sampler} (seed {spec.seed})",
        "  space: " + "; ".join(spec.space.describe()),
        f"  {len(result.trials)} trials: " + ", ".join(f"{n} {s}" for s, n in sorted(counts.items())),
        f"  the search stopped: {why}",
        f"  runs: {result.runs_computed} computed, {result.runs_reused} found in the run cache",
        "",
        f"confirmed with {spec.confirm_realisations} realisations:",
    ]
    for d in result.confirmed:
        mark = " (best)" if result.best is not None and d.trial == result.best.trial else ""
        on = " (front)" if len(spec.objectives) > 1 and d.trial in result.front else ""
        lines.append(f"  trial {d.trial}{mark}{on}: {describe_design(d.spec)}, {_point(d.point)}")
        lines.append(f"    {_format(d.measures, spec)}" + (f"; {d.reason}" if d.reason else ""))
    if result.best is None:
        lines.append("  no design defines every objective")
    return "\n".join(lines) + "\n"


def describe_design(spec: RunSpec) -> str:
    """A design in words: its surface, and its maps when it has some."""
    maps = spec.maps.describe().replace("\n", "; ")
    return _surface.describe(spec.surface) + (f" with maps {maps}" if maps else "")


def _point(point: dict[str, Any]) -> str:
    return ", ".join(f"{k} = {v}" for k, v in point.items()) or "the base"


def write_design(
    result: DesignResult, out: str | Path, *, command: str = "", plot: bool = True
) -> list[Path]:
    """Write the files of the module docstring into ``out``; return their paths."""
    out = Path(out)
    spec = result.spec
    paths = [write_text_atomic(out / "trials.csv", trials_csv(spec, result.trials))]
    if spec.text:
        paths.append(write_text_atomic(out / "design.toml", spec.text))
    if result.confirmed:
        paths.append(write_text_atomic(out / "confirmed.csv", confirmed_csv(result)))
    if result.confirmed:
        (out / "best").mkdir(parents=True, exist_ok=True)
    for d in result.confirmed:
        name = f"trial-{d.trial:04d}"
        paths.append(
            write_text_atomic(out / "best" / f"{name}.toml", _design_toml(spec, d, command, str(out)))
        )
        contact = d.spec.contact()
        paths += [_surface.write_mask(contact, out / "best" / f"{name}.{ext}") for ext in ("png", "npy")]
    if result.best is not None:
        paths.append(write_text_atomic(out / "best.toml", _design_toml(spec, result.best, command, str(out))))
    if plot:
        paths += _plots(result, out)
    paths.append(write_text_atomic(out / "summary.txt", summary(result, command)))
    return paths


def _plots(result: DesignResult, out: Path) -> list[Path]:
    from springblock.viz.design import plot_history, plot_pareto  # lazily: matplotlib is slow to import

    spec = result.spec
    done = [t for t in result.trials if t.state == "complete"]
    labels = [o.short for o in spec.objectives]
    measures = [[t.measures.get(o.label, (math.nan, math.nan)) for t in done] for o in spec.objectives]
    best_so_far = []
    for k, o in enumerate(spec.objectives):
        sign = 1.0 if o.study_direction == "minimize" else -1.0
        line, best, best_value = [], math.nan, math.inf
        for t in done:
            if t.values is not None and sign * t.values[k] < best_value:
                best_value, best = sign * t.values[k], t.measures[o.label][0]
            line.append(best)
        best_so_far.append(line)
    confirmed = [(d.trial, [d.measures[o.label] for o in spec.objectives]) for d in result.confirmed]
    title = f"{spec.source}: {len(done)} designs evaluated"
    paths = [
        plot_history(
            out / "history.png",
            [t.number for t in done],
            measures,
            labels,
            best_so_far,
            targets=[o.target for o in spec.objectives],
            confirmed=confirmed,
            title=title,
        )
    ]
    if len(spec.objectives) > 1:
        paths.append(
            plot_pareto(
                out / "pareto.png",
                [[t.measures[o.label] for o in spec.objectives] for t in done],
                [t.pareto for t in done],
                labels,
                confirmed=[c for _, c in confirmed],
                title=title,
            )
        )
    return paths
