"""Figure 5a's dip study (springblock.paper.fig5_dip) recomputed from its committed files alone:
the per-realisation CSV and the first prominent maxima give the committed summary's every number
and verdict (docs/reproduction.md, "Figure 5a's dip examined")."""

from __future__ import annotations

from pathlib import Path

import pytest

from springblock.paper.fig5_dip import DEFINITIONS, VARIANTS, dip_table_from_files

DATA = Path(__file__).resolve().parents[1] / "docs" / "data"
COMMITTED = ["fig5a_dip_report_R4"]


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
