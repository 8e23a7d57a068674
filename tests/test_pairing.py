"""The pairing numbers of the re-analysis (springblock.paper.pairing) against hand calculations."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from springblock.paper import pairing
from springblock.paper.paired import ONE, Analysis, Comparison, Diff, read_figure, reference
from springblock.studies.ensemble_io import CSV_COLUMNS

SEEDS = (1, 2, 3, 4)


def _figure(tmp_path: Path, cases: dict[str, list[float]]):
    """A one-direction figure of smooth and patterned cases, (mu_s)_M per seed as given and
    (mu_d)_M = (mu_s)_M / 2."""
    path = tmp_path / "f.csv"
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_COLUMNS)
        w.writeheader()
        for case, values in cases.items():
            for seed, v in zip(SEEDS, values):
                row = dict.fromkeys(CSV_COLUMNS, "")
                row.update(case=case, run_key=f"{case}{seed}", seed=seed, sliding_angle_deg=0.0)
                row.update(pattern="smooth", surface="smooth", nx=8, ny=8, pressure_Pa=5e4)
                row.update(slider_velocity_m_s=5e-4, damping_mode="absolute", damping_ratio=0.09)
                row.update(mu_s=v, mu_d=v / 2, status_mu_s="ok", status_mu_d="ok")
                w.writerow(row)
    data = read_figure("f", path)
    return Analysis({"f": data}, {"f": reference(data, ("smooth",))})


def test_correlation_and_standard_error_ratio_by_hand(tmp_path):
    a = [1.0, 2.0, 3.0, 4.0]
    an = _figure(
        tmp_path,
        {
            "smooth": [0.7, 0.8, 0.6, 0.9],
            "a": a,
            "same": [x + 0.5 for x in a],  # rho = 1, a - same constant: paired error 0
            "mirror": [5.0 - x for x in a],  # rho = -1, equal variances: ratio 2 / sqrt(2)
            "apart": [1.0, -1.0, -1.0, 1.0],  # uncorrelated with a: ratio 1
        },
    )
    comps = [Comparison(f"a - {b}", "f", Diff("a", b)) for b in ("same", "mirror", "apart")]
    comps += [Comparison("again", "f", Diff("same", "a")), Comparison("a - 1", "f", Diff("a", ONE))]
    comps += [Comparison("nested", "f", Diff(Diff("a", "same"), Diff("a", "mirror")))]
    pairs = {p.label: p for p in pairing.pattern_pairs(an, comps) if p.quantity == "mu_s"}
    assert list(pairs) == ["a - same", "a - mirror", "a - apart"]  # once each; no level, no nest
    assert pairs["a - same"].correlation == pytest.approx(1.0) and pairs["a - same"].se_ratio == 0.0
    assert pairs["a - mirror"].correlation == pytest.approx(-1.0)
    assert pairs["a - mirror"].se_ratio == pytest.approx(math.sqrt(2.0))
    assert pairs["a - apart"].correlation == pytest.approx(0.0, abs=1e-12)
    assert pairs["a - apart"].se_ratio == pytest.approx(1.0)
    assert all(p.n == 4 for p in pairs.values())


def test_against_smooth_and_notes(tmp_path):
    smooth = [0.7, 0.8, 0.6, 0.9]
    an = _figure(tmp_path, {"smooth": smooth, "up": [x + 0.1 for x in smooth], "flat": [0.5] * 4})
    pairs = pairing.against_smooth(an, "f")
    by = {(p.label, p.quantity): p for p in pairs}
    assert by["up - smooth", "mu_s"].correlation == pytest.approx(1.0)
    assert by["up - smooth", "mu_d"].correlation == pytest.approx(1.0)
    assert math.isnan(by["flat - smooth", "mu_s"].correlation)  # no scatter: undefined, not 0
    lines = pairing.notes(an, [Comparison("up - flat", "f", Diff("up", "flat"))])
    assert lines[0].startswith("pairing, f: per-seed correlation of the 2 patterned cases")
    assert "mean +1.00" in lines[0]
    assert "1 comparisons of two patterns" in lines[-1] and "n/a" in lines[-1]


def test_the_committed_data_pairs_as_the_report_says():
    """docs/reproduction.md ("Statistics") quotes these numbers from the committed data."""
    from springblock.paper.reanalysis import reanalyse

    data = Path(__file__).resolve().parents[1] / "docs" / "data"
    lines = [n for n in reanalyse(data).notes if n.startswith("pairing")]
    fig5 = [n for n in lines if n.startswith("pairing, fig5:")]
    assert "48 patterned cases" in fig5[0] and "(mu_s)_M: mean -0.10" in fig5[0]
    assert "(mu_d)_M: mean +0.17" in fig5[1]
    (pairs,) = [n for n in lines if "comparisons of two patterns" in n]
    assert "133 comparisons" in pairs and "correlation median +0.08" in pairs
    assert "standard error median 0.96" in pairs
