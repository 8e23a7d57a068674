"""The ``springblock paper`` command: every figure (and video) of the paper from one command.

    springblock paper FIGURE [FIGURE ...] [--quick] [--out DIR] [--realisations R] [--workers W]
                     [--seed N] [--size {tiny,quick,report,full}]
    springblock paper all [...]        every figure, in the paper's order
    springblock paper videos [...]     video1 .. video4
    springblock paper reanalysis [--data DIR] [--out DIR]   the verdicts re-decided from the
                                       committed per-realisation data (runs nothing)
    springblock paper --list

Each figure writes into ``DIR/<figure>/``: ``<figure>.png`` (laid out like the paper's figure),
``<figure>.nc`` and ``<figure>.csv`` (its data) and ``summary.txt`` (the numbers, mean ±
standard error, that decide each claim of docs/reproduction.md). The realisations of every
ensemble are kept in ``DIR/ensembles/`` and reused by any later figure that needs the same runs.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from springblock.cli.common import UsageError, command_line, int_at_least, output_path
from springblock.errors import SpringblockError

SIZE_HELP = (
    "tiny: smallest meshes (tests, seconds); quick: small meshes and 2-3 realisations (all figures "
    "in minutes); report: the reduced sizes of docs/reproduction.md; full (default): the paper's "
    "sizes, N = 120 for patterns, 10 realisations (hours)"
)


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``paper`` command to the main parser's subparsers."""
    from springblock.paper import load_all

    reg = load_all()
    targets = ", ".join(list(reg) + ["all", "videos"])
    p = subparsers.add_parser(
        "paper",
        help="reproduce the paper's figures (data, PNG and a summary with the numbers)",
        description="Reproduce figures of Costagliola, Bosia & Pugno (2018): each target writes its data "
        "(NetCDF, CSV), a PNG laid out like the paper's figure and summary.txt with the "
        "numbers (mean ± standard error over realisations) that decide each claim.",
        epilog=f"targets: {targets}. Example: springblock paper fig5a --quick --out out/paper",
    )
    p.add_argument("targets", nargs="*", metavar="FIGURE", help="figure or video to make, 'all' or 'videos'")
    p.add_argument(
        "--quick",
        action="store_true",
        help="small meshes (N = 20-40, patterns scaled down where needed) and 2-3 realisations: "
        "every figure in about five minutes on two cores (same as --size quick)",
    )
    p.add_argument("--size", choices=("tiny", "quick", "report", "full"), default=None, help=SIZE_HELP)
    p.add_argument(
        "--out",
        metavar="DIR",
        type=output_path,
        default=Path("out/paper"),
        help="output directory (default out/paper)",
    )
    p.add_argument(
        "--realisations",
        type=int_at_least(1),
        metavar="R",
        help="realisations per ensemble (default: the figure's own, see summary.txt)",
    )
    p.add_argument(
        "--workers",
        type=int_at_least(1),
        metavar="W",
        help="worker processes (default: one per core; 1 runs everything in this process)",
    )
    p.add_argument(
        "--seed", type=int, default=None, metavar="N", help="base seed of the realisations (default 2018)"
    )
    p.add_argument(
        "--available",
        action="store_true",
        help="compute nothing: make the figures from the ensembles already finished under "
        "OUT/ensembles (while a long run is going on, or after one was stopped); fig5a/5b "
        "show the n_g finished for every structure, other figures need all their ensembles",
    )
    p.add_argument(
        "--data",
        metavar="DIR",
        type=Path,
        default=Path("docs/data"),
        help="folder of the figures' per-realisation CSVs that the 'reanalysis' target reads "
        "(default docs/data: the committed data of docs/reproduction.md; the OUT of a "
        "'paper' run at size full works too)",
    )
    p.add_argument(
        "--resume-from",
        metavar="PATH",
        type=Path,
        action="append",
        default=[],
        help="a run archive (the CSV of the 'archive' target, or a figure's per-realisation CSV as "
        "in docs/data) or a folder of them; runs found there are taken as done, without their "
        "series: a study archived elsewhere resumes, or grows to more realisations (repeatable)",
    )
    p.add_argument("--list", action="store_true", help="list the targets and exit")
    p.add_argument("--quiet", action="store_true", help="no progress messages (summaries are still printed)")
    p.set_defaults(func=run)
    return p


def resolve_targets(names) -> list[str]:
    """The figure and video names that ``names`` stand for ('all', 'videos' expanded), in order,
    each once; ConfigError for an unknown name, with the closest known one."""
    from springblock.errors import ConfigError
    from springblock.paper import figure_targets, load_all, video_targets

    reg = load_all()
    out: list[str] = []
    for n in names:
        key = n.strip().lower()
        if key == "all":
            chosen = figure_targets()
        elif key == "videos":
            chosen = video_targets()
        elif key in reg:
            chosen = [key]
        else:
            import difflib

            close = difflib.get_close_matches(key, list(reg) + ["all", "videos"], n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise ConfigError(
                "paper", f"unknown target {n!r}{hint}; allowed: {', '.join(list(reg) + ['all', 'videos'])}"
            )
        out += [c for c in chosen if c not in out]
    return out


def run(args: argparse.Namespace) -> int:
    """Run ``springblock paper``; return the exit status (1 when some of several targets failed)."""
    from springblock.paper import DEFAULT_BASE_SEED, Context, load_all

    reg = load_all()
    if args.list:
        for name, e in reg.items():
            print(f"{name:<8s} {e.title}")
        return 0
    if not args.targets:
        raise UsageError("a target is required (a figure, 'all' or 'videos'; see 'springblock paper --list')")
    size = args.size or ("quick" if args.quick else "full")
    if args.quick and args.size not in (None, "quick"):
        raise UsageError(f"--quick and --size {args.size} contradict each other")
    targets = resolve_targets(args.targets)
    command = command_line(getattr(args, "argv", ["paper", *args.targets]))
    ctx = Context(
        args.out,
        size=size,
        realisations=args.realisations,
        workers=args.workers,
        base_seed=DEFAULT_BASE_SEED if args.seed is None else args.seed,
        quiet=args.quiet,
        command=command,
        available_only=args.available,
        data_dir=args.data,
        resume_from=args.resume_from,
    )
    failures: list[str] = []
    done = []
    t_all = time.perf_counter()
    try:
        for name in targets:
            t0 = time.perf_counter()
            sized = f" (size '{size}')" if reg[name].kind != "analysis" else ""
            ctx.log(f"== {name}: {reg[name].title}{sized}")
            try:
                out = reg[name].run(ctx)
            except SpringblockError:
                if len(targets) == 1:
                    raise
                failures.append(f"{name}: {sys.exc_info()[1]}")
                continue
            except ImportError as exc:
                if len(targets) == 1:
                    raise SpringblockError(f"{name}: {exc}") from None
                failures.append(f"{name}: {exc}")
                continue
            dt = time.perf_counter() - t0
            done.append((name, dt))
            summary = Path(ctx.out_dir / name / "summary.txt")
            if summary.exists():
                print(summary.read_text(encoding="utf-8").rstrip())
            print(f"{name}: {len(out.files)} files in {ctx.out_dir / name}/ ({dt:.0f} s)")
            print()
    finally:
        ctx.close()
    total = time.perf_counter() - t_all
    if len(targets) > 1:
        _write_index(ctx, done, failures, total)
    print(
        f"done: {len(done)} target(s) in {total:.0f} s ({ctx.runs_done} runs, {ctx.cached} ensembles reused"
        + (f", {ctx.restored} runs from the archive" if ctx.restored else "")
        + ")"
    )
    if failures:
        for f in failures:
            print(f"springblock: error: {f}", file=sys.stderr)
        return 1
    return 0


def _write_index(ctx, done, failures, total) -> None:
    from springblock.io import write_text_atomic

    parts = [
        f"springblock paper: {len(done)} target(s), size '{ctx.size}', base seed {ctx.base_seed}, "
        f"{total:.0f} s",
        f"command: {ctx.command}",
        "",
    ]
    for name, dt in done:
        s = ctx.out_dir / name / "summary.txt"
        parts.append(f"#### {name} ({dt:.0f} s)")
        parts.append(s.read_text(encoding="utf-8").rstrip() if s.exists() else "(no summary)")
        parts.append("")
    if failures:
        parts.append("failures:")
        parts += [f"  {f}" for f in failures]
    ctx.out_dir.mkdir(parents=True, exist_ok=True)
    write_text_atomic(ctx.out_dir / "summary.txt", "\n".join(parts) + "\n")
