"""The claims of figures 5, 7 and 9 that docs/reproduction.md's "Verdicts at a glance" decides, as
comparisons of the paired re-analysis (:mod:`springblock.paper.paired`), with the rules that
turn their outcomes into verdicts; and figure 1aa's dynamic coefficient against N
(:func:`fig1aa_dynamic`).

Each claim is written as the comparisons its verdict in the report rests on (the n_g or the
patterns it names); the rules follow the recipes (:mod:`springblock.paper.fig5`, ``fig7``,
``fig9``), so that the old rule gives the report's verdicts again.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from springblock.paper.paired import ONE, RULES, Analysis, Claim, Comparison, Decide, Diff, FigureData, Row
from springblock.paper.verdicts import SIGNIFICANCE, verdict_from
from springblock.studies.stats import (
    ALPHA,
    Stat,
    TTest,
    bonferroni,
    holm,
    log_fit,
    t_p_value,
    t_quantile,
    welch,
)

STRUCTURES = {
    "transversal_grooves": "T",
    "longitudinal_grooves": "L",
    "square_cavities": "C",
    "square_pillars": "P",
}
NG = (1, 2, 3, 4, 5, 6, 8, 10, 12, 15, 20, 30)
TREADS = {
    "fig7a": ("s6_2_2", "s6_4_4", "s6_6_4", "s6_10_4", "s6_20_4"),
    "fig7b": ("s20_4_4", "s20_10_4", "s20_4_10", "s20_10_10", "s20_4_16", "s20_10_16"),
}
GROOVES = {"fig7a": "grooves n_g=6", "fig7b": "grooves n_g=20"}
PAPER_LOWEST = {"fig7a": "s6_10_4", "fig7b": "s20_4_10"}
PILLARS = ("s1", "s2", "s3", "s4")


# ----- verdict rules -----


def every(agree: Sequence[int], effect: Sequence[float]) -> str:
    """Every comparison must hold: :func:`~springblock.paper.verdicts.verdict_from`."""
    return verdict_from(list(agree), 1)


def some(agree: Sequence[int], effect: Sequence[float]) -> str:
    """One comparison holding is enough ("treads can raise ..."): yes if one is significant in
    the claimed sense, no if all are significant against it."""
    k = sum(a == 1 for a in agree)
    if k:
        return f"yes ({k} of {len(agree)} significant)"
    if agree and all(a == -1 for a in agree):
        return "no"
    return "not resolved (none significant in the claimed sense)"


def grouped(sizes: Sequence[int], within: str, none: str = "") -> Decide:
    """A rule over groups of consecutive comparisons (one group per structure, ``sizes`` long):
    a group holds when ``within`` = "all" of its comparisons hold (and fails when one is
    against), or when "any" does; the verdict is :func:`every` over the groups, with ``none``
    as the verdict when no group holds (default: verdict_from's)."""

    def decide(agree: Sequence[int], effect: Sequence[float]) -> str:
        groups, start = [], 0
        for n in sizes:
            g = agree[start : start + n]
            start += n
            if within == "all":
                groups.append(1 if all(a == 1 for a in g) else (-1 if any(a == -1 for a in g) else 0))
            else:
                groups.append(1 if any(a == 1 for a in g) else 0)
        if none and not any(a == 1 for a in groups):
            return none
        v = verdict_from(groups, 1)
        return v.replace("comparisons", "structures") if v.startswith("partly") else v

    return decide


def lowest(others: Sequence[str]) -> Decide:
    """The rule of "``best`` is the lowest", whose comparisons are best - other (want -1) for
    ``others``: no if some other is significantly lower; yes if best is significantly below every other;
    yes, tied, if it is the lowest in the mean and significantly below all but the tied ones."""

    def decide(agree: Sequence[int], effect: Sequence[float]) -> str:
        below = [o for o, a in zip(others, agree) if a == -1]
        if below:
            return f"no ({', '.join(below)} significantly lower)"
        if all(a == 1 for a in agree):
            return "yes"
        tied = [o for o, a in zip(others, agree) if a == 0]
        if all(e > 0 for e in effect) and len(tied) < len(others):
            return f"yes, tied with {', '.join(tied)}"
        lower = [o for o, e in zip(others, effect) if e <= 0]
        if lower:
            return f"not resolved ({', '.join(lower)} lower in the mean, not significantly)"
        return "not resolved (lowest in the mean, not significantly)"

    return decide


def not_lowest(agree: Sequence[int], effect: Sequence[float]) -> str:
    """The rule of "``best`` is no longer the lowest", whose comparisons are best - other (want
    +1): yes if some other is significantly lower, no if best is significantly below all."""
    if any(a == 1 for a in agree):
        return "yes"
    if agree and all(a == -1 for a in agree):
        return "no (still significantly the lowest)"
    return "not resolved"


def few_percent(agree: Sequence[int], effect: Sequence[float]) -> str:
    """Every decrease significant and none larger than 0.15 (as the recipe of figure 5b)."""
    v = verdict_from(list(agree), 1)
    if v == "yes" and max(effect) > 0.15:
        return "partly (decreasing, but by more than a few percent)"
    return v


# ----- the claims -----


def _case(structure: str, ng: int) -> str:
    return f"{structure} n_g={ng}"


def _cmp(label: str, fig: str, a: str | Diff, b: str | Diff, q: str = "mu_s", want: int = 1) -> Comparison:
    return Comparison(label, fig, Diff(a, b), q, want)


def fig5_claims(analysis: Analysis) -> list[Claim]:
    """The claims of figures 5a and 5b at N = 120 (fig5_full_R10.csv)."""
    f, S = "fig5", STRUCTURES
    claims = []
    dip = []
    for s, k in S.items():
        dip += [
            _cmp(f"{k}: n_g=2 - n_g=1", f, _case(s, 2), _case(s, 1), want=-1),
            _cmp(f"{k}: n_g=2 - n_g=4", f, _case(s, 2), _case(s, 4), want=-1),
        ]
    claims.append(Claim("5a", "5a: static dips near n_g ~ 2 (N = 120)", tuple(dip), grouped([2] * 4, "all")))
    falls = [_cmp(f"{k}: n_g=2 - n_g=4", f, _case(s, 2), _case(s, 4)) for s, k in S.items()]
    claims.append(Claim("5a", "5a (other reading): falls from n_g = 2 to 4 (N = 120)", tuple(falls), every))
    rises, sizes = [], []
    for s, k in S.items():
        data = analysis.figures[f]
        means = {g: data.stat(_case(s, g), "mu_s").mean for g in NG}
        gmin = min(means, key=means.__getitem__)
        after = [g for g in NG if g > gmin]
        rises += [_cmp(f"{k}: n_g={g} - minimum n_g={gmin}", f, _case(s, g), _case(s, gmin)) for g in after]
        sizes.append(len(after))
    claims.append(
        Claim(
            "5a",
            "5a: non-monotonic above n_g = 6 (N = 120)",
            tuple(rises),
            grouped(sizes, "any", none="no (monotonic within the error bars)"),
            show="strongest",
        )
    )

    def pair(text, a, b, ngs, want):
        comps = [_cmp(f"n_g={g}: {S[a]} - {S[b]}", f, _case(a, g), _case(b, g), want=want) for g in ngs]
        return Claim("5a", text, tuple(comps), every)

    T, L, C, P = S
    claims.append(pair("5a: transversal above longitudinal at small n_g (N = 120)", T, L, (1, 2), 1))
    claims.append(
        pair("5a: longitudinal above transversal at large n_g (N = 120)", L, T, [g for g in NG if g >= 4], 1)
    )
    low = [
        _cmp(f"n_g={g}: C - {S[o]}", f, _case(C, g), _case(o, g), want=-1)
        for g in (1, 2, 3, 4)
        for o in (T, L, P)
    ]
    claims.append(Claim("5a", "5a: cavities lowest for n_g ≤ 4 (N = 120)", tuple(low), every))
    hi = [_cmp(f"n_g=1: P - {S[o]}", f, _case(P, 1), _case(o, 1)) for o in (T, L, C)]
    claims.append(Claim("5a", "5a: pillars highest at small n_g (N = 120)", tuple(hi), every))
    lo = [
        _cmp(f"n_g={g}: P - {S[o]}", f, _case(P, g), _case(o, g), want=-1)
        for g in NG
        if g >= 8
        for o in (T, L, C)
    ]
    claims.append(Claim("5a", "5a: pillars lowest at large n_g (N = 120)", tuple(lo), every))
    above = [_cmp(f"{S[s]} n_g={g}: dynamic - 1", f, _case(s, g), ONE, q="mu_d") for s in S for g in NG]
    claims.append(Claim("5b", "5b: dynamic always above 1 (N = 120)", tuple(above), every))
    dec = [
        _cmp(f"{k}: n_g=1 - n_g=30, dynamic", f, _case(s, 1), _case(s, 30), q="mu_d") for s, k in S.items()
    ]
    claims.append(
        Claim("5b", "5b: dynamic decreases with n_g by a few percent (N = 120)", tuple(dec), few_percent)
    )
    return claims


def fig7_claims(analysis: Analysis) -> list[Claim]:
    """The claims of figures 7a and 7b at N = 120 (fig7a_full.csv, fig7b_full.csv)."""
    claims = []
    for f in ("fig7a", "fig7b"):
        tag, g, best = f[3:], GROOVES[f], PAPER_LOWEST[f]
        treads = TREADS[f]
        below = [_cmp(f"{t} - grooves, x", f, f"{t}, x", f"{g}, x", want=-1) for t in treads]
        claims.append(
            Claim(tag, f"{tag}: treads below regular {g.replace('=', ' = ')} (N = 120)", tuple(below), every)
        )
        others = [t for t in treads if t != best]
        lx = [_cmp(f"{best} - {t}, x", f, f"{best}, x", f"{t}, x", want=-1) for t in others]
        claims.append(Claim(tag, f"{tag}: lowest for {best} (N = 120)", tuple(lx), lowest(others)))
        if f == "fig7a":
            ly = [_cmp(f"{best} - {t}, y", f, f"{best}, y", f"{t}, y") for t in others]
            claims.append(
                Claim(
                    tag,
                    f"{tag}: rotated: {best} no longer lowest (N = 120)",
                    tuple(ly),
                    not_lowest,
                    "strongest",
                )
            )
        else:
            ly = [_cmp(f"{best} - {t}, y", f, f"{best}, y", f"{t}, y", want=-1) for t in others]
            claims.append(
                Claim(tag, f"{tag}: rotated: {best} stays lowest (N = 120)", tuple(ly), lowest(others))
            )
    rot = [
        _cmp(f"{t} - grooves, y", f, f"{t}, y", f"{GROOVES[f]}, y", want=-1)
        for f in TREADS
        for t in TREADS[f]
    ]
    claims.append(Claim("7", "7a/7b (text): rotated, treads below the grooves (N = 120)", tuple(rot), every))
    dyn = [
        _cmp(f"{t} - grooves, dynamic, x", f, f"{t}, x", f"{GROOVES[f]}, x", q="mu_d")
        for f in TREADS
        for t in TREADS[f]
    ]
    claims.append(
        Claim(
            "7",
            "7a/7b (text): treads can raise the dynamic coefficient (N = 120)",
            tuple(dyn),
            some,
            "strongest",
        )
    )
    return claims


def fig9_claims(analysis: Analysis) -> list[Claim]:
    """The claims of figure 9 at N = 120 (fig9_full.csv)."""
    f = "fig9"
    xy = [_cmp(f"{s}: x - y", f, f"{s}, x", f"{s}, y", want=-1) for s in PILLARS]
    steps = [
        _cmp(f"{b} - {a}, {d}", f, f"{b}, {d}", f"{a}, {d}", want=-1)
        for d in ("x", "y")
        for a, b in (("s1", "s2"), ("s2", "s3"))
    ]
    gap = {s: Diff(f"{s}, y", f"{s}, x") for s in PILLARS}
    shrink = [
        _cmp(f"(y - x) {b} - (y - x) {a}", f, gap[b], gap[a], want=-1)
        for a, b in (("s1", "s2"), ("s2", "s3"))
    ]
    return [
        Claim(
            "9", "9: much lower with the long side along the sliding direction (N = 120)", tuple(xy), every
        ),
        Claim("9", "9: larger pillars lower it further (N = 120)", tuple(steps), every),
        Claim("9", "9: larger pillars shrink the x/y difference (N = 120)", tuple(shrink), every),
    ]


# Which claims need which figure's data.
CLAIMS = {"fig5": fig5_claims, "fig7": fig7_claims, "fig9": fig9_claims}


# ----- figure 1aa: (mu_d)_M against N -----


def curves(data: FigureData, quantity: str) -> dict[str, list[tuple[int, Stat]]]:
    """Figure 1aa's curves (cases ``"<curve>, N=<N>"``): curve -> [(N, Stat of quantity)]."""
    out: dict[str, list[tuple[int, Stat]]] = {}
    for case in data.runs:
        label, n = case.rsplit(", N=", 1)
        out.setdefault(label, []).append((int(n), data.stat(case, quantity)))
    return {k: sorted(v, key=lambda p: p[0]) for k, v in out.items()}


def slope_test(points: Sequence[tuple[int, Stat]]) -> tuple[tuple[float, float], TTest]:
    """The weighted slope against ln N (as figure 1aa's recipe): ``(slope, its error from the
    weights)``, the old rule's; and the new rule's Student-t test on points - 2 degrees of
    freedom, the error scaled by the Birge ratio where the points scatter more than their
    errors say."""
    fit = log_fit(points)
    sem = fit.slope_sem * max(1.0, fit.birge)
    q = t_quantile(fit.dof)
    p = t_p_value(fit.slope / sem, fit.dof)
    return (fit.slope, fit.slope_sem), TTest(
        fit.slope, sem, fit.slope - q * sem, fit.slope + q * sem, p, fit.dof
    )


def _sign(d: float, s: float) -> int:
    return 1 if d > SIGNIFICANCE * s else (-1 if d < -SIGNIFICANCE * s else 0)


def fig1aa_dynamic(data: FigureData) -> tuple[list[Row], list[str]]:
    """Figure 1aa's "similar results hold for the dynamic friction": (mu_d)_M falls with N (the
    five curves' weighted slopes against ln N, each negative) and settles (the default curve at
    N = 80 against the largest N: no significant difference, or within 1 %, as the recipe's
    rule for (mu_s)_M). The rows, and notes with every curve's numbers.

    These runs end 0.02 ms after full detachment: their (mu_d)_M is the average over that short
    stretch right after the rupture, not over a sliding regime.
    """
    by_curve = curves(data, "mu_d")
    tests = {label: slope_test(pts) for label, pts in by_curve.items()}
    ps = [t.p for _, t in tests.values()]
    lean = [-1 if t.value > 0 else 1 for _, t in tests.values()]  # the claim: slope < 0
    agree = {
        "old": [-_sign(*o) for o, _ in tests.values()],
        "new": [-t.sign(ALPHA) for _, t in tests.values()],
        "holm": [l if r else 0 for l, r in zip(lean, holm(ps))],
        "bonferroni": [l if r else 0 for l, r in zip(lean, bonferroni(ps))],
    }
    old, new = tests["default"]
    rows = [
        Row(
            "1aa",
            "1aa: (mu_d)_M decreases with N (runs end 0.02 ms after full detachment)",
            len(tests),
            "default curve: slope against ln N",
            old,
            new,
            {r: sum(a == 1 for a in agree[r]) for r in RULES},
            {r: verdict_from(agree[r], 1) for r in RULES},
        )
    ]
    default = dict(by_curve["default"])
    notes = []
    big = sorted(n for n in default if n >= 80)
    if len(big) >= 2:
        a, b = big[0], big[-1]
        va, vb = (data.values(f"default, N={n}", "mu_d") for n in (a, b))
        w = welch(va[np.isfinite(va)], vb[np.isfinite(vb)])
        rel = abs(default[a].mean - default[b].mean) / default[b].mean
        d_old = (default[a].mean - default[b].mean, math.hypot(default[a].sem, default[b].sem))
        settled = {"old": _sign(*d_old) == 0 or rel < 0.01, "new": w.sign(ALPHA) == 0 or rel < 0.01}
        different = {"old": int(_sign(*d_old) != 0), "new": int(w.sign(ALPHA) != 0)}
        rows.append(
            Row(
                "1aa",
                "1aa: (mu_d)_M settles for N >~ 100 (runs end 0.02 ms after full detachment)",
                1,
                f"default curve: N={a} - N={b} ({rel:.2%} apart; Welch, significant = not settled)",
                d_old,
                w,
                {r: different["old" if r == "old" else "new"] for r in RULES},
                {r: "yes" if settled["old" if r == "old" else "new"] else "no" for r in RULES},
            )
        )
        dev = max(abs(s.mean / default[b].mean - 1) for n, s in default.items() if 60 <= n < b)
        notes.append(
            "fig1aa, default curve, (mu_d)_M: "
            + ", ".join(f"N={n}: {s.mean:.4f} ± {s.sem:.4f}" for n, s in by_curve["default"])
            + f"; from N = 60 on every point lies within {dev:.2%} of N = {b}"
        )
    for label, (o, t) in tests.items():
        notes.append(
            f"fig1aa, {label}: slope of (mu_d)_M against ln N {o[0]:+.4f} ± {o[1]:.4f} (weights), "
            f"95 % t-interval [{t.low:+.4f}, {t.high:+.4f}], p = {t.p:.2g} on {t.dof:g} dof"
        )
    fit_s = log_fit(curves(data, "mu_s")["default"])
    notes.append(
        f"fig1aa, default curve, (mu_s)_M for comparison (the report's fit): slope "
        f"{fit_s.slope:+.4f} ± {fit_s.slope_sem:.4f}"
    )
    return rows, notes
