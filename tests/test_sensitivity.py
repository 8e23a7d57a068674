"""The sensitivity study (issue: the paper's open claims, part 5): the variants of a recipe's runs,
the periods of the paper's patterns, the table, and the study run end to end at size 'tiny'."""

from __future__ import annotations

import csv
import dataclasses

import numpy as np
import pytest

from springblock import surface
from springblock.model.params import Parameters
from springblock.paper import Context, load_all
from springblock.paper.sensitivity import FIGURES, folder, read_checks, short, table
from springblock.paper.variants import VARIANTS, fitting_mesh, periods, second_half, shifted
from springblock.studies.realisation import Realisation
from springblock.studies.tasks import RunSpec


def test_periods_of_the_paper_patterns():
    assert periods({"pattern": "transversal_grooves", "n": 4}) == (8, 0)
    assert periods({"pattern": "longitudinal_grooves", "n_g": 3, "n_p": 5}) == (0, 8)
    assert periods({"pattern": "square_cavities", "n": 10}) == (20, 20)
    assert periods({"pattern": "square_pillars", "n": 2}) == (4, 4)
    s2 = {"pattern": "rectangular_pillars", "n_px": 12, "n_py": 3, "n_gx": 6, "n_gy": 6}
    assert periods(s2) == (18, 9)
    assert periods("s6_10_4") == (12, 20)
    assert periods("smooth") == (0, 0)


def test_every_period_of_a_pattern_repeats_its_mask():
    """The periods are those of the masks: rolling a mask by a period along its axis changes
    nothing away from the edge of the mesh (checked on a mesh several periods wide)."""
    for spec in (
        {"pattern": "transversal_grooves", "n": 3},
        {"pattern": "square_cavities", "n": 2},
        {"pattern": "rectangular_pillars", "n_px": 4, "n_py": 2, "n_gx": 2, "n_gy": 3},
        "s6_10_4",
    ):
        px, py = periods(spec)
        m = surface.from_spec(spec, 120, 120)
        if px:
            assert np.array_equal(m[px:, :], m[:-px, :]), spec
        if py:
            assert np.array_equal(m[:, py:], m[:, :-py]), spec


def test_fitting_mesh_is_the_nearest_mesh_the_periods_divide():
    # where the paper's sizes do not divide 120: n_g = 8 (period 16) and s2 (periods 18 and 9)
    assert fitting_mesh({"pattern": "square_pillars", "n": 8}, 120) == 112  # 112 and 128: tie -> smaller
    s2 = {"pattern": "rectangular_pillars", "n_px": 12, "n_py": 3, "n_gx": 6, "n_gy": 6}
    assert fitting_mesh(s2, 120) == 126
    assert fitting_mesh({"pattern": "square_pillars", "n": 10}, 120) == 120
    assert fitting_mesh("smooth", 120) == 120
    assert fitting_mesh({"pattern": "square_pillars", "n": 8}, 10) == 16  # smaller than one period


def test_shifted_mask_is_the_mask_rolled_by_half_its_period(tmp_path):
    spec = {"pattern": "square_pillars", "n": 3}
    got = shifted(spec, 24, 24, tmp_path)
    mask = surface.from_spec(got, 24, 24)
    assert np.array_equal(mask, np.roll(surface.from_spec(spec, 24, 24), (3, 3), axis=(0, 1)))
    assert mask.mean() == surface.from_spec(spec, 24, 24).mean()
    assert shifted("smooth", 24, 24, tmp_path) == "smooth"


def test_second_half_averages_the_second_half_of_the_kinetic_window():
    dt = 0.25  # exact in binary, so that the window's ends fall on samples
    mu = np.concatenate([np.linspace(0, 1, 11), np.full(10, 0.4), np.full(10, 0.6), [np.nan] * 5])
    r = Realisation(1, "k", 1.0, 0.5, "", "", t_full=10 * dt, sample_interval=dt, mu=mu)
    # the kinetic window runs from sample 10 (full detachment) to sample 30 (the last finite one);
    # its second half is samples 20..30: one 0.4 (sample 20) and ten 0.6
    assert second_half(r).mu_d == pytest.approx((0.4 + 10 * 0.6) / 11, rel=1e-14)
    assert second_half(r).mu_s == 1.0
    none = Realisation(1, "k", None, None, "too short", "too short")
    assert second_half(none) is none


def test_variants_change_every_run_as_they_say(tmp_path):
    p = Parameters(nx=120, ny=120)
    spec = RunSpec(p, {"pattern": "square_pillars", "n": 10}, "x")
    assert VARIANTS["exact"].spec(spec, tmp_path).params.stiffness == "exact"
    assert VARIANTS["no-redraw"].spec(spec, tmp_path).params.redraw_on_restick is False
    assert VARIANTS["h-half"].spec(spec, tmp_path).params.time_step == 5e-9
    assert VARIANTS["mesh-5/6"].spec(spec, tmp_path).params.nx == 100
    assert VARIANTS["mesh-7/6"].spec(spec, tmp_path).params.ny == 140
    assert VARIANTS["paper"].spec(spec, tmp_path).key() == spec.key()  # the recipes' own runs
    assert VARIANTS["second-half"].spec(spec, tmp_path).key() == spec.key()  # re-reads them
    assert VARIANTS["shifted"].spec(spec, tmp_path).surface["pattern"] == "mask"


def test_table_marks_the_verdicts_that_change():
    found = {
        "paper": [{"figure": "fig9", "claim": "c1", "verdict": "yes (2 of 2)"}],
        "exact": [
            {"figure": "fig9", "claim": "c1", "verdict": "no"},
            {"figure": "fig9", "claim": "c2", "verdict": "partly"},
        ],
    }
    header, rows = table(found)
    assert header == ["figure", "claim", "paper", "exact"]
    assert rows == [["fig9", "c1", "yes", "no*"], ["fig9", "c2", "", "partly"]]
    assert short("not resolved (within the error bars)") == "not resolved"


def test_registry_has_a_study_per_variant():
    reg = load_all()
    for name in VARIANTS:
        e = reg[folder(name)]
        assert e.kind == "study" and name in e.title
    assert reg["sensitivity"].kind == "analysis"
    assert reg["sensitivity-fitting"].kind == "study"


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("sensitivity")
    ctx = Context(out, size="tiny", workers=2, quiet=True, command="test")
    reg = load_all()
    done = {}
    try:
        for name in ("sensitivity-paper", "sensitivity-second-half", "sensitivity-shifted"):
            before = ctx.runs_done
            reg[name].run(ctx)
            done[name] = ctx.runs_done - before
        fit = reg["sensitivity-fitting"].run(ctx)
        reg["sensitivity"].run(ctx)
    finally:
        ctx.close()
    return out, done, fit


@pytest.mark.slow  # three variants of figures 5, 7 and 9 at size 'tiny' (about a minute)
def test_study_end_to_end(study):
    out, done, fit = study
    found = read_checks(out)
    assert list(found) == ["paper", "second-half", "shifted"]
    figs = {r["figure"] for r in found["paper"]}
    assert figs == set(FIGURES)
    # second-half re-reads the paper runs: no run of its own; its static verdicts are the paper's
    assert done["sensitivity-second-half"] == 0 and done["sensitivity-paper"] > 0
    for a, b in zip(found["paper"], found["second-half"]):
        assert a["claim"] == b["claim"]
        if a["figure"] in ("fig5a", "fig9"):
            assert a["verdict"] == b["verdict"]
    # the shifted masks are runs of their own
    assert done["sensitivity-shifted"] > 0
    with open(out / "sensitivity" / "sensitivity.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["figure", "claim", "paper", "second-half", "shifted"]
    assert len(rows) == 1 + len(found["paper"])
    assert "| figure | claim |" in (out / "sensitivity" / "sensitivity.md").read_text()
    # at size tiny, figure 9's s4 (periods 12 and 8) does not divide N = 12: run on N = 24 too
    assert [c.claim.split(",")[0] for c in fit.checks] == ["fig9 s4", "fig9 s4"]
    assert all(c.outcome in ("yes", "no") for c in fit.checks)


@pytest.mark.slow  # uses the study above
def test_a_variant_resumed_from_figure_csvs_says_what_it_cannot_do(study, tmp_path):
    """Resumed from the per-realisation CSVs of the paper runs (no series, no t_full), a study
    that cannot be made from them says so in one line instead of giving numbers: second-half
    needs the series (it used to keep the whole-window (mu_d)_M without a word), and shifted
    with --available finds only the smooth reference (it used to fail with an IndexError)."""
    from springblock.errors import ConfigError

    out, _, _ = study
    csvs = [str(out / "sensitivity-paper" / "fig5a" / "fig5a.csv")]
    reg = load_all()
    for name, target, match in (
        ("second-half", "fig5b", "second half of the kinetic window needs the mu"),
        ("shifted", "fig5a", "no n_g is finished for all four structures"),
    ):
        ctx = Context(
            tmp_path / name,
            size="tiny",
            workers=1,
            quiet=True,
            available_only=True,
            variant=VARIANTS[name],
            resume_from=csvs,
        )
        try:
            with pytest.raises(ConfigError, match=match):
                reg[target].run(ctx)
        finally:
            ctx.close()


def test_second_half_of_a_run_without_series_is_refused():
    from springblock.errors import ConfigError

    # as read from a figure's CSV: coefficients, no series, no t_full
    r = Realisation(1, "k", 1.0, 0.5, "ok", "ok")
    with pytest.raises(ConfigError, match="needs the mu"):
        second_half(r)


def test_table_without_any_variant_is_refused(tmp_path):
    from springblock.errors import ConfigError

    with pytest.raises(ConfigError, match="no variant has been run"):
        load_all()["sensitivity"].run(Context(tmp_path, size="tiny", quiet=True))


def test_table_shows_a_figure_a_variant_could_not_run():
    found = {
        "paper": [
            {"figure": "fig7a", "claim": "c1", "verdict": "yes"},
            {"figure": "fig9", "claim": "c2", "verdict": "no"},
        ],
        "mesh-5/6": [
            {"figure": "fig7a", "claim": "", "verdict": "not computed", "numbers": "n_d too long"},
            {"figure": "fig9", "claim": "c2", "verdict": "yes"},
        ],
    }
    header, rows = table(found)
    assert rows == [["fig7a", "c1", "yes", "not computed"], ["fig9", "c2", "no", "yes*"]]


def test_a_recipe_that_does_not_fit_the_variant_is_recorded_and_the_others_run(tmp_path, monkeypatch):
    """A ConfigError of one recipe (a pattern that does not fit the variant's mesh) makes that
    recipe 'not computed', with its reason, in checks.csv and summary.txt; the rest still run."""
    from springblock.errors import ConfigError
    from springblock.paper import sensitivity as sens
    from springblock.paper.registry import FigureOutput
    from springblock.paper.verdicts import Check

    reg = load_all()
    ran = []

    def fake(fig):
        def run(ctx):
            ran.append(fig)
            if fig == "fig7a":
                raise ConfigError("surface.n_d", "20 blocks is not smaller than ny = 20")
            return FigureOutput(fig, [], checks=[Check(f"{fig} claim", "numbers", "yes")])

        return run

    for fig in FIGURES:
        monkeypatch.setitem(sens.REGISTRY, fig, dataclasses.replace(reg[fig], run=fake(fig)))
    ctx = Context(tmp_path, size="tiny", workers=1, quiet=True, command="test")
    try:
        sens.run_variant(ctx, VARIANTS["mesh-5/6"])
    finally:
        ctx.close()
    assert ran == list(FIGURES)
    rows = read_checks(tmp_path)["mesh-5/6"]
    skipped = [r for r in rows if r["figure"] == "fig7a"]
    assert len(skipped) == 1 and skipped[0]["verdict"] == "not computed"
    assert "n_d" in skipped[0]["numbers"] and skipped[0]["claim"] == ""
    assert len(rows) == len(FIGURES)
    text = (tmp_path / folder("mesh-5/6") / "summary.txt").read_text()
    assert "fig7a: not computed: " in text and "surface.n_d" in text

    # any other error (here: --available with runs missing) still stops the variant
    def unfinished(ctx):
        raise ConfigError("available", "fig7a: 2 of 8 ensembles are not finished")

    monkeypatch.setitem(sens.REGISTRY, "fig7a", dataclasses.replace(reg["fig7a"], run=unfinished))
    ctx = Context(tmp_path / "again", size="tiny", workers=1, quiet=True, command="test")
    try:
        with pytest.raises(ConfigError, match="not finished"):
            sens.run_variant(ctx, VARIANTS["mesh-5/6"])
    finally:
        ctx.close()
