"""Figures 1a, 1aa and 1b of the paper: the smooth surface.

fig1a
    mu(t) and the percentage of moving blocks, N = 20, P = 0.1 MPa, v = 0.1 cm/s, absolute
    damping gamma/omega = 0.1 (a) and 0.5 (b).
fig1aa
    (mu_s)_M against N, for several pressures at v = 0.05 cm/s (a) and several velocities at
    P = 0.05 MPa (b); the default curve (black) is in both panels.
fig1b
    as fig1a with relative (viscoelastic) damping gamma/omega = 1e-3 (a) and 1e-4 (b), and
    N = 80 at 1e-3 (c).
"""

from __future__ import annotations

import math

from springblock.model.params import Parameters
from springblock.observe.friction_curve import static_rise_linearity
from springblock.paper.plots import damping_scan_figure, time_series_figure, versus_n_figure
from springblock.paper.registry import FigureOutput, register
from springblock.paper.report import save_figure_data, write_summary
from springblock.paper.verdicts import Check, compare, fmt, verdict_from
from springblock.studies.ensemble import EnsembleResult
from springblock.studies.realisation import require_series
from springblock.studies.stats import Stat, log_slope
from springblock.studies.tasks import RunSpec

P_FIG1 = 0.1e6  # Pa
V_FIG1 = 1e-3  # m/s (0.1 cm/s)


def fig1_params(n: int, kinetic: float, **kw) -> Parameters:
    """The parameters of figures 1a and 1b: an n x n smooth mesh, P = 0.1 MPa, v = 0.1 cm/s."""
    return Parameters(nx=n, ny=n, pressure=P_FIG1, slider_velocity=V_FIG1, kinetic_duration=kinetic, **kw)


def _linearity(e: EnsembleResult) -> Stat:
    """R^2 of a straight-line fit of mu(t) over [0, 0.9 t_peak], over the realisations."""
    dt = e.sample_interval
    for r in e.realisations:
        require_series(r, "the linearity of the static rise")
    vals = [None if r.t_peak is None else static_rise_linearity(r.mu, dt, r.t_peak) for r in e.realisations]
    return Stat.of(vals, e.seeds)


def _shape_checks(ens, label: str) -> Check:
    lin = [_linearity(e) for e in ens.values()]
    drops = [
        (e.mu_s.mean - e.mu_d.mean) / e.mu_s.mean if e.mu_s.n and e.mu_d.n else math.nan for e in ens.values()
    ]
    rel_osc = [e.stat("kinetic_sd").mean / e.mu_d.mean if e.mu_d.n else math.nan for e in ens.values()]
    ok = (
        all(s.n and s.mean > 0.99 for s in lin)
        and all(d > 0.05 for d in drops)
        and all(o < 0.1 for o in rel_osc)
    )
    nums = "; ".join(
        f"{c}: R^2 of a linear fit up to 0.9 t_peak = {fmt(s, 5)}, drop (mu_s - mu_d)/mu_s = "
        f"{d:.2f}, kinetic sd of mu(t) / (mu_d)_M = {o:.3f}"
        for c, s, d, o in zip(ens, lin, drops, rel_osc)
    )
    return Check(
        f"{label}: linear static rise, rupture, kinetic phase with small stick-slip",
        nums,
        "yes" if ok else "no (see numbers: criteria R^2 > 0.99, drop > 5%, kinetic sd < 10% of mu_d)",
    )


# ----------------------------------------------------------------------------------------------


@register(
    "fig1a", "friction and moving blocks in time, smooth N=20, absolute damping gamma/omega 0.1 and 0.5"
)
def fig1a(ctx):
    """Figure 1a: mu(t) and moving blocks, smooth, absolute damping 0.1 and 0.5."""
    name = "fig1a"
    n = ctx.pick(tiny=10, quick=20, report=20, full=20)
    R = ctx.R(tiny=2, quick=3, report=10, full=20)
    kin = ctx.pick(tiny=2e-5, quick=4e-4, report=4e-4, full=4e-4)
    ratios = (0.1, 0.5)
    cases = [
        (f"gamma/omega={r:g}", RunSpec(fig1_params(n, kin).with_damping_ratio(r), "smooth")) for r in ratios
    ]
    ens = ctx.ensembles(cases, R, name)
    d = ctx.fig_dir(name)
    files = save_figure_data(ctx, name, ens)
    files.append(
        time_series_figure(
            list(ens.values()),
            [f"({'ab'[k]}) $\\gamma/\\omega$ = {r:g}" for k, r in enumerate(ratios)],
            d / f"{name}.png",
            suptitle=f"Fig. 1a: smooth surface, N = {n}, P = 0.1 MPa, v = 0.1 cm/s (realisation 1 of {R})",
        )
    )
    e1, e5 = ens["gamma/omega=0.1"], ens["gamma/omega=0.5"]
    osc1, osc5 = e1.stat("kinetic_sd"), e5.stat("kinetic_sd")
    (late1, lmx1), (late5, lmx5) = e1.late_kinetic(), e5.late_kinetic()
    checks = [
        _shape_checks(ens, "Fig 1a"),
        Check(
            "Fig 1a: larger damping raises (mu_d)_M",
            f"(mu_d)_M = {fmt(e1.mu_d, 4)} at gamma/omega 0.1, {fmt(e5.mu_d, 4)} at 0.5",
            verdict_from([compare(e5.mu_d, e1.mu_d)]),
        ),
        Check(
            "Fig 1a: larger damping reduces the stick-slip oscillations",
            f"sd of mu(t) over the kinetic phase = {fmt(osc1, 4)} at 0.1, {fmt(osc5, 4)} at 0.5; over its "
            f"second half (without the recovery after the rupture) {fmt(late1, 4)} vs {fmt(late5, 4)}; "
            f"largest fraction slipping at once in the second half {fmt(lmx1)} vs {fmt(lmx5)}",
            verdict_from([compare(osc1, osc5), compare(late1, late5)]),
        ),
    ]
    table = _table(ens)
    setup = [
        f"smooth {n} x {n}, P = 0.1 MPa, v = 0.1 cm/s, absolute damping gamma/omega = 0.1 and 0.5, "
        f"other parameters default; kinetic phase {kin * 1e3:g} ms; {R} realisations"
    ]
    files.append(write_summary(ctx, name, "mu(t) and moving blocks, absolute damping", setup, table, checks))
    return FigureOutput(name, files, checks=checks)


def _table(ens) -> list[str]:
    out = []
    for case, e in ens.items():
        out.append(
            f"{case:<28s} (mu_s)_M = {fmt(e.mu_s, 4)}  (mu_d)_M = {fmt(e.mu_d, 4)}  "
            f"kinetic sd of mu = {fmt(e.stat('kinetic_sd'), 4)}  max fraction slipping = "
            f"{fmt(e.stat('kinetic_slip_max'), 3)}  [n={e.mu_s.n}/{e.R}]"
        )
        for seed, why in e.mu_s.excluded + e.mu_d.excluded:
            out.append(f"    excluded seed {seed}: {why}")
    return out


# ----------------------------------------------------------------------------------------------

PRESSURES = (0.025e6, 0.05e6, 0.1e6)  # Pa
VELOCITIES = (2.5e-4, 5e-4, 1e-3)  # m/s
P_DEFAULT, V_DEFAULT = 0.05e6, 5e-4


def _curve_cases(Ns, kin):
    """(curve label, N, case name, spec) for every point of fig1aa."""
    out = []
    for N in Ns:
        for P in PRESSURES:
            label = "default" if P == P_DEFAULT else f"P = {P / 1e6:g} MPa"
            out.append(
                (
                    label,
                    N,
                    f"{label}, N={N}",
                    Parameters(nx=N, ny=N, pressure=P, slider_velocity=V_DEFAULT, kinetic_duration=kin),
                )
            )
        for v in VELOCITIES:
            if v == V_DEFAULT:
                continue
            label = f"v = {v * 100:g} cm/s"
            out.append(
                (
                    label,
                    N,
                    f"{label}, N={N}",
                    Parameters(nx=N, ny=N, pressure=P_DEFAULT, slider_velocity=v, kinetic_duration=kin),
                )
            )
    return out


@register("fig1aa", "static coefficient against N for several pressures and velocities")
def fig1aa(ctx):
    """Figure 1aa: (mu_s)_M against N for several pressures and velocities."""
    name = "fig1aa"
    Ns = ctx.pick(
        tiny=[6, 10],
        quick=[10, 20, 30],
        report=[10, 20, 40, 60, 80, 120],
        full=[10, 20, 40, 60, 80, 100, 120, 160],
    )
    R = ctx.R(tiny=2, quick=2, report=4, full=10)
    kin = 2e-5  # only (mu_s)_M is needed: stop shortly after full detachment
    pts = _curve_cases(Ns, kin)
    ens = ctx.ensembles([(case, RunSpec(p, "smooth")) for _, _, case, p in pts], R, name)
    curves: dict[str, list[tuple[int, Stat]]] = {}
    for label, N, case, _ in pts:
        curves.setdefault(label, []).append((N, ens[case].mu_s))
    d = ctx.fig_dir(name)
    files = save_figure_data(ctx, name, ens, extra={"curve": [c[0] for c in pts], "N": [c[1] for c in pts]})
    files.append(versus_n_figure(curves, d / f"{name}.png", R=R))

    default = dict(curves["default"])
    n0, n1 = min(Ns), max(Ns)
    b, sb = log_slope(curves["default"])
    slopes = {label: log_slope(pts) for label, pts in curves.items()}
    neg = [(-1 if sl < -2 * se else (1 if sl > 2 * se else 0)) for sl, se in slopes.values()]
    checks = [
        Check(
            "Fig 1aa: (mu_s)_M decreases with N",
            "default curve: "
            + ", ".join(f"N={N}: {fmt(s, 4)}" for N, s in curves["default"])
            + f"; weighted fit of (mu_s)_M against ln N: slope {b:+.4f} ± {sb:.4f} (default), "
            + ", ".join(
                f"{lab}: {sl:+.4f} ± {se:.4f}" for lab, (sl, se) in slopes.items() if lab != "default"
            )
            + f"; N={n0} -> N={n1}: {fmt(default[n0], 4)} -> {fmt(default[n1], 4)}",
            verdict_from(neg, -1),
        )
    ]
    big = [N for N in Ns if N >= 80]
    if len(big) >= 2:
        a, b = default[big[0]], default[big[-1]]
        rel = abs(a.mean - b.mean) / b.mean
        settled = compare(a, b) == 0 or rel < 0.01
        small = [N for N in Ns if N < big[0]]
        drop_small = (default[min(small)].mean - default[max(small)].mean) if small else math.nan
        checks.append(
            Check(
                "Fig 1aa: (mu_s)_M settles for N >~ 100",
                f"N={big[0]}: {fmt(a, 4)}, N={big[-1]}: {fmt(b, 4)} (relative change {rel:.2%}); "
                f"change from N={min(small) if small else '-'} to N={max(small) if small else '-'}: "
                f"{drop_small:+.4f}",
                "yes" if settled else "no",
            )
        )
    else:
        checks.append(
            Check(
                "Fig 1aa: (mu_s)_M settles for N >~ 100",
                f"largest N here is {n1}",
                "not tested at this size (needs two sizes >= 80)",
            )
        )
    devs = []
    worst = (0.0, "", 0)
    for label, pts_ in curves.items():
        if label == "default":
            continue
        for N, s in pts_:
            if N < 20 and len(Ns) > 2:
                continue
            dv = s.mean / default[N].mean - 1
            devs.append(dv)
            if abs(dv) > abs(worst[0]):
                worst = (dv, label, N)
    maxdev = max((abs(x) for x in devs), default=math.nan)
    checks.append(
        Check(
            "Fig 1aa: P and v change (mu_s)_M by a few percent only",
            f"largest relative deviation from the default curve (N >= 20): {worst[0]:+.2%} "
            f"({worst[1]}, N={worst[2]}); P in {[p / 1e6 for p in PRESSURES]} MPa, "
            f"v in {[v * 100 for v in VELOCITIES]} cm/s",
            "yes" if maxdev < 0.05 else "no (some deviation exceeds 5%)",
        )
    )
    table = []
    for label, pts_ in curves.items():
        table.append(f"{label:<16s} " + "  ".join(f"N={N}: {fmt(s, 4)}" for N, s in pts_))
    for case, e in ens.items():
        for seed, why in e.mu_s.excluded:
            table.append(f"    {case}: excluded seed {seed}: {why}")
    setup = [
        f"smooth N x N, N in {Ns}; P in {[p / 1e6 for p in PRESSURES]} MPa at v = 0.05 cm/s (a), v in "
        f"{[v * 100 for v in VELOCITIES]} cm/s at P = 0.05 MPa (b); other parameters default",
        f"{R} realisations per point; runs end {kin * 1e3:g} ms after full detachment "
        "(only (mu_s)_M is used)",
    ]
    notes = []
    pairs = (("P = 0.025 MPa", "v = 0.1 cm/s"), ("P = 0.1 MPa", "v = 0.025 cm/s"))
    if all(a in curves and b in curves for a, b in pairs):
        dev = max(abs(sa.mean - sb.mean) for a, b in pairs for (_, sa), (_, sb) in zip(curves[a], curves[b]))
        notes.append(
            f"halving P and doubling v give the same (mu_s)_M to within {dev:.1e} (same seeds): in this "
            "model the load and the slider speed enter only through v / P, up to the small geometric "
            "nonlinearity, because every force scales with P and the loading time with P / v"
        )
    files.append(
        write_summary(ctx, name, "(mu_s)_M against N for several P and v", setup, table, checks, notes)
    )
    return FigureOutput(name, files, checks=checks)


# ----------------------------------------------------------------------------------------------


@register(
    "fig1b", "friction in time with relative (viscoelastic) damping gamma/omega 1e-3 and 1e-4, and N=80"
)
def fig1b(ctx):
    """Figure 1b: mu(t) with relative damping 1e-3 and 1e-4, and N = 80; a scan of the damping."""
    name = "fig1b"
    n = ctx.pick(tiny=10, quick=20, report=20, full=20)
    n_big = ctx.pick(tiny=14, quick=40, report=80, full=80)
    R = ctx.R(tiny=2, quick=2, report=4, full=10)
    kin = ctx.pick(tiny=2e-5, quick=4e-4, report=4e-4, full=4e-4)

    def spec(N, r):
        return RunSpec(fig1_params(N, kin, damping_mode="relative").with_damping_ratio(r), "smooth")

    cases = [
        (_case(1e-3, n), spec(n, 1e-3)),
        (_case(1e-4, n), spec(n, 1e-4)),
        (_case(1e-3, n_big), spec(n_big, 1e-3)),
    ]
    # Beyond the paper: the same runs over a range of relative damping, to find where this model
    # shows the collective slips the paper reports at 1e-3 (and the strongest case at N = n_big).
    scan = [(_case(r, n), spec(n, r)) for r in SCAN if r not in (1e-3, 1e-4)]
    strong = [(_case(STRONG, n_big), spec(n_big, STRONG))]
    all_ens = ctx.ensembles(cases + scan + strong, R, name)
    ens = {c: all_ens[c] for c, _ in cases}
    d = ctx.fig_dir(name)
    files = save_figure_data(ctx, name, all_ens)
    labels = [
        f"(a) relative, $\\gamma/\\omega$ = $10^{{-3}}$, N = {n}",
        f"(b) relative, $\\gamma/\\omega$ = $10^{{-4}}$, N = {n}",
        f"(c) relative, $\\gamma/\\omega$ = $10^{{-3}}$, N = {n_big}",
    ]
    files.append(
        time_series_figure(
            list(ens.values()),
            labels,
            d / f"{name}.png",
            suptitle=f"Fig. 1b: relative damping, P = 0.1 MPa, v = 0.1 cm/s (realisation 1 of {R})",
        )
    )
    a, b, c = ens.values()
    # the second half of the kinetic phase: the sliding regime, without the recovery after the rupture
    (sd_a, mx_a), (sd_b, mx_b), (sd_c, mx_c) = (e.late_kinetic() for e in (a, b, c))
    rel = abs(a.mu_s.mean - b.mu_s.mean) / b.mu_s.mean
    checks = [
        Check(
            "Fig 1b: the static peak is the same for gamma/omega 1e-3 and 1e-4",
            f"(mu_s)_M = {fmt(a.mu_s, 4)} (1e-3) vs {fmt(b.mu_s, 4)} (1e-4), relative difference {rel:.2%}",
            "yes" if compare(a.mu_s, b.mu_s) == 0 or rel < 0.01 else "no",
        ),
        Check(
            "Fig 1b: very different kinetic phase; the larger damping gives larger collective slips",
            f"second half of the kinetic phase: sd of mu(t) {fmt(sd_a, 4)} (1e-3) vs {fmt(sd_b, 4)} (1e-4); "
            f"largest fraction slipping at once {fmt(mx_a)} vs {fmt(mx_b)}; (mu_d)_M {fmt(a.mu_d, 4)} vs "
            f"{fmt(b.mu_d, 4)}",
            verdict_from([compare(sd_a, sd_b), compare(mx_a, mx_b)]),
        ),
        Check(
            f"Fig 1b: N = {n_big} reduces the collective slips (gamma/omega 1e-3)",
            f"second half of the kinetic phase: sd of mu(t) {fmt(sd_a, 4)} (N={n}) vs {fmt(sd_c, 4)} "
            f"(N={n_big}); largest fraction slipping at once {fmt(mx_a)} vs {fmt(mx_c)}",
            verdict_from([compare(sd_a, sd_c), compare(mx_a, mx_c)]),
        ),
    ]
    scan_files, scan_table, scan_notes = _damping_scan(ctx, name, all_ens, n, n_big, R)
    files += scan_files
    setup = [
        f"smooth, P = 0.1 MPa, v = 0.1 cm/s, relative damping gamma/omega = 1e-3 and 1e-4 at N = {n}, "
        f"1e-3 at N = {n_big}" + ("" if n_big == 80 else f" (the paper: N = 80; size '{ctx.size}')"),
        f"kinetic phase {kin * 1e3:g} ms; {R} realisations",
        f"beyond the paper: relative gamma/omega in {list(SCAN)} at N = {n}, and {STRONG:g} at N = {n_big} "
        f"({name}_scan.png, {name}_strong.png)",
    ]
    files.append(
        write_summary(
            ctx, name, "relative damping", setup, _table(ens) + [""] + scan_table, checks, scan_notes
        )
    )
    return FigureOutput(name, files, checks=checks)


# Relative damping scanned in fig1b (gamma/omega), and the value shown at both mesh sizes.
SCAN = (1e-4, 1e-3, 1e-2, 0.1, 0.3, 1.0, 3.0)
STRONG = 1.0


def _case(ratio: float, N: int) -> str:
    return f"gamma/omega={ratio:g}, N={N}"


def _damping_scan(ctx, name, ens, n, n_big, R):
    """The scan's figures, table and notes: where, in gamma/omega, collective slips appear."""

    def case(r, N):
        return ens[_case(r, N)]

    scan = [case(r, n) for r in SCAN]
    late = [e.late_kinetic() for e in scan]
    d = ctx.fig_dir(name)
    files = [
        damping_scan_figure(
            SCAN,
            [sd for sd, _ in late],
            [mx for _, mx in late],
            d / f"{name}_scan.png",
            f"Relative damping in this model, N = {n}, {R} realisations (mean ± s.e.)",
        ),
        time_series_figure(
            [case(STRONG, n), case(STRONG, n_big)],
            [
                f"relative, $\\gamma/\\omega$ = {STRONG:g}, N = {n}",
                f"relative, $\\gamma/\\omega$ = {STRONG:g}, N = {n_big}",
            ],
            d / f"{name}_strong.png",
            suptitle=f"Relative damping {STRONG:g} (beyond the paper's values), P = 0.1 MPa, "
            f"v = 0.1 cm/s (realisation 1 of {R})",
        ),
    ]
    table = ["relative damping scan (second half of the kinetic phase):"]
    for r, e, (sd, mx) in zip(SCAN, scan, late):
        table.append(
            f"  gamma/omega={r:<7g} N={n}: sd of mu(t) {fmt(sd, 4)}, largest fraction slipping {fmt(mx)}, "
            f"(mu_s)_M {fmt(e.mu_s, 4)}, (mu_d)_M {fmt(e.mu_d, 4)}"
        )
    sd_b, mx_b = case(STRONG, n_big).late_kinetic()
    table.append(
        f"  gamma/omega={STRONG:<7g} N={n_big}: sd of mu(t) {fmt(sd_b, 4)}, largest fraction slipping "
        f"{fmt(mx_b)}, (mu_s)_M {fmt(case(STRONG, n_big).mu_s, 4)}"
    )
    big = [r for r, (_, mx) in zip(SCAN, late) if mx.n and mx.mean > 0.15]
    notes = [
        f"collective slips (more than 15 % of the contact blocks slipping at once late in the kinetic phase) "
        f"appear in this model at relative gamma/omega {big or 'none of the scanned values'}"
        + (f", {big[0] / 1e-3:g} times the paper's 1e-3" if big else "")
    ]
    return files, table, notes
