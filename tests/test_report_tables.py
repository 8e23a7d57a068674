"""The tables of docs/reproduction.md's full-size pattern sections (figures 5, 7 and 9 at
N = 120, and the other readings of figure 6's treads), recomputed from the committed
per-realisation data (docs/data): a number on the page that the committed runs do not give fails
here."""

from __future__ import annotations

from pathlib import Path

import pytest

from springblock.paper.paired import read_figure
from springblock.studies.stats import Stat, difference, ratio

DOCS = Path(__file__).resolve().parents[1] / "docs"
STRUCTURES = ("transversal_grooves", "longitudinal_grooves", "square_cavities", "square_pillars")
NG = (1, 2, 3, 4, 5, 6, 8, 10, 12, 15, 20, 30)


@pytest.fixture(scope="module")
def page_rows() -> list[str]:
    return [
        line
        for line in (DOCS / "reproduction.md").read_text(encoding="utf-8").splitlines()
        if line.startswith("| ")
    ]


def _stats(name: str) -> dict[str, dict[str, Stat]]:
    """case -> {"mu_s": Stat, "mu_d": Stat} of a committed figure CSV."""
    data = read_figure(name, DOCS / "data" / name)
    return {c: {q: data.stat(c, q) for q in ("mu_s", "mu_d")} for c in data.runs}


def _shown(rows: list[str], label: str, cells: list[str]) -> bool:
    """Whether a table row of the page starts with ``label`` and holds exactly ``cells``."""
    tail = " | " + " | ".join(cells) + " |"
    return any(r.startswith(f"| {label}") and r.endswith(tail) and r.count(" | ") == len(cells) for r in rows)


def test_figure_5_tables(page_rows):
    st = _stats("fig5_full_R10.csv")
    for q in ("mu_s", "mu_d"):
        for s in STRUCTURES:
            cells = [ratio(st[f"{s} n_g={g}"][q], st["smooth"][q]).format(3) for g in NG]
            assert _shown(page_rows, s.replace("_", " "), cells), (q, s)


@pytest.mark.parametrize(
    ("name", "grooves", "treads"),
    [
        ("fig7a_full.csv", 6, ("s6_2_2", "s6_4_4", "s6_6_4", "s6_10_4", "s6_20_4")),
        ("fig7b_full.csv", 20, ("s20_4_4", "s20_10_4", "s20_4_10", "s20_10_10", "s20_4_16", "s20_10_16")),
    ],
)
def test_figure_7_tables(page_rows, name, grooves, treads):
    # each direction normalised by the smooth surface sliding the same way
    st = _stats(name)
    cases = {f"regular grooves n_g = {grooves}": f"grooves n_g={grooves}"} | {t: t for t in treads}
    for label, case in cases.items():
        cells = [
            ratio(st[f"{case}, {d}"][q], st[f"smooth, {d}"][q]).format(3)
            for q in ("mu_s", "mu_d")
            for d in ("x", "y")
        ]
        assert _shown(page_rows, f"{label} |", cells), label


def test_figure_9_table(page_rows):
    st = _stats("fig9_full.csv")
    for s in ("s1", "s2", "s3", "s4"):
        x, y = (ratio(st[f"{s}, {d}"]["mu_s"], st[f"smooth, {d}"]["mu_s"]) for d in ("x", "y"))
        d, e = difference(y, x)  # two references: independent errors
        assert _shown(page_rows, f"{s} (", [x.format(3), y.format(3), f"{d:+.3f} ± {e:.3f}"]), s


def _first(name: str, R: int) -> dict[str, dict[str, Stat]]:
    """Like :func:`_stats`, over the first ``R`` realisations of each case only (the file's order
    is the realisations' order)."""
    data = read_figure(name, DOCS / "data" / name)
    out = {}
    for c in data.runs:
        seeds = data.seeds(c)[:R]
        out[c] = {q: Stat.of(list(data.values(c, q, seeds)), seeds) for q in ("mu_s", "mu_d")}
    return out


def _norm(st: dict[str, dict[str, Stat]], case: str, d: str) -> str:
    return ratio(st[f"{case}, {d}"]["mu_s"], st[f"smooth, {d}"]["mu_s"]).format(3)


def _shown_plain(rows: list[str], label: str, cells: list[str]) -> bool:
    """:func:`_shown`, with the page's bold marks taken out."""
    return _shown([r.replace("**", "") for r in rows], label, cells)


def test_tables_of_the_other_tread_readings(page_rows):
    # figure 7a: the staggered column is the R = 5 version (the first 5 of the 10 realisations)
    stag = _first("fig7a_full.csv", 5)
    alt = {r: _stats(f"fig7a_{r}_R3.csv") for r in ("ratchet", "meander")}
    assert _norm(alt["ratchet"], "grooves n_g=6", "x") == "0.799 ± 0.002"
    for t in ("s6_2_2", "s6_4_4", "s6_6_4", "s6_10_4", "s6_20_4"):
        cells = [_norm(stag, t, "x")] + [_norm(alt[r], t, "x") for r in ("ratchet", "meander")]
        assert _shown_plain(page_rows, f"{t} |", cells), t
    # figure 7b: staggered (R = 5), ratchet, meander (R = 3), along x then along y
    stag = _first("fig7b_full.csv", 5)
    alt = {r: _stats(f"fig7b_{r}_R3.csv") for r in ("ratchet", "meander")}
    cases = {"regular grooves n_g = 20 (R = 3 in the new columns)": "grooves n_g=20"}
    cases |= {t: t for t in ("s20_4_4", "s20_10_4", "s20_4_10", "s20_10_10", "s20_4_16", "s20_10_16")}
    for label, case in cases.items():
        cells = [_norm(st, case, d) for d in ("x", "y") for st in (stag, alt["ratchet"], alt["meander"])]
        assert _shown_plain(page_rows, f"{label} |", cells), label


def test_numbers_of_figure_7b_readings_at_five_seeds():
    page = (DOCS / "reproduction.md").read_text(encoding="utf-8")
    r5 = {r: _stats(f"fig7b_{r}_R5.csv") for r in ("ratchet", "meander")}
    quoted = {
        "ratchet": [("s20_4_10", "x"), ("s20_4_16", "x"), ("s20_10_16", "y"), ("s20_4_10", "y")],
        "meander": [("s20_4_16", "x"), ("s20_4_10", "x"), ("s20_4_16", "y"), ("s20_4_10", "y")],
    }
    for reading, where in quoted.items():
        section = page[page.index(f"**7b in the {reading} reading at R = 5**") :][:700]
        for case, d in where:
            assert _norm(r5[reading], case, d) in section, (reading, case, d)


def test_numbers_of_figure_7a_under_exact_stiffness():
    page = (DOCS / "reproduction.md").read_text(encoding="utf-8")
    section = page[page.index("**At R = 10 the same** (figure 7a under `exact`") :][:900]
    st = _stats("fig7a_exact_R10.csv")
    assert all(st[c]["mu_s"].n == 10 for c in st)
    assert f"grooves n_g = 6 read {_norm(st, 'grooves n_g=6', 'x')}" in section
    for t in ("s6_6_4", "s6_10_4", "s6_4_4", "s6_20_4", "s6_2_2"):
        assert _norm(st, t, "x").split(" ±")[0] in section, t
