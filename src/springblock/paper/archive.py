"""The ``archive`` target: every finished run under OUT as one compact run archive, to commit, so
that a long study resumes in another session or on another machine
(:mod:`springblock.studies.archive`).

archive
    ``OUT/archive/runs.csv``: one row per run of the run cache ``OUT/ensembles/runs/`` (every
    realisation any recipe finished there) and per run of the context's own archive
    (``--resume-from``, so that an archive grows with each session), their coefficients and
    kinetic statistics without series; ``summary.txt`` says how many came from each. It runs
    nothing. Resume with ``springblock paper TARGET --resume-from OUT/archive/runs.csv``.
"""

from __future__ import annotations

from springblock.io import write_text_atomic
from springblock.paper.context import Context
from springblock.paper.registry import FigureOutput, register
from springblock.studies.archive import write_archive
from springblock.studies.ensemble_io import load_ensemble


@register("archive", "every finished run under OUT as one compact run archive (runs.csv)", kind="analysis")
def archive(ctx: Context) -> FigureOutput:
    """The run archive of ``ctx.out_dir``'s run cache and of ``ctx.archive``."""
    runs = {}
    unreadable = 0
    folder = ctx.ensemble_dir / "runs"
    for path in sorted(folder.glob("*.nc")):
        try:
            e = load_ensemble(path)
        except Exception:  # a truncated file (a run killed while writing) is left out, as the cache does
            unreadable += 1
            continue
        for r in e.realisations:
            runs[r.run_key] = r
    from_cache = len(runs)
    kept = 0
    if ctx.archive is not None:
        for key, r in ctx.archive.runs().items():
            if key not in runs:
                runs[key] = r
                kept += 1
    d = ctx.fig_dir("archive")
    files = [write_archive(runs.values(), d / "runs.csv")]
    skipped = f" ({unreadable} unreadable file(s) left out)" if unreadable else ""
    lines = [
        f"run archive: {len(runs)} runs in {d / 'runs.csv'}",
        f"  {from_cache} from the run cache {folder}{skipped}",
    ]
    if ctx.archive is not None:
        lines.append(f"  {kept} from --resume-from ({', '.join(str(p) for p in ctx.archive.paths)})")
    lines += ["", f"resume with: springblock paper TARGET --out DIR --resume-from {d / 'runs.csv'}"]
    files.append(write_text_atomic(d / "summary.txt", "\n".join(lines) + "\n"))
    return FigureOutput("archive", files)
