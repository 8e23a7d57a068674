"""Figure 5a's dip study (springblock.paper.fig5_dip) recomputed from its committed files alone:
the per-realisation CSV and the first prominent maxima give the committed summary's every number
and verdict (docs/reproduction.md, "Figure 5a's dip examined")."""

from __future__ import annotations

from pathlib import Path

import pytest

from springblock.paper.fig5_dip import DEFINITIONS, VARIANTS, dip_table_from_files

DATA = Path(__file__).resolve().parents[1] / "docs" / "data"
COMMITTED = ["fig5a_dip_report_R4", "fig5a_dip_full_R5"]


@pytest.mark.parametrize("stem", COMMITTED)
def test_committed_dip_files_give_the_committed_summary(stem):
    table, checks = dip_table_from_files(DATA / f"{stem}.csv", DATA / f"{stem}_first_peak.csv")
    summary = (DATA / f"{stem}.txt").read_text(encoding="utf-8")
    assert len(table) == len(VARIANTS) * len(DEFINITIONS) * 5  # a heading and four structures each
    for line in table:
        assert "  " + line + "\n" in summary, line
    assert len(checks) == len(VARIANTS) * len(DEFINITIONS)
    for c in checks:
        assert c.format() in summary, c.claim


def test_a_changed_first_peak_changes_the_table(tmp_path):
    # the reader really uses the first-peak file: lowering one run's value moves its mean
    stem = COMMITTED[0]
    lines = (DATA / f"{stem}_first_peak.csv").read_text(encoding="utf-8").splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("paper: square_pillars n_g=1,"))
    head, value = lines[k].rsplit(",", 1)
    lines[k] = f"{head},{float(value) - 0.05!r}"
    changed = tmp_path / "peaks.csv"
    changed.write_text("\n".join(lines) + "\n", encoding="utf-8")
    before, _ = dip_table_from_files(DATA / f"{stem}.csv", DATA / f"{stem}_first_peak.csv")
    after, _ = dip_table_from_files(DATA / f"{stem}.csv", changed)
    differ = [i for i, (a, b) in enumerate(zip(before, after)) if a != b]
    assert len(differ) == 1 and "square_pillars" in after[differ[0]]
    assert before[differ[0] - 4] == "paper, (mu_s)_M as the first prominent maximum:"


def test_the_full_size_paper_and_exact_rows_on_the_page_come_from_the_committed_archive():
    # docs/reproduction.md, "Figure 5a's dip examined at the paper's size": every run is found in
    # the committed archive by the key of today's code, and the page's rows are its numbers
    from springblock.model.params import Parameters
    from springblock.paper.fig5 import STRUCTURES
    from springblock.studies.archive import RunArchive
    from springblock.studies.stats import Stat, ratio
    from springblock.studies.tasks import RunSpec, realisation_seeds

    archive = RunArchive([DATA / "fig5a_dip_full_runs.csv"])
    base = Parameters(nx=120, ny=120, kinetic_duration=4e-4, seed=2018)
    seeds = realisation_seeds(2018, 5)

    def stat(p, surface, peak=False):
        runs = [archive.get(RunSpec(p, surface).with_seed(s).key(), s) for s in seeds]
        assert all(r is not None for r in runs)
        return Stat.of([r.first_peak() if peak else r.mu_s for r in runs])

    page = (DATA.parent / "reproduction.md").read_text(encoding="utf-8")
    cells = {s: [] for s in STRUCTURES}
    for p in (base, base.replace(stiffness="exact")):
        ref = stat(p, "smooth")
        for s in STRUCTURES:
            values = [ratio(stat(p, {"pattern": s, "n": g}), ref).value for g in (1, 2, 3, 4)]
            cells[s].append(" / ".join(f"{v:.3f}" for v in values))
    # exact, n_g = 6: a later maximum of mu(t) is the higher one (0.741 against 0.829)
    six = {"pattern": "transversal_grooves", "n": 6}
    ex = base.replace(stiffness="exact")
    first = ratio(stat(ex, six, peak=True), stat(ex, "smooth", peak=True)).value
    largest = ratio(stat(ex, six), stat(ex, "smooth")).value
    assert (round(first, 3), round(largest, 3)) == (0.741, 0.829)
    for s, (paper, exact) in cells.items():
        assert f"| {s.replace('_', ' ')} | {paper} | {exact} | " in page, s
