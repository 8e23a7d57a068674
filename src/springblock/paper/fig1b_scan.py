"""Figure 1b decided: which relative damping reproduces all three of its claims, with and without
the pull of moving neighbours on stuck blocks (``neighbour_pull``, docs/model.md section 4).

fig1b-scan
    smooth, P = 0.1 MPa, v = 0.1 cm/s (as fig1b), relative damping gamma/omega over
    :data:`RATIOS` at N = 20 and N = 80, each with the pull off and on. A value r reproduces the
    figure when, at N = 20, r and r / 10 (the paper's pair, 1e-3 and 1e-4, is a factor 10 apart)
    have the same static peak (a difference below 1 %, or within the error bars), the larger
    damping r has much larger collective slips (the late-kinetic sd of mu(t) and the largest
    fraction of contact blocks slipping at once both significantly larger, and that fraction
    above :data:`COLLECTIVE`), and N = 80 reduces them at r (both significantly smaller).
"""

from __future__ import annotations

import csv
import io

from springblock.io import write_text_atomic
from springblock.observe.friction_curve import late_kinetic
from springblock.paper.fig1 import fig1_params
from springblock.paper.plots import damping_scan_curves
from springblock.paper.registry import FigureOutput, register
from springblock.paper.report import save_figure_data, write_summary
from springblock.paper.verdicts import Check, compare, fmt
from springblock.studies.realisation import require_series
from springblock.studies.tasks import RunSpec

# gamma/omega of the scan at the sizes 'report' and 'full': each value of 0.1 and above has its
# tenth in the scan, and so has the paper's 1e-3.
RATIOS = (1e-4, 1e-3, 0.01, 0.02, 0.03, 0.05, 0.07, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0)
# The largest fraction of contact blocks slipping at once, late in the kinetic phase, above which
# the slips count as collective (the paper's "collective slips of the whole surface").
COLLECTIVE = 0.15
# A difference of (mu_s)_M below this (relative) counts as "the same static peak".
SAME_PEAK = 0.01


def _case(r: float, N: int, pull: bool) -> str:
    return f"gamma/omega={r:g}, N={N}" + (", pull" if pull else "")


@register("fig1b-scan", "relative damping scanned: the value that reproduces every claim of figure 1b")
def fig1b_scan(ctx):
    """The scan (module docstring): its figure, the per-run data, the table and the verdicts."""
    name = "fig1b-scan"
    ratios = ctx.pick(tiny=(0.03, 0.3), quick=(0.03, 0.3), report=RATIOS, full=RATIOS)
    n = ctx.pick(tiny=10, quick=20, report=20, full=20)
    n_big = ctx.pick(tiny=14, quick=40, report=80, full=80)
    R = ctx.R(tiny=2, quick=2, report=4, full=10)
    kin = ctx.pick(tiny=2e-5, quick=2e-4, report=4e-4, full=4e-4)

    def spec(r, N, pull):
        p = fig1_params(N, kin, damping_mode="relative").with_damping_ratio(r)
        return RunSpec(p.replace(neighbour_pull=pull), "smooth")

    cases = [
        (_case(r, N, pull), spec(r, N, pull)) for pull in (False, True) for N in (n, n_big) for r in ratios
    ]
    ens = ctx.ensembles(cases, R, name)
    late = {c: e.late_kinetic() for c, e in ens.items()}
    d = ctx.fig_dir(name)
    files = save_figure_data(ctx, name, ens)
    files.append(write_text_atomic(d / f"{name}_late.csv", _late_csv(ens)))
    curves = [
        (
            f"N = {N}" + (", pull" if pull else ""),
            [ens[_case(r, N, pull)].mu_s for r in ratios],
            *zip(*(late[_case(r, N, pull)] for r in ratios)),
        )
        for pull in (False, True)
        for N in (n, n_big)
    ]
    files.append(
        damping_scan_curves(
            ratios,
            curves,
            d / f"{name}.png",
            f"Relative damping, without and with the pull of moving neighbours ('pull'), {R} realisations",
        )
    )
    table, checks = [], []
    for pull in (False, True):
        rows, winners = _decide(ens, late, ratios, n, n_big, pull)
        table += rows
        word = "with" if pull else "without"
        checks.append(
            Check(
                f"Fig 1b decided ({word} the pull of moving neighbours): the relative damping at which "
                "the same static peak, larger collective slips at the larger damping and fewer at "
                f"N = {n_big} all hold",
                f"values that reproduce all three: {', '.join(f'{r:g}' for r in winners) or 'none'}",
                ("yes: gamma/omega = " + ", ".join(f"{r:g}" for r in winners))
                if winners
                else "no: no scanned value reproduces all three",
            )
        )
    setup = [
        f"smooth, P = 0.1 MPa, v = 0.1 cm/s, relative damping gamma/omega in {list(ratios)} at N = {n} "
        f"and {n_big}, each without and with neighbour_pull; kinetic phase {kin * 1e3:g} ms; "
        f"{R} realisations",
        f"a value r reproduces figure 1b when r and r/10 have the same static peak (below {SAME_PEAK:.0%} or "
        f"within 2 sigma), r has significantly larger late sd of mu(t) and largest slipping fraction than "
        f"r/10, that fraction is above {COLLECTIVE:g} at r, and N = {n_big} has both significantly smaller",
    ]
    files.append(write_summary(ctx, name, "relative damping decided", setup, table, checks, []))
    return FigureOutput(name, files, checks=checks)


def _decide(ens, late, ratios, n, n_big, pull):
    """The table rows of one setting of the pull, and the values that reproduce all three claims."""
    word = "with" if pull else "without"
    rows = [f"{word} the pull of moving neighbours (late kinetic phase; N = {n} unless stated):"]
    winners = []
    for r in ratios:
        e, (sd, mx) = ens[_case(r, n, pull)], late[_case(r, n, pull)]
        sd_b, mx_b = late[_case(r, n_big, pull)]
        rows.append(
            f"  gamma/omega={r:<7g} (mu_s)_M {fmt(e.mu_s, 4)}, (mu_d)_M {fmt(e.mu_d, 4)}, sd of mu(t) "
            f"{fmt(sd, 4)}, largest fraction slipping {fmt(mx)}; N={n_big}: sd {fmt(sd_b, 4)}, "
            f"fraction {fmt(mx_b)}"
        )
        low = r / 10
        if not any(abs(x - low) <= 1e-12 * r for x in ratios):
            continue
        lo = ens[_case(low, n, pull)]
        sd_lo, mx_lo = late[_case(low, n, pull)]
        rel = abs(e.mu_s.mean - lo.mu_s.mean) / lo.mu_s.mean
        same_peak = rel < SAME_PEAK or compare(e.mu_s, lo.mu_s) == 0
        slips = compare(sd, sd_lo) == 1 and compare(mx, mx_lo) == 1 and mx.mean > COLLECTIVE
        fewer = compare(sd_b, sd) == -1 and compare(mx_b, mx) == -1
        rows.append(
            f"    against {low:g}: same static peak {'yes' if same_peak else 'no'} ({rel:.2%}); larger "
            f"collective slips {'yes' if slips else 'no'}; fewer at N={n_big} {'yes' if fewer else 'no'}"
        )
        if same_peak and slips and fewer:
            winners.append(r)
    return rows, winners


def _late_csv(ens) -> str:
    """One row per run: case, seed, the coefficients and the late-kinetic measures (the second
    half of the kinetic phase, as ``EnsembleResult.late_kinetic``), for docs/data/."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["case", "seed", "mu_s", "mu_d", "late_sd_mu", "late_max_slipping"])
    for case, e in ens.items():
        dt = e.sample_interval
        for seed, r in zip(e.seeds, e.realisations):
            if r.t_full is not None:
                require_series(r, "the late kinetic statistics")
            lk = None if r.t_full is None or len(r.mu) == 0 else late_kinetic(r.mu, r.slip, r.t_full, dt, 0.5)
            values = [r.mu_s, r.mu_d, *(lk if lk is not None else (None, None))]
            w.writerow([case, seed, *("" if v is None else repr(float(v)) for v in values)])
    return buf.getvalue()
