"""The ``springblock polar`` command: friction in every direction, (mu_s)_M and (mu_d)_M against theta.

    springblock polar [SURFACE] [--angles 0:180:15] [--n N] [--realisations R] [--out DIR]
                      [--config CONFIG.toml] [--set KEY=VALUE ...] [--seed N]
                      [--workers N | --scheduler ADDRESS | --dask-workers N] [--no-progress] [--quiet]

The work is :func:`springblock.studies.polar.polar_scan` and
:meth:`~springblock.studies.polar.PolarResult.write`; this module only reads the options. Every
finished run is kept in ``DIR/runs/``, so the same command again (after Ctrl-C, a crash, or with
more angles or realisations) computes only the runs it lacks. Exit status: 0 when every run
finished, 1 when some failed (running the command again retries them), 2 for bad input (nothing
is run and nothing is written).
"""

from __future__ import annotations

import argparse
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
    """Add the ``polar`` command to the main parser's subparsers."""
    p = subparsers.add_parser(
        "polar",
        help="friction in every direction: the coefficients against the sliding angle (resumable)",
        description="Run R realisations of SURFACE at every sliding angle theta (the direction of "
        "the slider velocity from the x axis of the mesh; the pattern is not rotated) and write "
        "into DIR: polar.csv (angle_deg, mu_s, mu_s_sem, mu_d, mu_d_sem, realisations), "
        "polar.nc, polar.png (a polar plot with error bars) and summary.txt, with the "
        "anisotropy max/min of (mu_s)_M and its error. It costs R x (number of angles) runs; "
        "every finished run is kept in DIR/runs/, so the same command again resumes.",
        epilog="Example: springblock polar transversal_grooves:n=2 --angles 0:90:15 --n 20 "
        "--realisations 3 --out out/polar-grooves. See docs/howto/polar.md.",
    )
    p.add_argument(
        "surface",
        nargs="?",
        metavar="SURFACE",
        help="contact pattern, as for 'springblock surface show' (smooth, transversal_grooves:n=4, "
        "square_pillars:n_g=4,n_p=2, s6_10_4, a mask file, ...); default: the [surface] of "
        "--config, else smooth",
    )
    p.add_argument(
        "--angles",
        default="0:180:15",
        metavar="RANGE",
        help="sliding angles in degrees, within [-360, 360]: start:stop:step (stop included when "
        "it falls on the grid) or a list 0,45,90 (default 0:180:15, 13 angles); one that starts "
        "below 0 as --angles=-90:90:15",
    )
    p.add_argument(
        "--n", type=int_at_least(2), metavar="N", help="mesh N x N blocks (default 20, or the config's)"
    )
    p.add_argument(
        "--realisations",
        type=int_at_least(1),
        default=3,
        metavar="R",
        help="realisations (random thresholds) at every angle, the same R seeds at each (default 3)",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        type=output_path,
        default=Path("out/polar"),
        help="output folder (default out/polar; its runs/ holds every finished run)",
    )
    p.add_argument(
        "--config",
        metavar="CONFIG.toml",
        help="run configuration (as for 'springblock run'); its sliding_angle is replaced by the "
        "scan's angles and its [surface] by SURFACE if given; its [maps] (a composite surface) "
        "are kept, the same at every angle",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a parameter or a map (maps.NAME=VALUE) as 'springblock run --set' does "
        "(repeatable, in order, before --n)",
    )
    p.add_argument(
        "--seed", type=int, metavar="N", help="base seed of the realisations (default: the config's, 0)"
    )
    add_executor_options(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--quiet", action="store_true", help="print nothing but warnings and errors")
    p.set_defaults(func=cmd_polar)
    return p


def cmd_polar(args: argparse.Namespace) -> int:
    """Run ``springblock polar``; return the exit status (see the module)."""
    from springblock.model import config as cfg
    from springblock.model.params import parameter_warnings
    from springblock.studies.cache import RealisationCache
    from springblock.studies.polar import polar_scan, polar_specs
    from springblock.studies.sweep import make_sweep_executor
    from springblock.surface import describe

    say = messenger(args.quiet)
    overrides = [*args.overrides, *([f"n={args.n}"] if args.n is not None else [])]
    rc = cfg.load(args.config, overrides, args.seed)
    surface = rc.surface if args.surface is None else cfg.surface_table(args.surface, Path.cwd())
    name = args.surface or describe(surface)
    # Every input is checked here, before an executor is started or a file is written.
    specs = polar_specs(surface, args.angles, params=rc.params, realisations=args.realisations, maps=rc.maps)
    if rc.params.sliding_angle != 0:
        warn(
            f"sliding_angle = {rc.params.sliding_angle:g} deg of the configuration is replaced "
            "by the scan's angles"
        )
    for message in parameter_warnings(rc.params):
        warn(message)
    total = len(specs) * args.realisations
    p = rc.params
    say(
        f"polar: {len(specs)} angles x {args.realisations} realisations = {total} runs of "
        f"{name}{' with maps of ' + ', '.join(rc.maps.given()) if rc.maps else ''} on "
        f"{p.nx} x {p.ny} blocks; finished runs are kept in {args.out / 'runs'}/"
    )
    cache = RealisationCache(args.out / "runs")
    executor = make_sweep_executor(
        workers=args.workers, scheduler=args.scheduler, dask_workers=args.dask_workers, n_tasks=total
    )
    bar = _progress_bar(total) if show_progress(args) else None
    t0 = time.perf_counter()
    try:
        result = polar_scan(
            surface,
            args.angles,
            params=rc.params,
            realisations=args.realisations,
            maps=rc.maps,
            executor=executor,
            cache=cache,
            progress=None if bar is None else lambda done, _total: bar.update(done - bar.n),
        )
    except BaseException:  # Ctrl-C, SIGTERM: stop the workers now; every finished run is in DIR/runs/
        if hasattr(executor, "terminate"):
            executor.terminate()
        raise
    finally:
        if bar is not None:
            bar.close()
        executor.close()
    wall = time.perf_counter() - t0
    result.write(args.out, command=command_line(getattr(args, "argv", ["polar", name])))
    say(result.summary())
    say(
        f"{result.runs_computed} runs computed, {result.runs_reused} found in {args.out / 'runs'}/ "
        f"({wall:.1f} s); files in {args.out}/: polar.csv, polar.nc, polar.png, summary.txt"
    )
    if result.failures:
        print(
            f"{PROG}: {result.failures} of {total} runs failed (see {args.out}/summary.txt); "
            "run the same command again to retry them",
            file=sys.stderr,
        )
        return 1
    return 0


def _progress_bar(total: int):
    from tqdm.auto import tqdm  # the notebook form in Jupyter, the terminal one elsewhere

    return tqdm(total=total, unit="run", desc="polar", file=sys.stderr, dynamic_ncols=True)
