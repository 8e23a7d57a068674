"""The ``springblock design`` command: inverse design, a search for the surfaces that optimise friction.

    springblock design SPEC.toml [--out DIR] [--trials N] [--batch K]
                       [--workers N | --scheduler ADDRESS | --dask-workers N]
                       [--force] [--dry-run] [--no-progress] [--quiet]

The work is :func:`springblock.studies.design.run_design` and
:func:`springblock.studies.design_io.write_design`; this module only reads the options. The
study is kept in ``DIR/study.db`` and every finished run in ``DIR/runs/``, so the same command
again (after Ctrl-C, a kill, or with a larger ``--trials``) resumes the search without losing or
repeating a trial. Exit status: 0 when a best design was found, 1 when no design defines every
objective or a run failed for a reason outside the model (the trial is not counted; the same
command again may retry it), 2 for bad input (nothing is run and nothing is written).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from springblock.cli.common import (
    PROG,
    add_executor_options,
    command_line,
    int_at_least,
    messenger,
    output_path,
    show_progress,
    warn,
)


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``design`` command to ``subparsers``."""
    p = subparsers.add_parser(
        "design",
        help="inverse design: search a declared space for the best surfaces (Optuna, resumable)",
        description="Search the space that SPEC.toml declares ([design.space]: pattern, sizes, "
        "levels, material maps (a list or a family of maps), parameters such as the sliding "
        "angle) for its objectives ([[design.objective]]: "
        "minimise or maximise (mu_s)_M, (mu_d)_M, their ratio or an anisotropy between directions, "
        "or bring one to a target; several give a Pareto front) with Optuna (TPE, NSGA-II, random "
        "or every point). Each trial is an ensemble of R realisations (mean and standard error); "
        "the best designs are run again with more. Writes into DIR: trials.csv, confirmed.csv, "
        "best.toml (a configuration 'springblock run' takes), best/ (configurations and masks of "
        "the best designs), history.png, pareto.png (several objectives) and summary.txt. The "
        "study is kept in DIR/study.db (SQLite) and the runs in DIR/runs/, so the same command "
        "again resumes. It costs up to trials x R x (number of angles) runs.",
        epilog="Example: springblock design examples/design-pillars.toml --out out/design. "
        "See docs/howto/design.md.",
    )
    p.add_argument("spec", metavar="SPEC.toml", help="design file ([design] with base, objective, space)")
    p.add_argument(
        "--out",
        metavar="DIR",
        type=output_path,
        default=Path("out/design"),
        help="output folder (default out/design; study.db is the study, runs/ holds every finished run)",
    )
    p.add_argument(
        "--trials",
        type=int_at_least(1),
        metavar="N",
        help="designs to evaluate in all, this session and earlier ones (default: the file's trials)",
    )
    p.add_argument(
        "--batch",
        type=int_at_least(1),
        metavar="K",
        help="trials asked and run at once (default: enough to keep every worker busy)",
    )
    add_executor_options(p)
    p.add_argument(
        "--force",
        action="store_true",
        help="start anew in a folder that holds the study of another design (its runs/ is kept)",
    )
    p.add_argument(
        "--dry-run", action="store_true", help="check the file, print the space and the cost; run nothing"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--quiet", action="store_true", help="print nothing but warnings and errors")
    p.set_defaults(func=cmd_design)
    return p


def cmd_design(args: argparse.Namespace) -> int:
    """Run ``springblock design``; return the exit status (see the module)."""
    from springblock.model.params import Parameters, parameter_warnings
    from springblock.studies.design import run_design
    from springblock.studies.design_io import write_design
    from springblock.studies.design_spec import load_design
    from springblock.studies.sweep import make_sweep_executor

    say = messenger(args.quiet)
    spec = load_design(args.spec)  # every input is checked here, before anything runs
    budget = args.trials or spec.trials
    base = Parameters.from_flat(spec.space.base_flat)
    for message in parameter_warnings(base):
        warn(message)
    angles = len(spec.angles(base.sliding_angle))
    per_design = spec.realisations * angles
    points = spec.space.points()
    say(
        f"design: {'; '.join(o.describe() for o in spec.objectives)}, on {base.nx} x {base.ny} blocks; "
        f"space of {len(spec.space.dims)} keys"
        + ("" if points is None else f", {len(points)} points")
        + f"; sampler {spec.sampler}"
    )
    extra = spec.confirm_best * (spec.confirm_realisations - spec.realisations) * angles
    say(
        f"  up to {budget} designs x {spec.realisations} realisations x {angles} angle(s) = "
        f"{budget * per_design} runs, then up to {extra} more to confirm the {spec.confirm_best} best "
        f"with {spec.confirm_realisations} realisations; study in {args.out / 'study.db'}, "
        f"runs in {args.out / 'runs'}/"
    )
    if args.dry_run:
        for line in spec.space.describe():
            say(f"  {line}")
        say("nothing run (--dry-run)")
        return 0
    executor = make_sweep_executor(
        workers=args.workers, scheduler=args.scheduler, dask_workers=args.dask_workers
    )
    batch = args.batch or max(1, math.ceil(getattr(executor, "workers", 1) / per_design))
    bar = _progress_bar(budget) if show_progress(args) else None
    t0 = time.perf_counter()
    try:
        result = run_design(
            spec,
            args.out,
            executor=executor,
            batch=batch,
            trials=budget,
            force=args.force,
            progress=None if bar is None else lambda done, _total: bar.update(done - bar.n),
        )
    except BaseException:  # Ctrl-C, SIGTERM: stop the workers now; the study and the runs are kept
        if hasattr(executor, "terminate"):
            executor.terminate()
        raise
    finally:
        if bar is not None:
            bar.close()
        executor.close()
    wall = time.perf_counter() - t0
    paths = write_design(result, args.out, command=command_line(getattr(args, "argv", ["design", args.spec])))
    say(result_text(result))
    names = sorted({p.relative_to(args.out).parts[0] for p in paths})
    say(f"({wall:.1f} s); files in {args.out}/: {', '.join(names)}")
    failed = sum(t.state == "failed" for t in result.trials)
    if failed:
        print(
            f"{PROG}: {failed} trials failed for a reason outside the model (see {args.out}/trials.csv); "
            "they do not count, and their points may be proposed again when the search resumes",
            file=sys.stderr,
        )
    if result.best is None:
        print(f"{PROG}: no design defines every objective (see {args.out}/trials.csv)", file=sys.stderr)
    return 1 if failed or result.best is None else 0


def result_text(result) -> str:
    """The lines the command prints at the end: counts, why it stopped, the best design."""
    from springblock.studies.design_io import describe_design

    evaluated = len(result.evaluated)
    lines = [
        f"{len(result.trials)} trials, {evaluated} designs evaluated; stopped: {result.stopped}; "
        f"{result.runs_computed} runs computed, {result.runs_reused} found in the run cache"
    ]
    best = result.best
    if best is not None:
        values = ", ".join(
            f"{label} = {v:.4f} ± {s:.4f}" for label, (v, s) in best.measures.items() if not math.isnan(v)
        )
        lines.append(
            f"best: trial {best.trial}, {describe_design(best.spec)}: {values} "
            f"({best.realisations} realisations)"
        )
    return "\n".join(lines)


def _progress_bar(total: int):
    from tqdm.auto import tqdm  # the notebook form in Jupyter, the terminal one elsewhere

    return tqdm(total=total, unit="design", desc="design", file=sys.stderr, dynamic_ncols=True)
