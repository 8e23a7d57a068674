"""Figure layouts of the paper (Costagliola, Bosia & Pugno 2018), drawn from ensembles.

The paper's images are not available; these layouts follow its captions and the claims listed in
docs/reproduction.md: the same axes, normalisations, legends and error bars (one standard error of the
mean over realisations). Every function saves a PNG atomically and returns its path.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from springblock.studies.realisation import require_series
from springblock.viz.plot import MS, new_figure, save_figure

STRUCTURE_STYLE = {
    "transversal_grooves": ("transversal grooves", "C0", "o"),
    "longitudinal_grooves": ("longitudinal grooves", "C1", "s"),
    "square_cavities": ("square cavities", "C2", "^"),
    "square_pillars": ("square pillars", "C3", "D"),
}


def _ebar(ax, x, stats, **kw):
    """Points with error bars from a list of objects with mean/sem or value/sem."""
    y = np.array([getattr(s, "mean", getattr(s, "value", math.nan)) for s in stats], dtype=float)
    e = np.array([s.sem for s in stats], dtype=float)
    e = np.where(np.isfinite(e), e, 0.0)
    return ax.errorbar(x, y, yerr=e, capsize=3, lw=1.2, ms=5, **kw)


# ----------------------------------------------------------------------------------------------
# Figures 1a and 1b: mu(t) and moving blocks, one column per case
# ----------------------------------------------------------------------------------------------


def time_series_figure(
    ensembles: Sequence, labels: Sequence[str], path, suptitle: str = "", realisation: int = 0
) -> Path:
    """One column per ensemble: mu(t) of one realisation above (static peak, full detachment and
    (mu_d)_M marked; the ensemble's coefficients in the title), percentage of contact blocks
    slipping below. The paper's figures 1a and 1b."""
    k = len(ensembles)
    fig = new_figure(4.2 * k, 5.4)
    axes = fig.subplots(2, k, sharex="col", height_ratios=(2, 1), squeeze=False)
    for col, (e, label) in enumerate(zip(ensembles, labels)):
        r = e.realisations[realisation]
        require_series(r, "the plot of mu(t)")
        t = np.arange(len(r.mu)) * e.sample_interval * MS
        ax, ax2 = axes[0, col], axes[1, col]
        ax.plot(t, r.mu, color="C0", lw=0.9, label=r"$\mu(t)$")
        if r.mu_s is not None and r.t_peak is not None:
            ax.plot([r.t_peak * MS], [r.mu_s], "v", color="C3", ms=6, label=r"$(\mu_s)_M$")
        if r.t_full is not None:
            ax.axvline(r.t_full * MS, color="0.4", ls=":", lw=1.0, label="full detachment")
            ax2.axvline(r.t_full * MS, color="0.4", ls=":", lw=1.0)
        if r.mu_d is not None and len(t):
            ax.hlines(r.mu_d, r.t_full * MS, t[-1], color="C1", ls="--", lw=1.0, label=r"$(\mu_d)_M$")
        s, d = e.mu_s, e.mu_d
        ax.set_title(f"{label}\n" + rf"$(\mu_s)_M$ = {_pm(s)},  $(\mu_d)_M$ = {_pm(d)}", fontsize="medium")
        ax.set_ylim(bottom=0)
        ax.set_ylabel(r"$\mu = |F_{fr}| / F_N$")
        ax2.plot(t, 100 * r.slip, color="C2", lw=0.8)
        ax2.set_ylim(0, 105)
        ax2.set_ylabel("moving blocks [%]")
        ax2.set_xlabel("time [ms]")
        if len(t):
            ax2.set_xlim(0, t[-1])
        if col == 0:
            ax.legend(loc="lower right", fontsize="small")
    if suptitle:
        fig.suptitle(
            suptitle + "\n(coefficients: mean ± standard error over realisations)", fontsize="medium"
        )
    return save_figure(fig, path)


def damping_scan_figure(
    ratios: Sequence[float],
    sd: Sequence,
    slip_max: Sequence,
    path,
    title: str,
    paper: Sequence[float] = (1e-4, 1e-3),
) -> Path:
    """Late-kinetic standard deviation of mu(t) (left) and largest fraction of contact blocks
    slipping at once (right) against the relative damping gamma/omega, log axis; the paper's
    values marked."""
    fig = new_figure(9.0, 3.8)
    axes = fig.subplots(1, 2)
    for ax, stats, ylabel in (
        (axes[0], sd, r"sd of $\mu(t)$, late kinetic phase"),
        (axes[1], [_scaled(x, 100) for x in slip_max], "largest % of blocks slipping at once"),
    ):
        _ebar(ax, ratios, stats, color="C0", marker="o")
        for r in paper:
            ax.axvline(r, color="0.6", ls=":", lw=1.0)
        ax.set_xscale("log")
        ax.set_xlabel(r"relative damping $\gamma/\omega$")
        ax.set_ylabel(ylabel)
        ax.set_ylim(bottom=0)
    axes[0].text(
        paper[-1],
        0.98,
        " the paper's values",
        transform=axes[0].get_xaxis_transform(),
        va="top",
        fontsize="small",
        color="0.4",
    )
    fig.suptitle(title, fontsize="medium")
    return save_figure(fig, path)


def damping_scan_curves(ratios: Sequence[float], curves: Sequence[tuple], path, title: str) -> Path:
    """(mu_s)_M, the late-kinetic sd of mu(t) and the largest fraction of contact blocks slipping
    at once against the relative damping gamma/omega (log axis), one curve per
    ``(label, mu_s, sd, slip_max)`` of ``curves`` (lists of Stats over ``ratios``); the paper's
    values 1e-4 and 1e-3 marked."""
    fig = new_figure(12.0, 3.8)
    axes = fig.subplots(1, 3)
    styles = ("o-", "s--", "^-", "v--")
    for k, (label, mu_s, sd, slip_max) in enumerate(curves):
        for ax, stats in ((axes[0], mu_s), (axes[1], sd), (axes[2], [_scaled(x, 100) for x in slip_max])):
            _ebar(ax, ratios, stats, fmt=styles[k % len(styles)], color=f"C{k}", label=label)
    ylabels = (r"$(\mu_s)_M$", r"sd of $\mu(t)$, late kinetic phase", "largest % of blocks slipping at once")
    for ax, ylabel in zip(axes, ylabels):
        for r in (1e-4, 1e-3):
            ax.axvline(r, color="0.6", ls=":", lw=1.0)
        ax.set_xscale("log")
        ax.set_xlabel(r"relative damping $\gamma/\omega$")
        ax.set_ylabel(ylabel)
    axes[2].set_ylim(bottom=0)
    axes[1].set_ylim(bottom=0)
    axes[0].legend(fontsize="small")
    fig.suptitle(title, fontsize="medium")
    return save_figure(fig, path)


def masks_figure(masks: Sequence[np.ndarray], titles: Sequence[str], path) -> Path:
    """Contact masks side by side (contact dark, x horizontal, y up), one panel each."""
    fig = new_figure(3.6 * len(masks), 3.8)
    axes = np.atleast_1d(fig.subplots(1, len(masks)))
    for ax, mask, title in zip(axes, masks, titles):
        ax.imshow(np.asarray(mask).T, origin="lower", cmap="Greys", interpolation="nearest")
        ax.set_title(title, fontsize="small")
        ax.set_xlabel("i (x)")
    axes[0].set_ylabel("j (y)")
    return save_figure(fig, path)


class _scaled:
    """A mean/sem pair times a factor (for plotting a Stat in other units)."""

    def __init__(self, stat, factor: float):
        self.mean = stat.mean * factor
        self.sem = stat.sem * factor


def _pm(stat) -> str:
    if stat.n == 0:
        return "n/a"
    if not math.isfinite(stat.sem):
        return f"{stat.mean:.3f}"
    return f"{stat.mean:.3f} ± {stat.sem:.3f}"


# ----------------------------------------------------------------------------------------------
# Figure 1aa: (mu_s)_M against N
# ----------------------------------------------------------------------------------------------


def versus_n_figure(curves: dict, path, R: int | None = None) -> Path:
    """(a) curves of varying pressure, (b) of varying velocity, (mu_s)_M against N with error
    bars; the default curve (black dots) in both. ``curves``: label -> [(N, Stat), ...]."""
    fig = new_figure(10.0, 4.2)
    ax_p, ax_v = fig.subplots(1, 2, sharey=True)
    colours = iter(["C0", "C1", "C2", "C3", "C4", "C5"])
    for label, pts in curves.items():
        N = [p[0] for p in pts]
        st = [p[1] for p in pts]
        if label == "default":
            for ax in (ax_p, ax_v):
                _ebar(ax, N, st, color="k", marker="o", ls="-", label="P = 0.05 MPa, v = 0.05 cm/s (default)")
            continue
        ax = ax_p if label.startswith("P") else ax_v
        _ebar(ax, N, st, color=next(colours), marker="s", ls="--", label=label)
    for ax, t in (
        (ax_p, "(a) varying the pressure P (v = 0.05 cm/s)"),
        (ax_v, "(b) varying the velocity v (P = 0.05 MPa)"),
    ):
        ax.set_xlabel("N (blocks per side)")
        ax.set_title(t, fontsize="medium")
        ax.legend(fontsize="small")
        ax.grid(alpha=0.3)
    ax_p.set_ylabel(r"$(\mu_s)_M$")
    fig.suptitle(
        "Fig. 1aa: static friction coefficient against N (smooth surface)"
        + (f", {R} realisations per point, error bars: standard error" if R else ""),
        fontsize="medium",
    )
    return save_figure(fig, path)


# ----------------------------------------------------------------------------------------------
# Figure 2: snapshots of Delta / l_x
# ----------------------------------------------------------------------------------------------


def _field_axes(ax, field: np.ndarray, vmax: float, cmap="RdBu_r", aspect="equal"):
    nx, ny = field.shape
    return ax.imshow(
        field.T,
        origin="lower",
        cmap=cmap,
        vmin=-vmax,
        vmax=vmax,
        aspect=aspect,
        extent=(-0.5, nx - 0.5, -0.5, ny - 0.5),
        interpolation="nearest",
    )


def snapshots_figure(
    fields: Sequence[np.ndarray],
    titles: Sequence[str],
    time,
    mu,
    times: Sequence[float],
    path,
    suptitle: str = "",
) -> Path:
    """Four maps of Delta / l_x (compression red, tension blue, one colour scale) and mu(t) with
    the snapshot times marked. The paper's figure 2."""
    k = len(fields)
    fig = new_figure(3.3 * k + 0.8, 6.6)
    gs = fig.add_gridspec(2, k, height_ratios=(3, 1.3))
    vmax = max(float(np.nanmax(np.abs(f))) for f in fields) or 1.0
    im = None
    for c, (f, t) in enumerate(zip(fields, titles)):
        ax = fig.add_subplot(gs[0, c])
        im = _field_axes(ax, f, vmax)
        ax.set_title(t, fontsize="small")
        ax.set_xlabel("i (x, sliding direction)")
        if c == 0:
            ax.set_ylabel("j (y)")
    fig.colorbar(im, ax=fig.axes[:k], shrink=0.8, label=r"$\Delta / l_x$ (compression > 0)")
    ax = fig.add_subplot(gs[1, :])
    ax.plot(np.asarray(time) * MS, mu, color="C0", lw=0.9)
    for c, t in enumerate(times):
        ax.axvline(t * MS, color="C3", ls=":", lw=1.0)
        ax.annotate("abcdefgh"[c], (t * MS, 0.05), xycoords=("data", "axes fraction"), color="C3")
    ax.set_xlabel("time [ms]")
    ax.set_ylabel(r"$\mu(t)$")
    ax.set_ylim(bottom=0)
    if suptitle:
        fig.suptitle(suptitle, fontsize="medium")
    return save_figure(fig, path)


# ----------------------------------------------------------------------------------------------
# Figure 4: stress maps before motion
# ----------------------------------------------------------------------------------------------


def stress_figure(
    sx: np.ndarray, sy: np.ndarray, contact: np.ndarray, row: int, path, suptitle: str = ""
) -> Path:
    """(a) sigma_x / P and (b) sigma_y / P normalised by the smooth value, with the surface
    profile (contact along x on row ``row``) drawn dotted above each map. The paper's figure 4."""
    fig = new_figure(11.0, 6.0)
    gs = fig.add_gridspec(2, 2, height_ratios=(1, 6))
    nx, ny = sx.shape
    for c, (f, t) in enumerate(
        (
            (sx, r"(a) longitudinal $\sigma_x/P$, normalised by the smooth value"),
            (sy, r"(b) transversal $\sigma_y/P$, normalised by the smooth $\sigma_x/P$"),
        )
    ):
        top = fig.add_subplot(gs[0, c])
        top.step(np.arange(nx), contact[:, row].astype(float), where="mid", ls=":", color="k")
        top.set_xlim(-0.5, nx - 0.5)
        top.set_ylim(-0.2, 1.2)
        top.set_yticks([0, 1], ["gap", "contact"], fontsize="x-small")
        top.set_xticks([])
        top.set_title(t + f"\n(profile above: row j = {row})", fontsize="small")
        ax = fig.add_subplot(gs[1, c])
        if c == 0:
            vmax = float(np.nanmax(np.abs(f - 1.0))) or 1.0
            im = ax.imshow(
                f.T,
                origin="lower",
                cmap="viridis",
                extent=(-0.5, nx - 0.5, -0.5, ny - 0.5),
                interpolation="nearest",
                vmin=min(0.0, float(np.nanmin(f))),
                vmax=1.0 + vmax,
                aspect="auto",
            )
        else:
            vmax = float(np.nanmax(np.abs(f))) or 1.0
            im = _field_axes(ax, f, vmax, aspect="auto")
        ax.set_xlim(-0.5, nx - 0.5)
        fig.colorbar(im, ax=[top, ax], shrink=0.85)
        ax.set_xlabel("i (x, sliding direction)")
        ax.set_ylabel("j (y)")
    if suptitle:
        fig.suptitle(suptitle, fontsize="medium")
    return save_figure(fig, path)


# ----------------------------------------------------------------------------------------------
# Figures 5a and 5b: normalised coefficients against n_g
# ----------------------------------------------------------------------------------------------


def normalised_vs_ng_figure(series: dict, path, ylabel: str, title: str) -> Path:
    """Normalised coefficient against n_g = n_p for the four structures, error bars one standard
    error, the smooth value 1 dashed. ``series``: pattern -> [(n_g, Ratio), ...]."""
    fig = new_figure(6.6, 4.8)
    ax = fig.subplots()
    for pattern, pts in series.items():
        label, colour, marker = STRUCTURE_STYLE.get(pattern, (pattern, None, "o"))
        _ebar(ax, [p[0] for p in pts], [p[1] for p in pts], color=colour, marker=marker, ls="-", label=label)
    ax.axhline(1.0, color="0.5", ls="--", lw=0.8, label="smooth surface")
    ax.set_xscale("log")
    ng = sorted({p[0] for pts in series.values() for p in pts})
    ax.set_xticks(ng, [str(n) for n in ng])
    ax.minorticks_off()
    ax.set_xlabel(r"$n_g = n_p$ (blocks)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize="medium")
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3)
    return save_figure(fig, path)


# ----------------------------------------------------------------------------------------------
# Figures 7a and 7b: tread patterns against regular grooves
# ----------------------------------------------------------------------------------------------


def tread_figure(
    names: Sequence[str], static: dict, dynamic: dict, reference: dict, path, ref_label: str, title: str
) -> Path:
    """(a) normalised (mu_s)_M and (b) normalised (mu_d)_M of each tread pattern, sliding along x
    (filled) and along y (open), against the regular grooves (black line: along x solid, along y
    dashed, shaded band one standard error). ``static``/``dynamic``: angle -> [Ratio per name];
    ``reference``: ("mu_s"|"mu_d", angle) -> Ratio."""
    fig = new_figure(11.0, 4.6)
    axes = fig.subplots(1, 2)
    x = np.arange(len(names))
    for ax, which, data, panel in (
        (axes[0], "mu_s", static, r"(a) static, normalised $(\mu_s)_M$"),
        (axes[1], "mu_d", dynamic, r"(b) dynamic, normalised $(\mu_d)_M$"),
    ):
        for angle, ratios in sorted(data.items()):
            filled = angle == 0
            _ebar(
                ax,
                x + (-0.12 if filled else 0.12),
                ratios,
                ls="none",
                marker="o" if filled else "s",
                color="C0" if filled else "C3",
                mfc=None if filled else "white",
                label=f"tread, sliding along {'x' if filled else 'y'}",
            )
            ref = reference.get((which, angle))
            if ref is not None and math.isfinite(ref.value):
                ls = "-" if filled else "--"
                ax.axhline(
                    ref.value,
                    color="k",
                    ls=ls,
                    lw=1.2,
                    label=f"{ref_label}, sliding along {'x' if filled else 'y'}",
                )
                if math.isfinite(ref.sem):
                    ax.axhspan(ref.value - ref.sem, ref.value + ref.sem, color="k", alpha=0.08, lw=0)
        ax.set_xticks(x, list(names), rotation=45, ha="right")
        ax.set_title(panel, fontsize="medium")
        ax.grid(alpha=0.3, axis="y")
        ax.set_ylabel("normalised by the smooth surface")
    axes[0].legend(fontsize="x-small")
    fig.suptitle(title, fontsize="medium")
    return save_figure(fig, path)


# ----------------------------------------------------------------------------------------------
# Figure 9: rectangular pillars along x and y
# ----------------------------------------------------------------------------------------------


def pillars_figure(names: Sequence[str], along_x: Sequence, along_y: Sequence, path, title: str) -> Path:
    """Normalised (mu_s)_M of each set of rectangular pillars, sliding along x (long side along
    the sliding direction) and along y, as grouped bars with error bars."""
    fig = new_figure(6.6, 4.6)
    ax = fig.subplots()
    x = np.arange(len(names))
    w = 0.36
    for off, data, label, colour in (
        (-w / 2, along_x, "sliding along x (long side)", "C0"),
        (w / 2, along_y, "sliding along y (short side)", "C3"),
    ):
        y = np.array([r.value for r in data])
        e = np.array([r.sem if math.isfinite(r.sem) else 0.0 for r in data])
        ax.bar(x + off, y, w, yerr=e, capsize=4, color=colour, alpha=0.85, label=label)
    ax.axhline(1.0, color="0.5", ls="--", lw=0.8, label="smooth surface")
    ax.set_xticks(x, names)
    ax.set_ylabel(r"normalised $(\mu_s)_M$")
    ax.set_title(title, fontsize="medium")
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3, axis="y")
    return save_figure(fig, path)
