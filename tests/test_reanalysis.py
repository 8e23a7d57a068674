"""The re-analysis with Student-t intervals and paired differences (springblock.paper.reanalysis):
the statistics against hand calculations, the pooling of the smooth references, and the verdicts
it gives on the committed data of docs/reproduction.md (docs/data/*.csv)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from springblock import cli
from springblock.errors import ConfigError
from springblock.paper.paired import ONE, Analysis, Comparison, Diff, outcome, read_figure, reference
from springblock.paper.reanalysis import reanalyse, write
from springblock.studies.ensemble_io import CSV_COLUMNS
from springblock.studies.stats import (
    Stat,
    bonferroni,
    holm,
    log_fit,
    log_slope,
    paired_ratio,
    t_interval,
    t_quantile,
    welch,
)

DATA = Path(__file__).resolve().parents[1] / "docs" / "data"

# For 2 degrees of freedom the Student-t tail has a closed form: P(|T| > t) = 1 - t / sqrt(t^2 + 2).
T2_P = 1 - 2 * math.sqrt(3) / math.sqrt(12 + 2)  # t = 2 sqrt(3): 0.074180


# ----- Student-t helpers against hand calculations -----


def test_t_quantiles_are_the_tables():
    assert t_quantile(2) == pytest.approx(4.303, abs=5e-4)
    assert t_quantile(4) == pytest.approx(2.776, abs=5e-4)
    assert t_quantile(1e6) == pytest.approx(1.960, abs=5e-4)


def test_t_interval_of_three_values_by_hand():
    # mean 2, sd 1, sem 1/sqrt(3); interval 2 -+ 4.303 / sqrt(3); t = 2 sqrt(3) on 2 dof
    t = t_interval([1.0, 2.0, 3.0])
    assert t.value == 2.0 and t.dof == 2
    assert t.sem == pytest.approx(1 / math.sqrt(3))
    assert t.low == pytest.approx(2 - 4.3027 / math.sqrt(3), abs=1e-4)
    assert t.high == pytest.approx(2 + 4.3027 / math.sqrt(3), abs=1e-4)
    assert (round(t.low, 4), round(t.high, 4)) == (-0.4841, 4.4841)  # t(0.975, 2) = 4.30265
    assert t.p == pytest.approx(T2_P, rel=1e-9)
    assert t.sign() == 0  # p = 0.074: not significant at 0.05
    assert t.sign(alpha=0.1) == 1
    assert math.isnan(t_interval([1.0]).p)


def test_paired_difference_by_hand_and_free_of_common_noise():
    a = np.array([1.0, 2.0, 4.0])
    b = np.array([0.5, 1.0, 2.5])
    # differences 0.5, 1.0, 1.5: mean 1, sd 0.5, sem 0.5 / sqrt(3), t = 2 sqrt(3)
    t = t_interval(a - b)
    assert t.value == pytest.approx(1.0)
    assert (t.low, t.high) == pytest.approx(
        (1 - 4.3027 * 0.5 / math.sqrt(3), 1 + 4.3027 * 0.5 / math.sqrt(3)), abs=1e-4
    )
    assert t.p == pytest.approx(T2_P, rel=1e-9)
    # a noise common to both cases of one seed (the seed's thresholds) leaves the paired test as it
    # was, and hides the difference from the unpaired one
    noise = np.array([3.0, -2.0, 0.7])
    again = t_interval((a + noise) - (b + noise))
    assert again.p == pytest.approx(t.p)
    assert welch(a + noise, b + noise).p > 0.5


def test_welch_by_hand():
    # equal variances and sizes: sem = sqrt(2 s^2 / n), dof = 2 (n - 1)
    t = welch([1.0, 2.0, 3.0], [0.0, 1.0, 2.0])
    assert t.value == pytest.approx(1.0)
    assert t.sem == pytest.approx(math.sqrt(2 / 3))
    assert t.dof == pytest.approx(4.0)


def test_paired_ratio_over_a_constant_reference_is_the_t_interval_scaled():
    u = [1.0, 2.0, 3.0]
    t = paired_ratio(u, [2.0, 2.0, 2.0], null=0.0)
    plain = t_interval(u)
    assert t.value == pytest.approx(1.0)
    assert (t.low, t.high) == pytest.approx((plain.low / 2, plain.high / 2))
    assert t.p == pytest.approx(T2_P)


def test_fieller_interval_ends_are_where_the_paired_test_reaches_its_quantile():
    rng = np.random.default_rng(3)
    v = 0.76 + 0.01 * rng.standard_normal(5)
    u = 0.8 * v + 0.01 * rng.standard_normal(5)
    t = paired_ratio(u, v, null=1.0)
    assert t.low < t.value < t.high and t.dof == 4
    for end in (t.low, t.high):
        d = u - end * v
        tstat = np.mean(d) / (np.std(d, ddof=1) / math.sqrt(5))
        assert abs(tstat) == pytest.approx(t_quantile(4), rel=1e-9)
    # the p-value is the paired t-test of u - v
    assert t.p == pytest.approx(t_interval(u - v).p)
    assert t.sign() == -1  # 0.8 of the reference, well below 1


def test_holm_and_bonferroni_by_hand():
    # 0.01 <= 0.05/3, then 0.03 > 0.05/2: Holm stops; Bonferroni: 0.05/3 for all
    assert holm([0.01, 0.04, 0.03]) == [True, False, False]
    assert bonferroni([0.01, 0.04, 0.03]) == [True, False, False]
    # 0.01 <= 0.0167, 0.02 <= 0.025, 0.04 <= 0.05: Holm rejects all, Bonferroni only the first
    assert holm([0.04, 0.01, 0.02]) == [True, True, True]
    assert bonferroni([0.04, 0.01, 0.02]) == [False, True, False]
    assert holm([math.nan, 0.001]) == [False, True]


def test_log_fit_shares_log_slope_and_its_chi2_is_zero_on_a_line():
    pts = [(n, Stat(0.8 - 0.01 * math.log(n), 0.002 * (1 + k), 10)) for k, n in enumerate((10, 20, 40, 80))]
    fit = log_fit(pts)
    assert (fit.slope, fit.slope_sem) == pytest.approx(log_slope(pts))
    assert fit.slope == pytest.approx(-0.01) and fit.intercept == pytest.approx(0.8)
    assert fit.chi2 == pytest.approx(0.0, abs=1e-18) and fit.dof == 2


# ----- pooling of the smooth references -----


def _write(path: Path, rows) -> Path:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_COLUMNS)
        w.writeheader()
        for case, key, seed, angle, mu_s in rows:
            base = dict.fromkeys(CSV_COLUMNS, "")
            base.update(case=case, run_key=key, pattern="smooth", surface="smooth", sliding_angle_deg=angle)
            base.update(nx=8, ny=8, pressure_Pa=5e4, slider_velocity_m_s=5e-4, damping_mode="absolute")
            base.update(
                damping_ratio=0.09, seed=seed, mu_s=mu_s, mu_d=0.5, status_mu_s="ok", status_mu_d="ok"
            )
            w.writerow(base)
    return path


def test_pooling_same_seeds_different_runs_is_a_per_seed_mean(tmp_path):
    rows = [("smooth, x", f"x{s}", s, 0.0, 0.70 + 0.01 * s) for s in (1, 2, 3)]
    rows += [("smooth, y", f"y{s}", s, 90.0, 0.80 - 0.01 * s) for s in (3, 2, 1)]
    rows += [("p, x", f"px{s}", s, 0.0, 0.60 + 0.02 * s) for s in (1, 2, 3)]
    rows += [("p, y", f"py{s}", s, 90.0, 0.62 + 0.02 * s) for s in (1, 2, 3)]
    data = read_figure("f", _write(tmp_path / "f.csv", rows))
    ref = reference(data, ("smooth, x", "smooth, y"))
    assert ref.how.startswith("per-seed mean")
    # seed by seed (0.70 + 0.01 s + 0.80 - 0.01 s) / 2 = 0.75, whatever the order in the file
    assert ref.values("mu_s", [1, 2, 3]) == pytest.approx([0.75, 0.75, 0.75])
    an = Analysis({"f": data}, {"f": ref})
    # the old rule normalises each direction by its own smooth case
    assert an.old_reference("f", "p, y") == "smooth, y"
    # x - y: per seed -0.02, no scatter; normalised by the pooled 0.75
    out = an.decide(Comparison("x - y", "f", Diff("p, x", "p, y"), want=-1))
    assert out.new.value == pytest.approx(-0.02 / 0.75) and out.new_sign == -1 and out.n == 3
    # against the level 1: ratio of means over the pooled reference
    lvl = an.decide(Comparison("x - 1", "f", Diff("p, x", ONE), want=-1))
    assert lvl.new.value == pytest.approx(0.64 / 0.75) and lvl.new.null == 1.0


def test_pooling_the_same_runs_uses_them_once_and_refuses_other_seeds(tmp_path):
    same = [(c, f"k{s}", s, 0.0, 0.7 + 0.01 * s) for c in ("smooth, x", "smooth, y") for s in (1, 2)]
    data = read_figure("f", _write(tmp_path / "same.csv", same))
    assert reference(data, ("smooth, x", "smooth, y")).how == "the same runs"
    other = [("smooth, x", "a", 1, 0.0, 0.7), ("smooth, x", "b", 2, 0.0, 0.71)]
    other += [("smooth, y", "c", 3, 90.0, 0.7), ("smooth, y", "d", 4, 90.0, 0.72)]
    data = read_figure("f", _write(tmp_path / "other.csv", other))
    with pytest.raises(ConfigError, match="different seeds"):
        reference(data, ("smooth, x", "smooth, y"))


# ----- the committed data -----


@pytest.fixture(scope="module")
def committed():
    return reanalyse(DATA)


def _row(re, start):
    (row,) = [r for r in re.rows if r.claim.startswith(start)]
    return row


# The verdicts of docs/reproduction.md's "Verdicts at a glance" (their first words), which the old
# rule must give again from the committed data.
AT_A_GLANCE = {
    "5a: static dips": "no",
    "5a (other reading)": "yes",
    "5a: non-monotonic": "yes",
    "5a: transversal above": "yes",
    "5a: longitudinal above": "yes",
    "5a: cavities lowest": "yes",
    "5a: pillars highest": "yes",
    "5a: pillars lowest": "yes",
    "5b: dynamic always above 1": "yes",
    "5b: dynamic decreases": "yes",
    "7a: treads below": "no",
    "7a: lowest for s6_10_4": "no",
    "7a: rotated": "yes",
    "7b: treads below": "yes",
    "7b: lowest for s20_4_10": "yes",
    "7b: rotated": "yes",
    "7a/7b (text): rotated": "yes",
    "7a/7b (text): treads can raise": "yes",
    "9: much lower": "yes",
    "9: larger pillars lower": "yes",
    "9: larger pillars shrink": "yes",
}


def test_old_rule_gives_the_reports_verdicts(committed):
    assert len(committed.rows) == len(AT_A_GLANCE) + 2  # and the two of figure 1aa's dynamic claim
    for start, word in AT_A_GLANCE.items():
        assert outcome(_row(committed, start).verdicts["old"]) == word, start
    assert _row(committed, "7b: lowest").verdicts["old"] == "yes, tied with s20_10_16"


def test_references_are_pooled_per_seed_and_x_y_agree(committed):
    # smooth (mu_s)_M along x minus along y, seed by seed (docs/reproduction.md, "Statistics")
    xy = dict.fromkeys(("fig7a", "fig7b", "fig9"), (-0.0012, 0.748))  # the same ten seeds
    for f, (value, p) in xy.items():
        assert committed.references[f].how == "per-seed mean (same seeds, different runs)"
        t = committed.smooth_xy[f]
        assert t.value == pytest.approx(value, abs=1e-4) and t.p == pytest.approx(p, abs=1e-3)
    assert committed.references["fig5"].cases == ("smooth",)


def test_no_pattern_verdict_changes_at_ten_seeds(committed):
    changed = [
        r.claim for r in committed.rows if r.figure != "1aa" and (r.changed("new") or r.changed("holm"))
    ]
    assert changed == []
    row = _row(committed, "5a: longitudinal above")
    assert row.verdicts == dict.fromkeys(("old", "new", "holm", "bonferroni"), "yes")
    assert row.counts == {"old": 9, "new": 9, "holm": 9, "bonferroni": 9}
    # n_g = 15, the weakest: +0.0083 ± 0.0020 (4.2 standard errors), p = 0.004 on 9 degrees of freedom
    assert row.shown == "n_g=15: L - T"
    assert row.old[0] / row.old[1] == pytest.approx(4.15, abs=0.01)
    assert row.new.p == pytest.approx(0.0043, abs=1e-4)
    assert (row.new.low, row.new.high) == pytest.approx((0.0034, 0.0133), abs=1e-4)


def _first_seeds(src: Path, dst: Path, k: int) -> None:
    """``src``'s rows with only the first ``k`` realisations of each case, written to ``dst``."""
    with open(src, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    seen: dict[str, int] = {}
    keep = []
    for r in rows:  # the committed files list each case's realisations in seed order
        seen[r["case"]] = seen.get(r["case"], 0) + 1
        if seen[r["case"]] <= k:
            keep.append(r)
    with open(dst, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(keep)


def test_with_five_seeds_one_pattern_verdict_changed(tmp_path):
    """Figure 5 with its first five seeds (the report's earlier R = 5): the paired t-rule then
    left n_g = 15 of "longitudinal above transversal" unresolved (docs/reproduction.md,
    "What R = 10 changed")."""
    _first_seeds(DATA / "fig5_full_R10.csv", tmp_path / "fig5_full_R10.csv", 5)
    five = reanalyse(tmp_path)
    changed = [r.claim for r in five.rows if r.changed("new") or r.changed("holm")]
    assert changed == ["5a: longitudinal above transversal at large n_g (N = 120)"]
    row = _row(five, "5a: longitudinal above")
    assert row.verdicts["old"] == "yes"
    assert outcome(row.verdicts["new"]) == "partly"
    assert row.counts == {"old": 9, "new": 8, "holm": 8, "bonferroni": 6}
    # n_g = 15: +0.0047 ± 0.0020 (2.3 standard errors) but p = 0.13 on 4 degrees of freedom
    assert row.shown == "n_g=15: L - T"
    assert row.old[0] / row.old[1] == pytest.approx(2.33, abs=0.01)
    assert row.new.p == pytest.approx(0.125, abs=1e-3)
    assert (row.new.low, row.new.high) == pytest.approx((-0.0021, 0.0116), abs=1e-4)
    assert _row(five, "5b: dynamic always").counts["bonferroni"] == 45


def test_pairing_sharpens_a_pattern_against_a_pattern(committed):
    # s6_10_4 - s6_20_4 along x: 5.4 standard errors under the old rule; seed by seed p = 3.4e-6,
    # against 4.7e-5 unpaired (Welch): the two treads are correlated seed by seed (0.73)
    row = _row(committed, "7a: lowest for s6_10_4")
    assert row.shown == "s6_10_4 - s6_20_4, x"
    assert row.old[0] / row.old[1] == pytest.approx(5.35, abs=0.01)
    assert row.new.p == pytest.approx(3.37e-6, rel=0.01)
    data = read_figure("fig7a", DATA / "fig7a_full.csv")
    a, b = (data.values(f"{t}, x", "mu_s") for t in ("s6_10_4", "s6_20_4"))
    assert welch(a, b).p == pytest.approx(4.66e-5, rel=0.01) and np.corrcoef(a, b)[0, 1] > 0.7
    assert outcome(row.verdicts["new"]) == "no"


def test_multiplicity_counts(committed):
    assert _row(committed, "5b: dynamic always").counts == {
        "old": 48,
        "new": 48,
        "holm": 48,
        "bonferroni": 48,  # 45 with five seeds
    }
    dyn = _row(committed, "7a/7b (text): treads can raise")
    assert dyn.counts == {"old": 7, "new": 7, "holm": 7, "bonferroni": 7}  # 7, 6, 3, 3 at R = 5
    assert all(outcome(v) == "yes" for v in dyn.verdicts.values())


def test_fig1aa_dynamic_rises_with_n_in_the_short_average(committed):
    row = _row(committed, "1aa: (mu_d)_M decreases")
    assert row.old == pytest.approx((0.0062, 0.0018), abs=1e-4)
    assert row.new.p == pytest.approx(0.012, abs=1e-3)
    assert row.verdicts["old"] == "no" and row.verdicts["new"] == "no"
    assert outcome(row.verdicts["holm"]) == "not resolved"
    settle = _row(committed, "1aa: (mu_d)_M settles")
    assert settle.verdicts == dict.fromkeys(("old", "new", "holm", "bonferroni"), "yes")


def test_files_and_command(committed, tmp_path, capsys):
    files = write(committed, tmp_path / "w")
    assert [f.name for f in files] == ["reanalysis.md", "reanalysis.csv", "comparisons.csv"]
    with open(files[2], newline="", encoding="utf-8") as fh:
        comps = list(csv.DictReader(fh))
    assert len(comps) == sum(r.m for r in committed.rows if r.figure != "1aa")
    assert cli.main(["paper", "reanalysis", "--data", str(DATA), "--out", str(tmp_path), "--quiet"]) == 0
    assert "1aa: (mu_d)_M decreases with N" in capsys.readouterr().out
    assert (tmp_path / "reanalysis" / "reanalysis.md").read_text(encoding="utf-8").count("\n| ") == 1 + 23
    none = ["--data", str(tmp_path / "none"), "--out", str(tmp_path), "--quiet"]
    assert cli.main(["paper", "reanalysis", *none]) == 2
    assert "is not a folder" in capsys.readouterr().err


def test_the_reproduction_page_shows_the_table_as_generated(committed):
    from springblock.paper.reanalysis import markdown

    page = (DATA.parent / "reproduction.md").read_text(encoding="utf-8")
    assert markdown(committed) in page, (
        "regenerate the table of 'Statistics' with springblock paper reanalysis"
    )
