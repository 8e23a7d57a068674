"""The committed sensitivity study (docs/data/sensitivity_report/, docs/reproduction.md section
"Sensitivity to the modelling choices"): the table on the page is the committed table, the table
is rebuilt from the committed verdicts, and the verdicts of a column are recomputed from its
committed per-run CSVs (the recipes run again, every run taken from those files, none computed).

A column recomputed here has run keys that today's code gives its runs. `second-half` cannot be:
it needs the series (it refuses, tests/test_sensitivity.py). The `shifted` rows were given
today's keys by `tools/rekey.py` (they carried the path-dependent keys of mask files, CHANGELOG);
that they are all found again, and give the committed verdicts, is what checks the new keys.
`mesh-5/6` cannot run figure 7a at size report: recomputed with nothing to compute, that figure
must still come out "not computed" (it used to stop the column as "not finished").
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from springblock.paper import Context, load_all
from springblock.paper.sensitivity import read_checks, run_variant, table
from springblock.paper.variants import VARIANTS

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data"
PAGE = ROOT / "docs" / "reproduction.md"

# committed folder: (size, realisations, the variants recomputed from their CSVs). At size full
# the paper column's runs are the figures' own committed CSVs (docs/data), not copies.
STUDIES = {
    "sensitivity_report": ("report", 4, ("paper", "exact", "mesh-5/6", "shifted")),
    "sensitivity_full": ("full", 5, ("paper", "exact", "no-redraw")),
}


def _runs_of(folder: str, variant: str) -> Path:
    here = DATA / folder / f"sensitivity-{variant.replace('/', '_')}"
    return DATA if folder == "sensitivity_full" and variant == "paper" else here


def _table_lines(text: str) -> list[str]:
    """The rows of the first Markdown table whose header starts with '| figure | claim |'."""
    lines = text.splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith("| figure | claim |"))
    rows = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        rows.append(line)
    return rows


@pytest.mark.parametrize(
    ("folder", "title"),
    [
        ("sensitivity_report", "**What has been computed: size `report`"),
        ("sensitivity_full", "**What has been computed at size `full`"),
    ],
)
def test_the_page_shows_the_committed_table(folder, title):
    committed = _table_lines((DATA / folder / "sensitivity" / "sensitivity.md").read_text())
    section = PAGE.read_text()[PAGE.read_text().index(title) :]
    assert _table_lines(section) == committed
    assert len(committed) == 2 + 23


@pytest.mark.parametrize("folder", sorted(STUDIES))
def test_the_table_is_rebuilt_from_the_committed_verdicts(folder):
    header, rows = table(read_checks(DATA / folder))
    with open(DATA / folder / "sensitivity" / "sensitivity.csv", newline="", encoding="utf-8") as fh:
        committed = list(csv.reader(fh))
    assert [header, *rows] == committed


@pytest.mark.slow  # each column: the five recipes again from about 260 archived runs (~20 s)
@pytest.mark.parametrize(
    "folder, variant", [(f, v) for f, (_, _, names) in sorted(STUDIES.items()) for v in names]
)
def test_a_column_is_recomputed_from_its_committed_runs(folder, variant, tmp_path):
    size, R, _ = STUDIES[folder]
    load_all()  # the recipes' registry
    v = VARIANTS[variant]
    here = DATA / folder / f"sensitivity-{variant.replace('/', '_')}"
    ctx = Context(
        tmp_path,
        size=size,
        realisations=R,
        workers=1,
        quiet=True,
        available_only=True,  # nothing is computed: a run missing from the files is an error
        resume_from=[str(_runs_of(folder, variant))],
    )
    try:
        run_variant(ctx, v)
    finally:
        ctx.close()
    assert ctx.runs_done == 0 and ctx.restored > 0
    again = (tmp_path / here.name / "checks.csv").read_text(encoding="utf-8")
    assert again == (here / "checks.csv").read_text(encoding="utf-8")
