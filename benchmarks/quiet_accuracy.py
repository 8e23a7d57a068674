"""Paired accuracy and speed of quiet stepping against the fine dense stepping.

For every pattern kind of the paper (grooves both ways, cavities, pillars, a tread, rectangular
pillars) at mesh size N (paper defaults otherwise: full detachment + 0.4 ms), each seed of
``realisation_seeds(0, seeds)`` is run with the fine step everywhere (``quiet_step = 1``) and with
each quiet mode asked for (``--modes 4:1e-3,8:1``: quiet_step:quiet_settle). Printed per pattern
and mode: the fine ensemble's mean +- standard error of (mu_s)_M and (mu_d)_M; the mean +-
standard error of the per-seed differences quiet - fine, and that mean in units of the ensemble's
standard error (the accuracy contract of docs/performance.md asks for less than 0.1 in both); how
many runs have the same full-detachment step; the share of the steps covered by coarse steps;
the mean wall time per run of each.

A mode ``perturb:EPS`` is the fine step with the slider velocity multiplied by 1 + EPS (e.g.
``perturb:1e-12``): the same model, its trajectory nudged once. Its differences from the fine run
are the chaos floor, what any change of the integration does to the coefficients by decorrelating
the kinetic phase alone, whatever its own error. The per-run rows are written as CSV (``--csv FILE``) so that
the table in docs/performance.md can be rebuilt from committed data. Each row is appended as its
run finishes, and the runs already in the file are not run again: a study stopped part way
(N = 120 takes hours on two cores) goes on where it stopped with the same command.

    .venv/bin/python benchmarks/quiet_accuracy.py [--n 40] [--seeds 10] [--modes 4:1e-3,8:1]
        [--workers 2] [--patterns NAME,...] [--csv docs/data/quiet_accuracy_N40.csv] [--quick]
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import time

import _common as C

# The pattern kinds of the paper, at sizes that fit the meshes of the study (40 and 120).
PATTERNS = {
    "transversal_grooves": "transversal_grooves:n=4",
    "longitudinal_grooves": "longitudinal_grooves:n=4",
    "square_cavities": "square_cavities:n=10",
    "square_pillars": "square_pillars:n=10",
    "tread": "s6_10_4",
    "rectangular_pillars": "rectangular_pillars:8,2,4,4",
}


def default_velocity() -> float:
    """The default slider velocity [m/s], against which a perturbed run is recognised."""
    import springblock as sb

    return sb.Parameters().slider_velocity


def mode_tag(params) -> str:
    """The mode of a run: ``q:settle``, or ``perturb:EPS`` for a perturbed fine run."""
    v0 = default_velocity()
    if params.slider_velocity != v0:
        return f"perturb:{params.slider_velocity / v0 - 1:.0e}"
    return f"{params.quiet_step}:{params.quiet_settle:g}"


def mode_params(p, mode: str):
    """The parameters ``p`` under ``mode`` (``q:settle`` or ``perturb:EPS``)."""
    kind, value = mode.split(":")
    if kind == "perturb":
        return p.replace(slider_velocity=default_velocity() * (1 + float(value)))
    return p.replace(quiet_step=int(kind), quiet_settle=float(value))


def _task(spec):
    from springblock.studies.tasks import execute

    res = execute(spec)
    st = res.stats
    return {
        "surface": spec.label,
        "mode": mode_tag(spec.params),
        "seed": spec.params.seed,
        "mu_s": res.mu_s,
        "mu_d": res.mu_d,
        "full_step": st["full_detachment_step"],
        "quiet_share": st["steps_quiet"] / max(st["steps"], 1),
        "wall": st["wall_time"],
    }


def read_rows(path):
    """The per-run rows already in the CSV ``path`` (none if it does not exist), by
    (surface, mode, seed), with their numbers as numbers."""
    if not path or not os.path.exists(path):
        return {}
    rows = {}
    with open(path, newline="") as fh:
        for r in csv.DictReader(fh):
            r["seed"] = int(r["seed"])
            r["full_step"] = int(r["full_step"]) if r["full_step"] not in ("", "None") else None
            for k in ("mu_s", "mu_d", "quiet_share", "wall"):
                r[k] = float(r[k])
            rows[(r["surface"], r["mode"], r["seed"])] = r
    return rows


def mean_se(xs):
    n = len(xs)
    m = sum(xs) / n
    if n < 2:
        return m, float("nan")
    return m, math.sqrt(sum((x - m) ** 2 for x in xs) / (n - 1) / n)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=40)
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument(
        "--modes", default="4:1e-3,8:1", help="quiet_step:quiet_settle pairs to compare with the fine step"
    )
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--patterns", default=",".join(PATTERNS), help="names of PATTERNS, or surface specs")
    ap.add_argument("--csv", default=None, help="write the per-run rows here")
    ap.add_argument("--quick", action="store_true", help="3 seeds, 0.1 ms of kinetic phase")
    a = ap.parse_args(argv)
    nseeds = 3 if a.quick else a.seeds
    modes = a.modes.split(",")

    import springblock as sb
    from springblock.studies.executors import LocalExecutor

    fine_tag = f"1:{sb.Parameters().quiet_settle:g}"

    from springblock.studies.tasks import RunSpec, realisation_seeds

    p = sb.Parameters(nx=a.n, ny=a.n)
    if a.quick:
        p = p.replace(kinetic_duration=1e-4)
    seeds = realisation_seeds(0, nseeds)
    names = a.patterns.split(",")
    specs = [
        RunSpec(mode_params(p, m).replace(seed=s), PATTERNS.get(name, name), label=name)
        for name in names
        for s in seeds
        for m in [f"1:{p.quiet_settle:g}", *modes]
    ]
    tags = [mode_tag(mode_params(p, m)) for m in modes]
    fields = ["surface", "mode", "seed", "mu_s", "mu_d", "full_step", "quiet_share", "wall"]
    done = read_rows(a.csv) if a.csv else {}
    key = lambda sp: (sp.label, mode_tag(sp.params), sp.params.seed)
    todo = [sp for sp in specs if key(sp) not in done]
    if done:
        print(f"{len(specs) - len(todo)} of {len(specs)} runs found in {a.csv}; {len(todo)} to run")
    wall = 0.0
    if todo:
        if a.csv and not os.path.exists(a.csv):
            with open(a.csv, "w", newline="") as fh:
                csv.DictWriter(fh, fieldnames=fields).writeheader()
        t0 = time.perf_counter()
        ex = LocalExecutor(a.workers)
        try:
            for _, r in ex.imap(_task, todo):
                if isinstance(r, BaseException):
                    raise r
                done[(r["surface"], r["mode"], r["seed"])] = r
                if a.csv:  # one line per finished run, flushed: nothing computed is lost
                    with open(a.csv, "a", newline="") as fh:
                        csv.DictWriter(fh, fieldnames=fields).writerow(r)
        finally:
            ex.close()
        wall = time.perf_counter() - t0
    by = done
    print(
        f"N={a.n}, {nseeds} seeds, full detachment + {p.kinetic_duration * 1e3:g} ms; "
        f"{len(specs)} runs ({len(todo)} run now, in {wall:.0f} s on {a.workers} workers); load {C.load()}"
    )
    print(
        f"{'surface':22s} {'mode':>6s}  {'fine (mu_s)_M':>17s}  {'d mu_s (se)':>18s} {'/se':>6s}  "
        f"{'fine (mu_d)_M':>17s}  {'d mu_d (se)':>18s} {'/se':>6s}  {'same full':>9s} "
        f"{'quiet':>5s} {'wall fine':>9s} {'wall q':>7s}"
    )
    for name in names:
        fine = [by[(name, fine_tag, s)] for s in seeds]
        ms, es = mean_se([r["mu_s"] for r in fine])
        md, ed = mean_se([r["mu_d"] for r in fine])
        wf = sum(r["wall"] for r in fine) / nseeds
        for tag in tags:
            co = [by[(name, tag, s)] for s in seeds]
            ds, dse = mean_se([c["mu_s"] - f["mu_s"] for c, f in zip(co, fine)])
            dd, dde = mean_se([c["mu_d"] - f["mu_d"] for c, f in zip(co, fine)])
            same = sum(c["full_step"] == f["full_step"] for c, f in zip(co, fine))
            share = sum(c["quiet_share"] for c in co) / nseeds
            wq = sum(c["wall"] for c in co) / nseeds
            print(
                f"{name:22s} {tag:>6s}  {ms:.5f} +- {es:.5f}  {ds:+.6f} +- {dse:.6f} {ds / es:+6.3f}  "
                f"{md:.5f} +- {ed:.5f}  {dd:+.6f} +- {dde:.6f} {dd / ed:+6.3f}  {same:4d}/{nseeds:<4d} "
                f"{share:5.2f} {wf:8.2f}s {wq:6.2f}s"
            )


if __name__ == "__main__":
    main()
